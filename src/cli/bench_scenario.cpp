// cavg bench --scenario CONFIG: the env step on a config's open network against bare SUMO.
#include <cstdio>
#include <utility>

#include "cavg/common/config.hpp"
#include "cavg/common/files.hpp"
#include "cavg/env/bench.hpp"
#include "cli/args.hpp"
#include "cli/bench_figures.hpp"

namespace cavg::cli {

JsonObject bench_scenario_figure(const std::string& config, const std::string& work, bool json,
                                 int reps) {
  const Config cfg = load_config(config);
  constexpr int kSteps = 1000;
  const env::EnvBenchResult r =
      env::run_scenario_env_bench(cfg, path_join(work, "scenario"), kSteps, reps > 0 ? reps : 7);
  if (!json)
    std::printf(
        "env step (%s, %s; median, min-max of %d interleaved blocks of %d steps after a %d-step "
        "warm-up): %s us   bare SUMO step: %s us   ratio %s   %s env steps/s\n",
        cfg.scenario.name.c_str(), config.c_str(), r.reps, r.steps, cfg.env.warmup_steps,
        format_spread(r.env_us).c_str(), format_spread(r.sumo_us).c_str(),
        format_spread(r.ratios, "%.3f").c_str(), format_spread(r.steps_per_s, "%.0f").c_str());
  JsonObject j;
  j.set("config", config).set("scenario", cfg.scenario.name);
  return env_bench_fields(std::move(j), r).set("sumo_version", r.sumo_version);
}

int bench_scenario_command(const Args& a, const std::string& work) {
  const JsonObject j = bench_scenario_figure(a.scenario, work, a.json, a.reps);
  if (a.json) std::fputs(JsonObject().set("scenario", j).dump().c_str(), stdout);
  return 0;
}

}  // namespace cavg::cli
