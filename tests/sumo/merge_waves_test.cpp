// Human-only merge at 2000 veh/h: stop-and-go waves travel upstream on the highway
// (scenarios.md section 4). Measurement: every second, the position_m of the most downstream slow
// vehicle (< 5 m/s) on the highway edges inflow_highway/left; a wave front that moves upstream
// makes this position fall while the slow region persists. We count, over 300 s, the maximal runs
// of consecutive seconds with a slow vehicle and require that the slow position moves upstream by
// more than 50 m in total within runs (wave onsets are printed for information).
#include <gtest/gtest.h>

#include <algorithm>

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

}  // namespace
}  // namespace cavg
