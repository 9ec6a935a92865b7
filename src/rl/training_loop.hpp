// The one training loop of the rl layer (internal header). It owns what every method's training
// shares: the run directory's metrics.csv, seeds.csv and checkpoints/latest.ckpt, the resume (its
// checks, the checkpoint's counters and every worker's state), stopping all workers together,
// the checkpoint cadence and the metrics row. A TrainingAlgorithm supplies the rest: one update
// (collecting its episodes and learning from them), its metrics columns, its parameters and
// optimiser state, and its per-worker state (RNGs, replay).
//
// Checkpoint blob (text lines, then sized byte blocks where an algorithm has them):
//   <magic>\nupdate U\nepisodes E\nenv_steps S\nwall_s W\n  worker 0's fields
//   and, for K > 1 workers: ranks K\n  the group fields  worker r's fields tagged ".r", r = 1..K-1
// A field is "key value\n" or, when sized, "key N\n" followed by N bytes.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/env/multi_agent_env.hpp"
#include "cavg/nn/param_store.hpp"
#include "cavg/rl/grad_reducer.hpp"
#include "cavg/rl/trainer.hpp"
#include "cavg/run/episodes.hpp"

namespace cavg::rl {

/// One entry of the checkpoint blob beyond the loop's counters.
struct StateField {
  std::string key;
  std::string value;
  bool sized = false;  ///< "key N\n" + N bytes (binary) rather than "key value\n"
};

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

class TrainingAlgorithm {
 public:
  virtual ~TrainingAlgorithm() = default;

  /// First line of the checkpoint blob, e.g. "cavg-rl-ppo-state 1".
  virtual std::string state_magic() const = 0;
  /// The checkpoint's kind in errors: "not <kind> training checkpoint (...)", e.g. "a PPO".
  virtual std::string checkpoint_kind() const = 0;
  /// metrics.csv columns after the loop's first eight and before env_steps_per_s.
  virtual std::vector<std::string> metrics_columns() const = 0;
  /// Episodes each worker collects in one update.
  virtual int episodes_per_update() const = 0;

  /// Loads parameters and optimiser state of `file` (worker 0 only) and returns its blob.
  virtual std::string load(const std::string& file) = 0;
  /// Writes parameters, optimiser state and `blob` to `file` (worker 0 only).
  virtual void save(const std::string& file, const std::string& blob) = 0;
  /// Collective: worker 0's parameters and optimiser state to every worker.
  virtual void broadcast_parameters(GradientReducer& group) = 0;

  /// The keys (in order; whether sized) of one worker's state.
  virtual std::vector<StateField> worker_schema() const = 0;
  /// This worker's state, in worker_schema() order.
  virtual std::vector<StateField> worker_state() = 0;
  /// Restores this worker's state (fields in worker_schema() order); InputError naming `file`.
  virtual void set_worker_state(const std::vector<StateField>& fields, const std::string& file) = 0;
  /// The keys of the fields of the whole group, written after "ranks K" (none by default).
  virtual std::vector<StateField> group_schema() const { return {}; }
  virtual std::vector<StateField> group_state() const { return {}; }
  /// Restores the group fields (empty for a single-worker checkpoint) given the counters.
  virtual void set_group_state(const std::vector<StateField>& fields, const LoopCounters& c,
                               const std::string& file) {
    (void)fields, (void)c, (void)file;
  }

  /// Update `k` (1-based): collects episodes [first, first + count) of this worker and learns.
  virtual UpdateData update(int k, int first, int count) = 0;
  /// Collective: this update's metrics cells, one for each of metrics_columns().
  virtual std::vector<std::string> metrics_cells(GradientReducer& group) = 0;
  /// The parameter stores that every worker must hold bit-identically after an update.
  virtual std::vector<const nn::ParamStore*> synced_params() = 0;
};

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
/// documented in cavg/rl/trainer.hpp).
TrainResult run_training(const Config& cfg, TrainingAlgorithm& algo, const TrainOptions& options);

}  // namespace cavg::rl
