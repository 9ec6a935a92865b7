#include "cavg/env/bench.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <stdexcept>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "cavg/env/sumo_env.hpp"
#include "cavg/sim/libsumo_session.hpp"
#include "env/initial_vehicles.hpp"

namespace cavg::env {

namespace {

using Clock = std::chrono::steady_clock;

Config ring_v2_bench_config(int steps, int warmup_steps, const std::string& netconvert) {
  Config cfg;
  cfg.scenario.name = "ring";
  cfg.scenario.ring.length_min_m = cfg.scenario.ring.length_max_m = 230.0;
  cfg.traffic.vehicles = 22;
  cfg.traffic.penetration = 17.0 / 22.0;
  cfg.traffic.max_agents = 22;
  cfg.method.name = "marl_cavg";
  cfg.env.warmup_steps = warmup_steps;
  cfg.env.horizon = steps;
  cfg.sumo.netconvert = netconvert;
  return cfg;
}

// Resets `env` (with its warm-up) and times `steps` steps of zero actions. Returns microseconds
// per step; fills the SUMO arguments and version on the way.
double timed_zero_steps(SumoMultiAgentEnv& env, int steps, std::vector<std::string>& args,
                        std::string& version) {
  env.reset(1);
  args = env.sumo_args();
  version = env.sumo_version();
  const Eigen::VectorXf actions = Eigen::VectorXf::Zero(env.dims().max_agents);
  const auto t0 = Clock::now();
  for (int k = 0; k < steps; ++k) env.step(actions);
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / steps;
}

double env_block(const Config& cfg, const std::string& work_dir, int steps,
                 std::vector<std::string>& args, std::string& version) {
  SumoMultiAgentEnv env(cfg, work_dir);
  return timed_zero_steps(env, steps, args, version);
}

// One bare-SUMO block on the env's network and initial vehicles: SUMO's IDM drives everyone,
// only Simulation::step is timed.
double bare_block(const std::vector<std::string>& args, const scenario::ScenarioSpec& spec,
                  int steps, int warmup_steps) {
  sim::LibsumoSession s;
  s.start(args);
  insert_initial_vehicles(s, spec);
  // The routes go twice round the ring; without re-routing the vehicles would leave the network
  // after about two laps and the bare step would be timed on an emptying ring. Every
  // kRerouteEvery steps (untimed) each vehicle on a normal edge gets the loop route starting at
  // its edge, so all of them stay for the whole run (lane_id throws if one has left).
  constexpr int kRerouteEvery = 50;
  std::string lane;
  auto reroute = [&] {
    for (const auto& v : spec.vehicles) {
      s.lane_id(v.id, lane);
      if (lane.empty() || lane[0] == ':') continue;
      const auto loop = spec.loop_route_of_edge.find(lane.substr(0, lane.rfind('_')));
      if (loop != spec.loop_route_of_edge.end()) s.set_route_id(v.id, loop->second);
    }
  };
  for (int k = 0; k < warmup_steps + 1; ++k) {
    if (k % kRerouteEvery == 0) reroute();
    s.step();
  }
  double timed_us = 0.0;
  for (int k = 0; k < steps;) {
    reroute();
    const int n = std::min(kRerouteEvery, steps - k);
    const auto t0 = Clock::now();
    for (int i = 0; i < n; ++i) s.step();
    timed_us += std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    k += n;
  }
  reroute();
  s.close();
  return timed_us / steps;
}

// One env block on a compiled open network.
double scenario_env_block(const Config& cfg, const scenario::CompiledScenario& sc, int steps,
                          std::vector<std::string>& args, std::string& version) {
  SumoMultiAgentEnv env(cfg, sc);
  return timed_zero_steps(env, steps, args, version);
}

// One bare block on an open network: the demand of its files, SUMO drives everyone.
double scenario_bare_block(const std::vector<std::string>& args, int steps, int warmup_steps) {
  sim::LibsumoSession s;
  s.start(args);
  for (int k = 0; k < warmup_steps + 1; ++k) s.step();
  const auto t0 = Clock::now();
  for (int k = 0; k < steps; ++k) s.step();
  const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  s.close();
  return us / steps;
}

// The spreads and medians of `res` from its per-repetition figures.
void finish(EnvBenchResult& res, const std::vector<double>& ratios,
            const std::vector<double>& per_s) {
  res.env_us = spread_of(res.env_us_reps);
  res.sumo_us = spread_of(res.sumo_us_reps);
  res.ratios = spread_of(ratios);
  res.steps_per_s = spread_of(per_s);
  res.env_step_us = res.env_us.median;
  res.sumo_step_us = res.sumo_us.median;
  res.ratio = res.ratios.median;
  res.env_steps_per_s = res.steps_per_s.median;
}

// `reps` repetitions of an env block and a bare-SUMO block, interleaved: the env first in even
// repetitions (and while the SUMO arguments the bare block replays are not known yet), the bare
// block first in odd ones, so that a drift of the machine's speed weighs on both.
template <class EnvBlock, class BareBlock>
void run_interleaved(EnvBenchResult& res, int reps, const std::vector<std::string>& args,
                     EnvBlock env_block_fn, BareBlock bare_block_fn) {
  std::vector<double> ratios, per_s;
  for (int r = 0; r < reps; ++r) {
    double env_us = 0.0, bare_us = 0.0;
    if (r % 2 == 0 || args.empty()) {
      env_us = env_block_fn();
      bare_us = bare_block_fn();
    } else {
      bare_us = bare_block_fn();
      env_us = env_block_fn();
    }
    res.env_us_reps.push_back(env_us);
    res.sumo_us_reps.push_back(bare_us);
    ratios.push_back(env_us / bare_us);
    per_s.push_back(1e6 / env_us);
  }
  finish(res, ratios, per_s);
}

}  // namespace

EnvBenchResult run_scenario_env_bench(const Config& cfg_in, const std::string& work_dir,
                                      int steps, int reps) {
  if (reps < 1 || steps < 1)
    throw std::invalid_argument("run_scenario_env_bench: reps and steps must be >= 1");
  Config cfg = cfg_in;
  cfg.env.horizon = steps;
  const scenario::CompiledScenario sc(cfg, work_dir);
  if (sc.facts().closed)
    throw ConfigError(cfg.source, "scenario.name",
                      "'" + cfg.scenario.name + "' is a closed network: its figure is `cavg bench "
                      "--only env`; --scenario takes an open one");
  EnvBenchResult res;
  res.steps = steps;
  res.reps = reps;
  std::vector<std::string> args;
  run_interleaved(
      res, reps, args,
      [&] { return scenario_env_block(cfg, sc, steps, args, res.sumo_version); },
      [&] { return scenario_bare_block(args, steps, cfg.env.warmup_steps); });
  return res;
}

EnvBenchResult run_env_bench(const std::string& work_dir, int steps, int warmup_steps,
                             const std::string& netconvert, int reps) {
  if (reps < 1 || steps < 1)
    throw std::invalid_argument("run_env_bench: reps and steps must be >= 1");
  const Config cfg = ring_v2_bench_config(steps, warmup_steps, netconvert);
  const scenario::ScenarioSpec spec = scenario::build_ring(cfg, 230.0);
  EnvBenchResult res;
  res.steps = steps;
  res.reps = reps;
  std::vector<std::string> args;
  run_interleaved(
      res, reps, args, [&] { return env_block(cfg, work_dir, steps, args, res.sumo_version); },
      [&] { return bare_block(args, spec, steps, warmup_steps); });
  return res;
}

}  // namespace cavg::env
