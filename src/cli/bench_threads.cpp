// cavg bench --only threads: the update's two lanes against one thread, in one process.
#include <cstdio>
#include <string>
#include <vector>

#include "cavg/common/files.hpp"
#include "cavg/common/spread.hpp"
#include "cavg/env/sumo_env.hpp"
#include "cavg/nn/lanes.hpp"
#include "cavg/rl/bench.hpp"
#include "cavg/scenario/compiled.hpp"
#include "cli/bench_figures.hpp"

namespace cavg::cli {

rl::TrainBenchResult train_bench_run(const Config& cfg,
                                     const scenario::CompiledScenario& scenario) {
  env::SumoMultiAgentEnv e(cfg, scenario);  // closes before the next run starts a simulation
  rl::TrainBenchSettings ts;
  ts.updates = 2;
  return rl::bench_training(cfg, e, ts);
}

namespace {

rl::TrainBenchResult train_once(const Config& cfg, const scenario::CompiledScenario& scenario,
                                int threads) {
  nn::set_threads(threads);
  return train_bench_run(cfg, scenario);
}

double per_step(double seconds, const rl::TrainBenchResult& r) {
  return r.env_steps > 0 ? 1e6 * seconds / static_cast<double>(r.env_steps) : 0.0;
}

// `reps` pairs on one scenario, the order within a pair alternating (1 then 2, 2 then 1, ...).
JsonObject threads_scenario(const Config& cfg, const std::string& name, const std::string& work,
                            bool json, int reps) {
  const scenario::CompiledScenario scenario(cfg, work);  // netconvert once
  std::vector<double> speed, update, acting, one_sps, two_sps;
  for (int k = 0; k < reps; ++k) {
    rl::TrainBenchResult one, two;
    if (k % 2 == 0) {
      one = train_once(cfg, scenario, 1);
      two = train_once(cfg, scenario, 2);
    } else {
      two = train_once(cfg, scenario, 2);
      one = train_once(cfg, scenario, 1);
    }
    one_sps.push_back(one.env_steps_per_s);
    two_sps.push_back(two.env_steps_per_s);
    speed.push_back(one.env_steps_per_s > 0 ? two.env_steps_per_s / one.env_steps_per_s : 0.0);
    update.push_back(one.update_s > 0 ? per_step(two.update_s, two) / per_step(one.update_s, one)
                                      : 0.0);
    acting.push_back(one.inference_s > 0
                         ? per_step(two.inference_s, two) / per_step(one.inference_s, one)
                         : 0.0);
  }
  const Spread s = spread_of(speed), u = spread_of(update), a = spread_of(acting),
               s1 = spread_of(one_sps), s2 = spread_of(two_sps);
  if (!json)
    std::printf(
        "update threads (marl_cavg, %s; %d pairs of runs in this process, alternating): env "
        "steps/s %s with 1 thread, %s with 2; within each pair, 2 threads over 1: env steps/s "
        "x%s, update time per env step x%s, acting time per env step x%s\n",
        name.c_str(), reps, format_spread(s1, "%.0f").c_str(), format_spread(s2, "%.0f").c_str(),
        format_spread(s, "%.2f").c_str(), format_spread(u, "%.2f").c_str(),
        format_spread(a, "%.2f").c_str());
  return JsonObject()
      .set("scenario", name)
      .set("pairs", static_cast<long long>(reps))
      .set("env_steps_per_s_1", spread_json(s1))
      .set("env_steps_per_s_2", spread_json(s2))
      .set("speedup", spread_json(s))
      .set("update_ratio", spread_json(u))
      .set("acting_ratio", spread_json(a));
}

}  // namespace

JsonObject bench_threads_figure(const std::string& work, bool json, int reps) {
  const int before = nn::threads();
  JsonObject out;
  out.set("ring", threads_scenario(ring_v2_bench_config("marl_cavg"), "ring-v2",
                                   path_join(work, "threads_ring"), json, reps));
  out.set("merge", threads_scenario(merge_train_bench_config(), "merge-v2",
                                    path_join(work, "threads_merge"), json, reps));
  nn::set_threads(before);
  return out;
}

}  // namespace cavg::cli
