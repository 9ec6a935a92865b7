// Training throughput benchmark (used by `cavg bench`).
#pragma once

#include <cstdint>
#include <string>

#include "cavg/common/config.hpp"
#include "cavg/env/multi_agent_env.hpp"
#include "cavg/rl/parallel/grad_reducer.hpp"

namespace cavg::rl {

struct TrainBenchSettings {
  int updates = 2;  ///< timed updates (each collects train.episodes_per_update episodes)
  int max_steps_per_episode = 0;  ///< > 0: cap on decision steps per episode (shorter benchmark)
  /// Data-parallel benchmark (not owned; nullptr = one process): every worker runs the cycles on
  /// its own env with the averaged update of train() and the result describes the whole group.
  GradientReducer* reducer = nullptr;
};

struct TrainBenchResult {
  int updates = 0;
  std::int64_t env_steps = 0;    ///< decision steps collected
  std::int64_t samples = 0;      ///< alive agent samples (units) collected
  double total_s = 0.0;          ///< wall time of rollouts and updates
  double sim_s = 0.0;            ///< inside env.reset() and env.step()
  double reset_s = 0.0;          ///< inside env.reset() (warm-up included; part of sim_s)
  double sumo_s = 0.0;           ///< "simulation": inside the traffic simulator's calls during
                                 ///< env.step() (SUMO's step, getters, setters; part of sim_s)
  double env_s = 0.0;            ///< "env": env.step()'s own code (observations, adjacency,
                                 ///< reward, human IDM) = sim_s - reset_s - sumo_s
  double inference_s = 0.0;      ///< the acting pass: act() and the critic's passes (with 2
                                 ///< threads, only the wait for their background job)
  double update_s = 0.0;         ///< GAE and the PPO update
  double collective_s = 0.0;     ///< inside the reducer's collectives during updates (part of update_s)
  double env_steps_per_s = 0.0;  ///< env_steps / total_s (including updates)
  double update_gemm_flops = 0.0;  ///< GEMM FLOPs of the updates (PpoStats::gemm_flops, summed)
  double update_cpu_s = 0.0;       ///< the process's CPU time inside the updates (both lanes)
  /// update_gemm_flops / update_cpu_s * 1e-9: GFLOP/s per CPU-second of the update (this
  /// worker's). CPU time, not wall time, so that on a shared machine the figure does not count
  /// the time the process waited for a core.
  double update_gflops = 0.0;
  /// A plain Eigen float GEMM (4096 x 128) * (128 x 64) timed right after the updates (0.5 s of
  /// thread CPU time), and update_gflops as a fraction of it: the end-to-end efficiency of the
  /// update.
  double gemm_gflops = 0.0;
  double update_gemm_ratio = 0.0;
  /// Wall time inside the layers' matrix products during the updates (nn::product_seconds),
  /// its share of update_cpu_s, and update_gemm_flops over it: the rate of the products alone.
  double update_product_s = 0.0;
  double update_product_share = 0.0;
  double product_gflops = 0.0;
  int ranks = 1;                 ///< worker processes
};

/// The largest of the per-step costs simulation (sumo_s), env (env_s), inference, update and
/// reset: "simulation", "env", "inference", "update" or "reset".
const char* largest_cost(const TrainBenchResult& r);

/// Turns on the env's simulator timing (MultiAgentEnv::set_sim_timing) for the run and off after.
/// With a reducer of K workers: env_steps and samples are summed over the workers, total_s is the
/// slowest worker's, sim/inference/update seconds are the workers' means, env_steps_per_s is the
/// group's (summed steps / total_s); every worker gets the same result. ranks = K.
/// Runs `settings.updates` rollout+update cycles of cfg.method.name on `env` (nothing written to
/// disk) and times them. Episode seeds as in training. ConfigError as train() for bad methods.
TrainBenchResult bench_training(const Config& cfg, env::MultiAgentEnv& env,
                                const TrainBenchSettings& settings);

struct OffPolicyBenchResult {
  std::string method;
  int episodes = 0;              ///< timed episodes
  std::int64_t env_steps = 0;    ///< env steps of the timed episodes
  std::int64_t grad_steps = 0;   ///< gradient steps taken in them
  double total_s = 0.0;          ///< wall time of the timed episodes (env, actions, gradient steps)
  double env_steps_per_s = 0.0;  ///< env_steps / total_s, gradient steps included
};

/// The off-policy training throughput of cfg.method.name (ddpg or maddpg) on `env`: untimed
/// episodes until the warm start (train.warm_start_steps) is over and the replay holds a batch,
/// then `timed_episodes` episodes timed as training runs them (a gradient step every
/// train.update_every_steps env steps). Nothing is written to disk. ConfigError as train().
OffPolicyBenchResult bench_off_policy(const Config& cfg, env::MultiAgentEnv& env,
                                      int timed_episodes);

}  // namespace cavg::rl
