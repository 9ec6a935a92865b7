// A ring length range draws an integer length per reset (Flow's training set-up): the network is
// generated once per length, SUMO reloads it, and the length follows the episode seed.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>

#include "cavg/env/sumo_env.hpp"
#include "sumo_test_util.hpp"

namespace cavg::testing {
namespace {

TEST(RingRange, LengthIsDrawnPerResetFromTheSeed) {
  Config cfg = ring_config(230.0, 4, 0.2);
  cfg.scenario.ring.length_min_m = 220.0;
  cfg.scenario.ring.length_max_m = 270.0;
  cfg.traffic.max_agents = 4;
  cfg.env.horizon = 5;
  const std::string dir = scratch_dir();
  env::SumoMultiAgentEnv env(cfg, dir);
  std::set<double> lengths;
  std::vector<double> first;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    env.reset(seed);
    const double L = env.ring_length_m();
    EXPECT_GE(L, 220.0);
    EXPECT_LE(L, 270.0);
    EXPECT_EQ(L, std::floor(L)) << "integer length";
    // The lap of the loaded network is L plus the four 0.1 m junction lanes.
    EXPECT_NEAR(env.network_length_m(), L + 0.4, 1e-6);
    lengths.insert(L);
    first.push_back(L);
    while (!env.step(Eigen::VectorXf::Zero(4)).done) {
    }
  }
  EXPECT_GE(lengths.size(), 3u) << "8 seeds should give several lengths";
  // Same seeds, same lengths.
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    env.reset(seed);
    EXPECT_EQ(env.ring_length_m(), first[seed - 1]);
  }
  // One generated network per distinct length (plus the one the constructor sizes the env with).
  int nets = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) nets += e.is_directory();
  EXPECT_LE(nets, static_cast<int>(lengths.size()) + 1);
  for (double L : lengths)
    EXPECT_TRUE(std::filesystem::exists(dir + "/ring_L" + std::to_string(static_cast<int>(L))))
        << L;
}

}  // namespace
}  // namespace cavg::testing
