#include "cavg/env/bench.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "cavg/common/config.hpp"
#include "cavg/env/sumo_env.hpp"
#include "cavg/sim/libsumo_session.hpp"

namespace cavg::env {

EnvBenchResult run_env_bench(const std::string& work_dir, int steps, int warmup_steps,
                             const std::string& netconvert) {
  using Clock = std::chrono::steady_clock;
  Config cfg;
  cfg.scenario.name = ScenarioName::kRing;
  cfg.scenario.ring.length_min_m = cfg.scenario.ring.length_max_m = 230.0;
  cfg.traffic.vehicles = 22;
  cfg.traffic.penetration = 17.0 / 22.0;
  cfg.traffic.max_agents = 22;
  cfg.method.name = MethodName::kMarlCavg;
  cfg.env.warmup_steps = warmup_steps;
  cfg.env.horizon = steps;
  cfg.sumo.netconvert = netconvert;
  EnvBenchResult res;
  res.steps = steps;
  std::vector<std::string> args;
  scenario::ScenarioSpec spec;
  {
    SumoMultiAgentEnv env(cfg, work_dir);
    env.reset(1);
    args = env.sumo_args();
    res.sumo_version = env.sumo_version();
    const Eigen::VectorXf actions = Eigen::VectorXf::Zero(env.dims().max_agents);
    const auto t0 = Clock::now();
    for (int k = 0; k < steps; ++k) env.step(actions);
    res.env_step_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / steps;
    spec = scenario::build_ring(cfg, 230.0);
  }
  {
    sim::LibsumoSession s;
    s.start(args);
    for (const auto& v : spec.vehicles) {
      sim::VehicleInsert ins;
      ins.id = v.id;
      ins.route_id = v.route_id;
      ins.type_id = v.cav ? "cav" : "human";
      ins.depart_lane = std::to_string(v.lane);
      char buf[32];
      std::snprintf(buf, sizeof(buf), "%.6f", v.pos_m);
      ins.depart_pos = buf;
      s.add_vehicle(ins);
    }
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
    res.sumo_step_us = timed_us / steps;
    s.close();
  }
  res.ratio = res.env_step_us / res.sumo_step_us;
  res.env_steps_per_s = 1e6 / res.env_step_us;
  return res;
}

}  // namespace cavg::env
