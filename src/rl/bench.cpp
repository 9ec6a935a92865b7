#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // GCC 12 false positive inside Eigen

#include "cavg/rl/bench.hpp"

#include <chrono>

#include "runner.hpp"

namespace cavg::rl {

TrainBenchResult bench_training(const Config& cfg, env::MultiAgentEnv& env,
                                const TrainBenchSettings& settings) {
  OnPolicyRunner runner(cfg, env);
  TrainBenchResult r;
  const int per_update = std::max(1, cfg.train.episodes_per_update);
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < settings.updates; ++k) {
    runner.collect(k * per_update, per_update, settings.max_steps_per_episode);
    runner.update(k + 1);
  }
  r.total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.updates = settings.updates;
  r.env_steps = runner.steps;
  r.samples = runner.samples;
  r.sim_s = runner.sim_s;
  r.inference_s = runner.inference_s;
  r.update_s = runner.update_s;
  r.env_steps_per_s = r.total_s > 0 ? static_cast<double>(r.env_steps) / r.total_s : 0.0;
  return r;
}

}  // namespace cavg::rl
