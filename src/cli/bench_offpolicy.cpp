#include <cstdio>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/common/spread.hpp"
#include "cavg/env/bench.hpp"
#include "cavg/env/sumo_env.hpp"
#include "cavg/rl/bench.hpp"
#include "cli/bench_figures.hpp"

namespace cavg::cli {

Config ring_v2_bench_config(const std::string& method) {
  const MethodConfigEntry* entry = find_method_config(method);
  const bool off_policy = entry && entry->family == MethodFamily::kOffPolicy;
  std::string yaml =
      "scenario: {name: ring}\ntraffic: {penetration: 0.77}\nmethod: {name: " + method +
      "}\nenv: {horizon: 1000, warmup_steps: 100}\n";
  yaml += off_policy ? "train: {episodes_per_update: 1, warm_start_steps: 1000, "
                       "update_every_steps: 1}\n"
                     : "train: {episodes_per_update: 1}\n";
  return parse_config(yaml, "bench:ring-v2:" + method);
}

JsonObject spread_json(const Spread& s) {
  return JsonObject()
      .set("median", s.median)
      .set("min", s.min)
      .set("max", s.max)
      .set("n", static_cast<long long>(s.n));
}

JsonObject env_bench_fields(JsonObject j, const env::EnvBenchResult& r) {
  j.set("steps", r.steps)
      .set("reps", r.reps)
      .set("env_step_us", r.env_step_us)
      .set("sumo_step_us", r.sumo_step_us)
      .set("ratio", r.ratio)
      .set("env_steps_per_s", r.env_steps_per_s)
      .set("env_step_us_spread", spread_json(r.env_us))
      .set("sumo_step_us_spread", spread_json(r.sumo_us))
      .set("ratio_spread", spread_json(r.ratios));
  return j;
}

JsonObject bench_offpolicy_figure(const std::string& work, bool json, int reps) {
  const Config on_cfg = ring_v2_bench_config("marl_cavg");
  const char* methods[] = {"maddpg", "ddpg"};
  const scenario::CompiledScenario scenario(on_cfg, work);  // one network for every run
  std::vector<double> on_rate;
  std::vector<double> rate[2], ratio[2];
  long long grad_steps[2] = {0, 0};
  for (int k = 0; k < reps; ++k) {
    {
      env::SumoMultiAgentEnv e(on_cfg, scenario);
      rl::TrainBenchSettings ts;
      ts.updates = 2;
      on_rate.push_back(rl::bench_training(on_cfg, e, ts).env_steps_per_s);
    }
    for (int m = 0; m < 2; ++m) {
      const Config cfg = ring_v2_bench_config(methods[m]);
      env::SumoMultiAgentEnv e(cfg, scenario);
      const rl::OffPolicyBenchResult r = rl::bench_off_policy(cfg, e, 1);
      rate[m].push_back(r.env_steps_per_s);
      ratio[m].push_back(r.env_steps_per_s > 0 ? on_rate.back() / r.env_steps_per_s : 0.0);
      grad_steps[m] = r.grad_steps;
    }
  }
  const Spread on = spread_of(on_rate);
  JsonObject j;
  j.set("reps", static_cast<long long>(reps)).set("marl_cavg_env_steps_per_s", on.median);
  j.set("marl_cavg_env_steps_per_s_spread", spread_json(on));
  for (int m = 0; m < 2; ++m) {
    const Spread r = spread_of(rate[m]), c = spread_of(ratio[m]);
    j.set(std::string(methods[m]) + "_env_steps_per_s", r.median)
        .set(std::string(methods[m]) + "_env_steps_per_s_spread", spread_json(r))
        .set(std::string(methods[m]) + "_step_cost_ratio", c.median)
        .set(std::string(methods[m]) + "_step_cost_ratio_spread", spread_json(c))
        .set(std::string(methods[m]) + "_grad_steps", grad_steps[m]);
    if (!json)
      std::printf(
          "off-policy training (%s, ring-v2, one gradient step per env step; median, min-max of "
          "%d): %s env steps/s incl. gradient steps (%lld in the timed episode)   cost of an env "
          "step %sx MARL-CAVG's on-policy one (%s env steps/s incl. updates; target <= 2)\n",
          methods[m], reps, format_spread(r, "%.0f").c_str(), grad_steps[m],
          format_spread(c, "%.2f").c_str(), format_spread(on, "%.0f").c_str());
  }
  return j;
}

}  // namespace cavg::cli
