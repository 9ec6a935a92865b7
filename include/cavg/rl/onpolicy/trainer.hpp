// Training the on-policy methods (marl_cavg, mappo, ppo): rollouts of whole episodes and PPO
// updates, run by the one training loop of the rl layer (src/rl/loop/training_loop.hpp), which
// also runs the off-policy methods (cavg/rl/offpolicy/ddpg.hpp) and owns metrics.csv, seeds.csv,
// the checkpoint and the exact resume for both; loading a trained policy for evaluation. The
// method registry (cavg/rl/methods.hpp) picks between the two by method.
//
// Run directory written by train() and train_off_policy() (interface.md):
//   <out>/metrics.csv            one row per update, rewritten atomically after every update
//   <out>/seeds.csv              the episode seeds of every update (and worker), written with it
//   <out>/checkpoints/latest.ckpt  parameters, Adam state and a blob holding the counters (update,
//                                episodes, env steps, cumulative wall time) and the RNG states;
//                                written atomically every train.checkpoint_every updates, at the
//                                end and on a stop request.
// config.yaml, sumo.txt and eval/ belong to the CLI; which directory may be trained into or
// resumed, its lock and resume.log belong to run::RunDir (cavg/run/run_dir.hpp).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/env/multi_agent_env.hpp"
#include "cavg/nn/param_store.hpp"
#include "cavg/rl/parallel/grad_reducer.hpp"
#include "cavg/run/episodes.hpp"

namespace cavg::rl {

/// First columns of metrics.csv (interface.md), then PpoStats::names(), then "log_std_mean" and
/// the throughput "env_steps_per_s". wall_s and env_steps_per_s are the only columns that are not
/// deterministic.
std::string metrics_header();

struct TrainOptions {
  std::string out_dir;  ///< run directory (created if missing)
  bool resume = false;  ///< continue the run in out_dir from checkpoints/latest.ckpt
  /// On a resume, called on worker 0 with the checkpoint's update once the checkpoint and
  /// metrics.csv have been validated and before anything in out_dir is written (the caller
  /// records the resume there); may be empty.
  std::function<void(int update)> on_resume;
  /// Polled between updates; when it returns true, a checkpoint is written and train() returns.
  std::function<bool()> stop_requested;
  /// Called after every update: (update index 1-based, total updates, that update's return_mean).
  std::function<void(int, int, double)> progress;
  /// Data-parallel training (not owned; nullptr = single process). See "Data-parallel runs" below.
  GradientReducer* reducer = nullptr;
  /// Observer called on every worker after each update's optimiser steps with the policy's
  /// parameters (e.g. to check that the workers agree); may be empty.
  std::function<void(int, const nn::ParamStore&)> after_update;
  /// The run's identity (cavg/common/identity.hpp), written into every checkpoint's blob as the
  /// lines "run_id ID" and "config_hash H" after its header; empty = none (tests, Python).
  std::string run_id, config_hash;
};

/// The identity a checkpoint carries ("" when it carries none: written before run ids, or without
/// one). InputError naming the file when it is not a readable checkpoint.
struct CheckpointIdentity {
  std::string run_id, config_hash;
};
CheckpointIdentity read_checkpoint_identity(const std::string& file);

struct TrainResult {
  int updates = 0;        ///< updates completed in the run (including those before a resume)
  int total_updates = 0;  ///< ceil(train.episodes / train.episodes_per_update)
  int episodes = 0;
  std::int64_t env_steps = 0;
  bool stopped = false;  ///< returned early on a stop request
  double last_return_mean = 0.0;
  std::string checkpoint;  ///< path of the checkpoint written last
};

/// Trains cfg.method.name on `env` (whose dims() must match the config's scenario). Episode e
/// (0-based over the run) uses seed derive_seed(cfg.seed, kTrainEpisodes, e); update k collects
/// episodes [k*P, min((k+1)*P, train.episodes)) with P = train.episodes_per_update.
/// Errors: ConfigError naming method.name for methods it cannot train (idm; ddpg/maddpg are
/// off-policy); InputError naming the file when resuming from a directory that is not a run
/// (no metrics.csv with the expected header, no checkpoint), from a checkpoint of another
/// architecture or a corrupt/truncated one, or when metrics.csv holds fewer rows than the
/// checkpoint's update count; InputError when a fresh run would overwrite a run in out_dir that
/// has a checkpoint (a directory whose run never reached one is started afresh); RuntimeError on non-finite losses/gradients (nothing is written for that update).
/// Nothing in out_dir is modified before the resume inputs are validated.
///
/// Data-parallel runs (options.reducer with K workers; all workers call train() together, each
/// with its own env): every worker collects the update's episodes itself, so an update sees K
/// times the data of a single process: worker r's episode e uses
/// derive_seed(cfg.seed, kTrainEpisodes, e, r) (worker 0's seeds are the single-process ones) and
/// its actions/minibatch shuffles the rank-r streams of kPolicy/kMinibatch; the parameters start
/// equal (kInit) and the PPO update averages the gradients (PpoLearner::set_reducer), so they stay
/// bit-identical (checked after every update: RuntimeError otherwise). metrics.csv counts
/// episodes and env_steps over all workers, its episode metrics summarise every worker's episodes
/// (rank order), env_steps_per_s is all workers' steps per wall second. Only worker 0 touches
/// out_dir: metrics.csv, seeds.csv and the checkpoint, which also holds every worker's RNG
/// states; a resume needs the same K (InputError otherwise) and worker 0 broadcasts the loaded
/// state. A stop request on any worker stops all of them after the same update. With K = 1 the
/// run equals the reducer-less run exactly (timing columns aside). Any error other than those the
/// workers raise together (config errors, non-finite losses) leaves the other workers blocked in
/// a collective: the caller must abort the group (ParallelSession::abort_group).
///
/// <out>/seeds.csv (every run): "update,rank,episode,seed", one row per collected episode.
TrainResult train(const Config& cfg, env::MultiAgentEnv& env, const TrainOptions& options);

/// Loads <run_dir>/checkpoints/latest.ckpt into the policy of cfg.method.name for `dims` and
/// returns a deterministic (mean-action, clipped to the bounds) policy for run::run_episodes.
/// InputError naming the file when it is missing, corrupt or of another architecture.
run::PolicyFn load_policy(const std::string& run_dir, const Config& cfg, const env::EnvDims& dims);

/// Path of the checkpoint train() writes in `run_dir`.
std::string checkpoint_path(const std::string& run_dir);

}  // namespace cavg::rl
