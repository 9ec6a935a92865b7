// Human-only merge at 2000 veh/h: stop-and-go waves travel upstream on the highway
// (scenarios.md section 4). Measurement: every second, the position_m of the most downstream slow
// vehicle (< 5 m/s) on the highway edges inflow_highway/left; a wave front that moves upstream
// makes this position fall while the slow region persists. We count, over 300 s, the maximal runs
// of consecutive seconds with a slow vehicle and require that the slow position moves upstream by
// more than 50 m in total within runs (wave onsets are printed for information).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "cavg/env/sumo_env.hpp"
#include "sumo_test_util.hpp"

namespace cavg {
namespace {

TEST(MergeWaves, HumanOnlyWavesTravelUpstream) {
  Config cfg = testing::merge_config(2000, 0.0);
  cfg.env.warmup_steps = 1200;
  cfg.env.horizon = 3000;
  env::SumoMultiAgentEnv e(cfg, testing::scratch_dir());
  e.reset(11);
  Eigen::VectorXf act = Eigen::VectorXf::Zero(e.dims().max_agents);
  std::vector<double> slow_front;  // per second: max position of a slow highway vehicle, -1 none
  long arrived = 0;
  for (int k = 1; k <= cfg.env.horizon; ++k) {
    const env::EnvOutput& o = e.step(act);
    arrived += o.info.arrived;
    if (k % 10) continue;
    double front = -1.0;
    for (int i = 0; i < e.vehicle_count(); ++i) {
      const env::VehicleRecord& v = e.vehicles()[i];
      if ((v.edge == "left" || v.edge == "inflow_highway") && v.speed_mps < 5.0)
        front = std::max(front, v.position_m);
    }
    slow_front.push_back(front);
  }
  // Upstream travel: within a run of seconds with slow vehicles, the sum of position decreases.
  double upstream_m = 0.0;
  int waves = 0;
  for (size_t t = 1; t < slow_front.size(); ++t) {
    if (slow_front[t] >= 0 && slow_front[t - 1] >= 0 && slow_front[t] < slow_front[t - 1])
      upstream_m += slow_front[t - 1] - slow_front[t];
    if (slow_front[t] >= 0 && slow_front[t - 1] < 0) ++waves;
  }
  const double outflow_vph = arrived / (cfg.env.horizon * cfg.env.sim_step_s) * 3600.0;
  std::printf("merge 2000 veh/h human-only: wave onsets %d, upstream travel of slow fronts %.0f m, "
              "outflow %.0f veh/h\n",
              waves, upstream_m, outflow_vph);
  EXPECT_GT(upstream_m, 50.0);
  EXPECT_LT(outflow_vph, 2000.0);
}

// The insertion backlog (StepInfo::waiting, SUMO's pending vehicles): a highway inflow of 5000
// veh/h (one vehicle due every 0.72 s) cannot all enter one lane at departSpeed 10 m/s, so
// vehicles queue outside. Every vehicle due so far is either waiting, in the network or gone:
// due = floor(t / 0.72) + 1 highway and floor(t / 36) + 1 ramp vehicles (flows start at t = 0),
// up to the one vehicle a flow may emit within the step. At 500 veh/h nothing waits.
TEST(MergeBacklog, VehiclesDueButNotInsertedWaitOutside) {
  for (const double inflow : {5000.0, 500.0}) {
    Config cfg = testing::merge_config(inflow, 0.0);
    cfg.env.warmup_steps = 0;
    cfg.env.horizon = 600;
    env::SumoMultiAgentEnv e(cfg, testing::scratch_dir());
    e.reset(5);
    Eigen::VectorXf act = Eigen::VectorXf::Zero(e.dims().max_agents);
    int max_waiting = 0;
    for (int k = 1; k <= cfg.env.horizon; ++k) {
      const env::EnvOutput& o = e.step(act);
      max_waiting = std::max(max_waiting, o.info.waiting);
      if (k % 100) continue;
      const double t = o.info.time_s;
      const int due = static_cast<int>(std::floor(t / (3600.0 / inflow) + 1e-9)) + 1 +
                      static_cast<int>(std::floor(t / 36.0 + 1e-9)) + 1;
      const long seen = o.info.waiting + e.vehicle_count() + e.arrived_total();
      EXPECT_LE(std::abs(seen - due), 2) << "inflow " << inflow << " t " << t << ": waiting "
                                         << o.info.waiting << ", in the network "
                                         << e.vehicle_count() << ", arrived " << e.arrived_total();
    }
    std::printf("merge %.0f veh/h, 60 s: at most %d vehicles waiting to enter, %d in the network\n",
                inflow, max_waiting, e.vehicle_count());
    if (inflow > 2500)
      EXPECT_GT(max_waiting, 30) << "60 s at 5000 veh/h: more than 2500 veh/h stay out";
    else
      EXPECT_LE(max_waiting, 1);
  }
}

}  // namespace
}  // namespace cavg
