// Runs the env benchmark once and prints its figures; asserts only sanity (the performance
// targets are reported, not enforced, since the machine is shared).
#include <gtest/gtest.h>

#include <cmath>

#include "cavg/env/bench.hpp"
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

}  // namespace
}  // namespace cavg
