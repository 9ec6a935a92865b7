// The one training loop of the rl layer (internal header). It owns what every method's training
// shares: the run directory's metrics.csv, seeds.csv and checkpoints/latest.ckpt, the resume (its
// checks, the checkpoint's counters and every worker's state), stopping all workers together,
// the checkpoint cadence and the metrics row. A TrainingAlgorithm is about learning: one update
// (collecting its episodes and learning from them), its metrics columns and cells, the episodes
// of an update, and its state (named tensors and fields), which the loop writes and reads with
// the checkpoint codec (cavg/nn/state_codec.hpp), gathers from and scatters to the workers.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/env/multi_agent_env.hpp"
#include "cavg/nn/param_store.hpp"
#include "cavg/nn/state_codec.hpp"
#include "cavg/rl/parallel/grad_reducer.hpp"
#include "cavg/rl/onpolicy/trainer.hpp"
#include "cavg/run/episodes.hpp"

namespace cavg::rl {

using nn::StateField;

/// The checkpoint's counters, which the loop owns.
struct LoopCounters {
  int update = 0;
  int episodes = 0;
  std::int64_t env_steps = 0;
  double wall_s = 0.0;
};

/// What one worker did in one update.
struct UpdateData {
  std::vector<run::EpisodeMetrics> episodes;  ///< this worker's episodes, in order
  std::int64_t env_steps = 0;                 ///< this worker's env steps
};

/// How an algorithm's checkpoint is told apart: the blob's first line, what errors call it, the
/// architecture fingerprinted with its tensors, and the keys of a worker's and of the group's
/// fields (values unused).
struct AlgorithmFormat {
  std::string magic;         ///< e.g. "cavg-rl-ppo-state 1"
  std::string kind;          ///< "not <kind> training checkpoint (...)", e.g. "a PPO"
  std::string architecture;  ///< e.g. the policy's architecture()
  std::vector<StateField> worker, group;
};

/// An algorithm's state. The tensors are the algorithm's own stores (the loop reads and writes
/// them in place; the same objects for the algorithm's lifetime, which every worker must hold
/// bit-identically after an update); the fields are this worker's (RNGs, replay) and the whole
/// group's (written only by a run of K > 1 workers), in the format's order.
struct AlgorithmState {
  std::vector<nn::StateTensors> tensors;
  std::vector<StateField> worker, group;
};

class TrainingAlgorithm {
 public:
  virtual ~TrainingAlgorithm() = default;

  /// metrics.csv columns after the loop's first eight and before env_steps_per_s.
  virtual std::vector<std::string> metrics_columns() const = 0;
  /// Episodes each worker collects in one update.
  virtual int episodes_per_update() const = 0;
  /// Update `k` (1-based): collects episodes [first, first + count) of this worker and learns.
  virtual UpdateData update(int k, int first, int count) = 0;
  /// Collective: this update's metrics cells, one for each of metrics_columns().
  virtual std::vector<std::string> metrics_cells(GradientReducer& group) = 0;

  virtual AlgorithmFormat format() const = 0;
  /// The current state (see AlgorithmState).
  virtual AlgorithmState state() = 0;
  /// Restores the fields of `s` (its tensors have been loaded in place already): this worker's,
  /// and the group's (empty for a single-worker checkpoint) given the checkpoint's counters.
  /// InputError naming `file`.
  virtual void load_state(const AlgorithmState& s, const LoopCounters& c,
                          const std::string& file) = 0;
};

/// What the loop reads of a run's config.
struct LoopSettings {
  std::uint64_t seed = 1;    ///< the run seed (seeds.csv's derivation)
  int episodes = 1;          ///< train.episodes
  int checkpoint_every = 1;  ///< train.checkpoint_every (updates)
  std::string method;        ///< method.name (in the errors of a resume)
};
LoopSettings loop_settings(const Config& cfg);

/// metrics.csv's header (without '\n'): the loop's first eight columns, an algorithm's
/// `columns`, then env_steps_per_s.
std::string metrics_header_with(const std::vector<std::string>& columns);

/// The families' algorithms, the method registry's defaults (methods.cpp): the PPO family's
/// (trainer.cpp; ConfigError naming method.name for a method without a policy factory) and the
/// off-policy one's (ddpg_trainer.cpp; ConfigError for a method without off-policy parts).
std::unique_ptr<TrainingAlgorithm> make_ppo_algorithm(const Config& cfg, env::MultiAgentEnv& env,
                                                      GradientReducer* reducer);
std::unique_ptr<TrainingAlgorithm> make_off_policy_algorithm(const Config& cfg,
                                                             env::MultiAgentEnv& env,
                                                             GradientReducer* reducer);

/// Runs `algo` for train.episodes episodes into options.out_dir (resume, stop and the files as
/// documented in cavg/rl/onpolicy/trainer.hpp).
TrainResult run_training(const LoopSettings& settings, TrainingAlgorithm& algo,
                         const TrainOptions& options);

}  // namespace cavg::rl
