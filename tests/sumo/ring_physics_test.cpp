// Human-only ring physics on real SUMO: analytic equilibria (stable rings) and stop-and-go waves
// (the unstable 230 m ring), scenarios.md section 2.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "cavg/env/sumo_env.hpp"
#include "cavg/scenario/equilibrium.hpp"
#include "cavg/sim/idm.hpp"
#include "sumo_test_util.hpp"

namespace cavg {
namespace {

struct RingStats {
  double mean = 0, min = 0, max = 0;
};

RingStats run_ring(double length_m, double noise, int steps, std::uint64_t seed) {
  Config c = testing::ring_config(length_m, 0, noise);
  c.env.horizon = steps;
  env::SumoMultiAgentEnv e(c, testing::scratch_dir());
  e.reset(seed);
  Eigen::VectorXf act = Eigen::VectorXf::Zero(e.dims().max_agents);
  for (int k = 0; k < steps; ++k) e.step(act);
  RingStats s;
  s.min = 1e9;
  s.max = -1e9;
  for (int i = 0; i < e.vehicle_count(); ++i) {
    const double v = e.vehicles()[i].speed_mps;
    s.mean += v;
    s.min = std::min(s.min, v);
    s.max = std::max(s.max, v);
  }
  s.mean /= e.vehicle_count();
  return s;
}

TEST(RingPhysics, AnalyticEquilibriumMatchesSpecTable) {
  const HumanConfig p;
  EXPECT_NEAR(scenario::idm_equilibrium_speed(p, 230, 22, 5), 3.45, 0.01);
  EXPECT_NEAR(scenario::idm_equilibrium_speed(p, 220, 22, 5), 3.00, 0.01);
  EXPECT_NEAR(scenario::idm_equilibrium_speed(p, 270, 22, 5), 5.27, 0.01);
  EXPECT_NEAR(scenario::idm_equilibrium_speed(p, 400, 22, 5), 11.06, 0.01);
  EXPECT_NEAR(scenario::idm_equilibrium_speed(p, 500, 22, 5), 15.14, 0.01);
}

TEST(RingPhysics, NoiselessRing400SettlesAtEquilibrium) {
  const RingStats s = run_ring(400.0, 0.0, 2500, 1);
  std::printf("L=400: mean %.3f min %.3f max %.3f m/s (analytic 11.06)\n", s.mean, s.min, s.max);
  EXPECT_NEAR(s.mean, 11.06, 0.02 * 11.06);
  EXPECT_NEAR(s.min, 11.06, 0.02 * 11.06);
  EXPECT_NEAR(s.max, 11.06, 0.02 * 11.06);
}

TEST(RingPhysics, NoiselessRing500SettlesAtEquilibrium) {
  const RingStats s = run_ring(500.0, 0.0, 2500, 1);
  std::printf("L=500: mean %.3f min %.3f max %.3f m/s (analytic 15.14)\n", s.mean, s.min, s.max);
  EXPECT_NEAR(s.mean, 15.14, 0.02 * 15.14);
  EXPECT_NEAR(s.min, 15.14, 0.02 * 15.14);
  EXPECT_NEAR(s.max, 15.14, 0.02 * 15.14);
}

TEST(RingPhysics, NoisyRing230FormsStopAndGoWaves) {
  const RingStats s = run_ring(230.0, 0.2, 3000, 7);
  std::printf("L=230 noise 0.2: mean %.3f min %.3f max %.3f m/s\n", s.mean, s.min, s.max);
  EXPECT_LT(s.min, 0.5);           // some vehicle near a stop
  EXPECT_GT(s.max - s.min, 3.0);   // large speed spread
  EXPECT_LT(s.mean, 3.45);         // below the uniform-flow equilibrium
}

}  // namespace
}  // namespace cavg
