// A user's network in the env (scenarios.md section 9): the per-vehicle CAV draw, the features
// along the route and the look-ahead, on the grid example written by the test.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <set>

#include "cavg/env/sumo_env.hpp"
#include "cavg/scenario/user_scenario.hpp"
#include "sumo_test_util.hpp"

namespace cavg {
namespace {

// The ids of the CAVs among the vehicles present after each output of an episode.
std::set<std::string> cav_ids(env::SumoMultiAgentEnv& e, std::uint64_t seed, int* vehicles) {
  std::set<std::string> cavs, all;
  e.reset(seed);
  const Eigen::VectorXf act = Eigen::VectorXf::Zero(e.dims().max_agents);
  for (;;) {
    const env::EnvOutput& o = e.step(act);
    for (int i = 0; i < e.vehicle_count(); ++i) {
      all.insert(e.vehicles()[i].id);
      if (e.vehicles()[i].cav) cavs.insert(e.vehicles()[i].id);
    }
    // The six features: x / L a fraction of the route, gaps a fraction of the look-ahead.
    for (int s = 0; s < e.dims().max_agents; ++s) {
      if (o.alive[s] < 0.5f) continue;
      EXPECT_GE(o.obs(s, 0), 0.0f);
      EXPECT_LE(o.obs(s, 0), 1.0f);
      EXPECT_GE(o.obs(s, 3), 0.0f);
      EXPECT_LE(o.obs(s, 3), 1.0f + 1e-6f);
      EXPECT_LE(o.obs(s, 5), 1.0f + 1e-6f);
    }
    if (o.done) break;
  }
  *vehicles = static_cast<int>(all.size());
  return cavs;
}

TEST(UserScenario, CavDrawIsPerVehicleBySeedAndId) {
  const std::string dir = testing::scratch_dir();
  Config cfg = load_config(scenario::write_grid_example(dir));
  cfg.env.horizon = 300;
  env::SumoMultiAgentEnv e(cfg, dir);
  int n1 = 0, n2 = 0, n3 = 0;
  const auto a = cav_ids(e, 11, &n1);
  const auto b = cav_ids(e, 11, &n2);
  EXPECT_EQ(a, b) << "the same seed draws the same CAVs";
  const auto c = cav_ids(e, 12, &n3);
  EXPECT_NE(a, c) << "another seed draws others";
  // Penetration 0.5 of about a hundred vehicles: well inside 25-75 %.
  ASSERT_GT(n1, 50);
  EXPECT_GT(a.size(), n1 / 4u);
  EXPECT_LT(a.size(), 3u * n1 / 4u);
  EXPECT_DOUBLE_EQ(e.speed_limit_mps(), 13.89) << "v_max: the grid's highest lane speed";
}

// SUMO teleports a vehicle that waits longer than the .sumocfg's time-to-teleport (here in the
// jams of four times the grid's demand, the .sumocfg's scale): it leaves (a
// CAV with its terminal step), is counted, and enters again where SUMO puts it down.
TEST(UserScenario, TeleportsAreCountedAndTeleportedCavsLeaveTheirSlots) {
  const std::string dir = testing::scratch_dir();
  scenario::write_grid_example(dir);
  {
    std::ofstream(dir + "/tp.sumocfg")
        << "<configuration><input><net-file value=\"grid.net.xml\"/><route-files "
           "value=\"grid.rou.xml\"/></input><processing><time-to-teleport value=\"2\"/>"
           "<scale value=\"4\"/>"
           "</processing></configuration>\n";
    std::ofstream(dir + "/tp.yaml") << "scenario: {name: sumo, sumo: {config: tp.sumocfg}}\n"
                                       "traffic: {cav_vtypes: [car], penetration: 0.5}\n"
                                       "env: {warmup_steps: 300, horizon: 600}\n";
  }
  const Config cfg = load_config(dir + "/tp.yaml");
  env::SumoMultiAgentEnv e(cfg, dir);
  e.reset(4);
  const Eigen::VectorXf act = Eigen::VectorXf::Zero(e.dims().max_agents);
  int teleports = 0, terminated = 0;
  for (;;) {
    const env::EnvOutput& o = e.step(act);
    teleports += o.info.teleports;
    terminated += static_cast<int>(o.terminated.sum());
    for (int s = 0; s < e.dims().max_agents; ++s)
      if (o.terminated[s] > 0.5f) {
        EXPECT_LT(o.alive[s], 0.5f);
      }
    if (o.done) break;
  }
  EXPECT_GT(teleports, 0) << "no vehicle waited 2 s at the grid's lights";
  EXPECT_GT(terminated, 0);
  const std::vector<std::string>& args = e.sumo_args();
  EXPECT_EQ(std::find(args.begin(), args.end(), "--time-to-teleport"), args.end())
      << "a user's network keeps its .sumocfg's teleports";
}

}  // namespace
}  // namespace cavg
