// The human-only baselines calibrated against Flow's benchmarks on SUMO 1.15 (scenarios.md
// section 7): every vehicle, CAVs included, driven as a human (the IDM baseline), with the
// scenario's default vTypes, speed modes and human controller. Episode seeds 1001.. are used by no
// evaluation (evaluation seeds derive from the run seed).
#include <gtest/gtest.h>

#include <cstdio>

#include "cavg/env/sumo_env.hpp"
#include "sumo_test_util.hpp"

namespace cavg {
namespace {

struct HumanOnly {
  double speed_mps = 0.0;   ///< mean over episodes of the per-step mean speed of all vehicles
  double outflow_vph = 0.0; ///< arrivals during the horizon, per hour
  int collisions = 0;
};

HumanOnly run_human_only(Config cfg, int episodes) {
  cfg.method.name = "idm";
  env::SumoMultiAgentEnv e(cfg, testing::scratch_dir());
  HumanOnly r;
  Eigen::VectorXf act = Eigen::VectorXf::Zero(e.dims().max_agents);
  for (int ep = 0; ep < episodes; ++ep) {
    e.reset(1001 + ep);
    double speed = 0.0;
    long arrived = 0;
    int steps = 0;
    while (!e.output().done) {
      const env::EnvOutput& o = e.step(act);
      speed += o.info.mean_speed_mps;
      arrived += o.info.arrived;
      r.collisions += o.info.collisions;
      ++steps;
    }
    r.speed_mps += speed / steps / episodes;
    r.outflow_vph += arrived / (steps * cfg.env.sim_step_s) * 3600.0 / episodes;
  }
  return r;
}

TEST(Calibration, FigureEightHumanOnlySpeedMatchesFlowBenchmark) {
  Config cfg = testing::eight_config();
  cfg.traffic.max_agents = 7;
  cfg.env.horizon = 1500;
  EXPECT_EQ(cfg.human.speed_mode, 25);  // right of way at the crossing
  const HumanOnly r = run_human_only(cfg, 3);
  std::printf("figure eight human-only: %.3f m/s (Flow 4.18, paper's IDM 4.53)\n", r.speed_mps);
  // Flow's 4.18 to the paper's 4.53 m/s, +-10 %; the previous set-up (speed mode 1) gave 3.55.
  EXPECT_GE(r.speed_mps, 3.76);
  EXPECT_LE(r.speed_mps, 4.98);
  EXPECT_EQ(r.collisions, 0);
}

TEST(Calibration, MergeHumanOnlyOutflowAndSpeedMatchFlowBenchmark) {
  Config cfg = testing::merge_config(2000, 0.25);
  cfg.traffic.max_agents = 24;
  cfg.env.warmup_steps = 3000;  // the scenario's default
  cfg.env.horizon = 1200;
  EXPECT_EQ(cfg.human.controller, HumanController::kSumo);
  const HumanOnly r = run_human_only(cfg, 2);
  std::printf("merge-v2 human-only: %.3f m/s (Flow 7.39), outflow %.0f veh/h (about 1550)\n",
              r.speed_mps, r.outflow_vph);
  EXPECT_NEAR(r.outflow_vph, 1550.0, 155.0);
  EXPECT_NEAR(r.speed_mps, 7.39, 0.25 * 7.39);
  EXPECT_EQ(r.collisions, 0);
}

TEST(Calibration, MergeWithFlowIdmHumansIsTheUncalibratedBaseline) {
  // The set-up before calibration (Flow-IDM humans, accel 1.0, decel 1.5, minGap 2.5, 120 s
  // warm-up) stays reachable by config and stays well below Flow's outflow: the calibration test
  // above is not passing by accident of the network.
  Config cfg = testing::merge_config(2000, 0.25);
  cfg.traffic.max_agents = 24;
  cfg.human.controller = HumanController::kIdm;
  cfg.human.vtype.accel_mps2 = 1.0;
  cfg.human.vtype.decel_mps2 = 1.5;
  cfg.human.vtype.speed_dev = 0.0;
  cfg.env.warmup_steps = 1200;
  cfg.env.horizon = 600;
  const HumanOnly r = run_human_only(cfg, 1);
  std::printf("merge-v2 Flow-IDM humans: %.3f m/s, outflow %.0f veh/h\n", r.speed_mps,
              r.outflow_vph);
  EXPECT_LT(r.outflow_vph, 1200.0);
}

}  // namespace
}  // namespace cavg
