// Runs the env benchmark once and prints its figures; asserts only sanity (the performance
// targets are reported, not enforced, since the machine is shared).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "cavg/env/bench.hpp"
#include "cavg/env/sumo_env.hpp"
#include "sumo_test_util.hpp"

namespace cavg {
namespace {

TEST(EnvBench, MeasuresEnvAndBareSumoStep) {
  const env::EnvBenchResult r = env::run_env_bench(testing::scratch_dir(), 3000, 300);
  std::printf("env step %.2f us, bare SUMO step %.2f us, ratio %.3f, %.0f env steps/s (%s)\n",
              r.env_step_us, r.sumo_step_us, r.ratio, r.env_steps_per_s, r.sumo_version.c_str());
  EXPECT_GT(r.env_step_us, 0.0);
  EXPECT_GT(r.sumo_step_us, 0.0);
  EXPECT_TRUE(std::isfinite(r.ratio));
  EXPECT_NE(r.sumo_version.find("1.15"), std::string::npos);
}

// The breakdown of `cavg bench`: sim_busy_s() counts only while timing is on, grows with the
// steps taken, and is a part (not more) of the wall time of the env calls that contain it.
TEST(EnvBench, SimulatorTimeIsMeasuredOnlyWhenSwitchedOnAndIsPartOfTheStep) {
  Config cfg = testing::ring_config(230, 12, 0.2);
  cfg.env.horizon = 200;
  env::SumoMultiAgentEnv env(cfg, testing::scratch_dir());
  const Eigen::VectorXf zero = Eigen::VectorXf::Zero(env.dims().max_agents);
  env.reset(1);
  for (int t = 0; t < 20; ++t) env.step(zero);
  EXPECT_EQ(env.sim_busy_s(), 0.0);  // off by default

  env.set_sim_timing(true);
  const auto t0 = std::chrono::steady_clock::now();
  for (int t = 0; t < 50; ++t) env.step(zero);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double busy50 = env.sim_busy_s();
  EXPECT_GT(busy50, 0.0);
  EXPECT_LT(busy50, wall);
  for (int t = 0; t < 50; ++t) env.step(zero);
  EXPECT_GT(env.sim_busy_s(), busy50);

  env.set_sim_timing(false);
  const double frozen = env.sim_busy_s();
  for (int t = 0; t < 20; ++t) env.step(zero);
  EXPECT_EQ(env.sim_busy_s(), frozen);
}

}  // namespace
}  // namespace cavg
