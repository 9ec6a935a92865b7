// Runs the env benchmark once and prints its figures; asserts only sanity (the performance
// targets are reported, not enforced, since the machine is shared).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "cavg/env/bench.hpp"
#include "cavg/env/sumo_env.hpp"
#include "sumo_test_util.hpp"

namespace cavg {
namespace {

TEST(EnvBench, InterleavedBlocksGiveMedianAndSpreadOfEveryFigure) {
  const env::EnvBenchResult r = env::run_env_bench(testing::scratch_dir(), 500, 50, "netconvert", 3);
  std::printf("env step %s us, bare SUMO step %s us, ratio %s (%s)\n",
              format_spread(r.env_us).c_str(), format_spread(r.sumo_us).c_str(),
              format_spread(r.ratios, "%.3f").c_str(), r.sumo_version.c_str());
  ASSERT_EQ(r.reps, 3);
  ASSERT_EQ(r.env_us_reps.size(), 3u);
  ASSERT_EQ(r.sumo_us_reps.size(), 3u);
  std::vector<double> ratios;
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(r.env_us_reps[i], 0.0);
    EXPECT_GT(r.sumo_us_reps[i], 0.0);
    ratios.push_back(r.env_us_reps[i] / r.sumo_us_reps[i]);
  }
  std::sort(ratios.begin(), ratios.end());
  EXPECT_DOUBLE_EQ(r.ratio, ratios[1]);  // the median of the per-repetition ratios
  EXPECT_DOUBLE_EQ(r.ratios.min, ratios[0]);
  EXPECT_DOUBLE_EQ(r.ratios.max, ratios[2]);
  EXPECT_LE(r.env_us.min, r.env_step_us);
  EXPECT_GE(r.env_us.max, r.env_step_us);
  EXPECT_DOUBLE_EQ(r.env_steps_per_s, r.steps_per_s.median);
  EXPECT_NEAR(r.steps_per_s.median, 1e6 / r.env_step_us, 1e-6 * r.steps_per_s.median);
  EXPECT_NE(r.sumo_version.find("1.15"), std::string::npos);
  EXPECT_THROW(env::run_env_bench(testing::scratch_dir(), 500, 50, "netconvert", 0),
               std::invalid_argument);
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
