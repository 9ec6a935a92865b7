// The env's bookkeeping without SUMO running: SumoMultiAgentEnv on the FakeTrafficSim of a
// 4-vehicle ring (netconvert still builds the network, whose layout both use). Observations,
// speed commands, step information and the reward are checked against values worked out by hand
// from the vehicles' positions and speeds (method.md section 3 for the observation, section 4 for
// the reward).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "cavg/common/config.hpp"
#include "cavg/env/sumo_env.hpp"
#include "cavg/scenario/scenario.hpp"
#include "cavg/sim/idm.hpp"
#include "../support/fake_traffic_sim.hpp"

namespace cavg::env {
namespace {

namespace fs = std::filesystem;

class FakeSimEnv : public ::testing::Test {
 protected:
  void SetUp() override {
    // 4 vehicles 57.5 m apart (one at the start of each edge), CAVs at indices 0 and 2
    // (cav_indices(4, 2)); no warm-up and no human noise, so every number below is exact.
    cfg_ = parse_config(
        "scenario: {name: ring, ring: {length_m: 230}}\n"
        "traffic: {vehicles: 4, penetration: 0.5}\n"
        "env: {warmup_steps: 0, horizon: 5}\n"
        "human: {noise_std: 0}\n",
        "fake_sim_test");
    dir_ = (fs::temp_directory_path() / ("cavg_fake_sim_" + std::to_string(::getpid()))).string();
    fs::remove_all(dir_);
    spec_ = scenario::build_ring(cfg_, 230.0);
    const scenario::GeneratedFiles files =
        scenario::write_scenario(spec_, dir_ + "/layout", cfg_.sumo.netconvert);
    layout_ = scenario::read_layout(files.net_xml, spec_);
    L_ = layout_.total_length_m;
    for (int k = 0; k < 4; ++k) x_[k] = layout_.edge_offset_m.at(spec_.route_edges[k]);
  }
  void TearDown() override { fs::remove_all(dir_); }
  /// The gap (m) ahead of vehicle k (cav_0, human_0, cav_1, human_1) at insertion: to the next
  /// vehicle's back, 5 m long, around the ring.
  double gap_ahead(int k) const {
    const double ahead = k == 3 ? x_[0] + L_ : x_[k + 1];
    return ahead - x_[k] - 5.0;
  }

  Config cfg_;
  std::string dir_;
  scenario::ScenarioSpec spec_;
  scenario::NetworkLayout layout_;
  double L_ = 0.0;
  double x_[4] = {};  ///< lap positions of cav_0, human_0, cav_1, human_1 at insertion
};

// IDM of the config's defaults (v0 30, T 1, a 1, b 1.5, delta 4, s0 2) from rest behind a
// standing leader: s* = s0, so a = 1 - (2 / gap)^2.
double idm_from_rest(double gap_m) { return 1.0 - (2.0 / gap_m) * (2.0 / gap_m); }

TEST_F(FakeSimEnv, ResetWritesTheObservationsOfTheInsertedVehicles) {
  cavg_test::FakeTrafficSim sim(spec_, layout_);
  SumoMultiAgentEnv env(cfg_, dir_ + "/env", sim);
  ASSERT_EQ(env.dims().max_agents, 2);
  const EnvOutput& o = env.reset(7);
  EXPECT_NEAR(L_, 230.4, 1e-6);  // four 0.1 m junction lanes (scenarios.md section 5)
  EXPECT_EQ(o.alive[0], 1.0f);
  EXPECT_EQ(o.alive[1], 1.0f);
  // Slot 0 is cav_0 (leader human_0, follower human_1), slot 1 cav_1 (leader human_1, follower
  // human_0); every speed is 0 and every vehicle 5 m long (ring: minGap 0).
  const double gap0 = x_[1] - x_[0] - 5.0, gap_follow0 = x_[0] + L_ - x_[3] - 5.0;
  const double gap1 = x_[3] - x_[2] - 5.0, gap_follow1 = x_[2] - x_[1] - 5.0;
  const double expect[2][6] = {{x_[0] / L_, 0, 0, gap0 / L_, 0, gap_follow0 / L_},
                               {x_[2] / L_, 0, 0, gap1 / L_, 0, gap_follow1 / L_}};
  for (int s = 0; s < 2; ++s)
    for (int f = 0; f < 6; ++f) EXPECT_NEAR(o.obs(s, f), expect[s][f], 1e-6) << s << "," << f;
  EXPECT_EQ(o.reward, 0.0f);
  EXPECT_FALSE(o.done);
  EXPECT_EQ(o.info.vehicles, 4);
  EXPECT_EQ(o.info.cavs, 2);
  EXPECT_EQ(o.info.mean_speed_mps, 0.0);
  EXPECT_EQ(sim.args()[0], "sumo");
}

TEST_F(FakeSimEnv, StepCommandsTheActionsAndTheIdmAndScoresTheResult) {
  cavg_test::FakeTrafficSim sim(spec_, layout_);
  sim.pending = 3;  // what SUMO would report as waiting: ignored on the ring
  SumoMultiAgentEnv env(cfg_, dir_ + "/env", sim);
  env.reset(7);
  sim.commands.clear();
  Eigen::VectorXf actions(2);
  actions << 1.0f, -0.5f;
  const EnvOutput& o = env.step(actions);

  // Commands v_next = max(v + a dt, 0) with dt 0.1: the CAVs from their actions, the humans from
  // the IDM behind their standing leaders (human_0 behind cav_1, human_1 behind cav_0).
  const double a_h0 = idm_from_rest(x_[2] - x_[1] - 5.0);
  const double a_h1 = idm_from_rest(x_[0] + L_ - x_[3] - 5.0);
  const double v[4] = {0.1, 0.1 * a_h0, 0.0, 0.1 * a_h1};
  ASSERT_EQ(sim.commands.size(), 4u);
  const char* ids[4] = {"cav_0", "human_0", "cav_1", "human_1"};
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(sim.commands[k].first, ids[k]);
    EXPECT_NEAR(sim.commands[k].second, v[k], 1e-12) << ids[k];
  }

  // After the step every vehicle moved v * dt.
  double x[4];
  for (int k = 0; k < 4; ++k) x[k] = x_[k] + v[k] * 0.1;
  const double vmax = 30.0;
  const double expect[2][6] = {
      {x[0] / L_, v[0] / vmax, (v[1] - v[0]) / vmax, (x[1] - x[0] - 5.0) / L_,
       (v[0] - v[3]) / vmax, (x[0] + L_ - x[3] - 5.0) / L_},
      {x[2] / L_, v[2] / vmax, (v[3] - v[2]) / vmax, (x[3] - x[2] - 5.0) / L_,
       (v[2] - v[1]) / vmax, (x[2] - x[1] - 5.0) / L_}};
  for (int s = 0; s < 2; ++s)
    for (int f = 0; f < 6; ++f) EXPECT_NEAR(o.obs(s, f), expect[s][f], 1e-6) << s << "," << f;

  // Step information: the mean speed of all four, the mean |commanded acceleration| of the two
  // CAVs (the clipped actions, whatever the speed floor made of them), and no headway (no CAV
  // moves faster than 0.1 m/s).
  const double v_bar = (v[0] + v[1] + v[2] + v[3]) / 4.0;
  EXPECT_NEAR(o.info.mean_speed_mps, v_bar, 1e-12);
  EXPECT_NEAR(o.info.cav_accel_abs_mps2, 0.75, 1e-12);
  EXPECT_EQ(o.info.min_time_headway_s, 0.0);
  EXPECT_NEAR(o.info.time_s, 0.2, 1e-12);  // the insertion step and this one
  EXPECT_EQ(o.info.waiting, 0);  // a closed network has no entrance to queue at
  // Closed-network reward: -w_v (v_target - v_bar) + w_a (a_threshold - a_bar).
  const double r = -cfg_.env.w_v * (cfg_.env.target_speed_mps - v_bar) +
                   cfg_.env.w_a * (cfg_.env.accel_threshold_mps2 - 0.75);
  EXPECT_NEAR(o.reward, r, 1e-5);
  EXPECT_FALSE(o.done);

  // A command equal to the hold in force is not sent again: with action 0 both CAVs keep their
  // speeds (0.1 and 0), so only the humans, whose IDM accelerations change, get commands.
  sim.commands.clear();
  actions << 0.0f, 0.0f;
  env.step(actions);
  ASSERT_EQ(sim.commands.size(), 2u);
  EXPECT_EQ(sim.commands[0].first, "human_0");
  EXPECT_EQ(sim.commands[1].first, "human_1");
}

TEST_F(FakeSimEnv, IdmResidualAddsTheActionToItsOwnBaseIdm) {
  // env.residual_v0_mps / env.residual_time_headway_s replace v0 and T in the CAVs' base IDM
  // only; the humans keep theirs. From rest v0 and T do not enter the IDM (v = 0), so the second
  // step, with every vehicle moving, tells the two apart.
  cfg_.env.action_mode = ActionMode::kIdmResidual;
  cfg_.env.residual_v0_mps = 3.0;
  cfg_.env.residual_time_headway_s = 2.0;
  cavg_test::FakeTrafficSim sim(spec_, layout_);
  SumoMultiAgentEnv env(cfg_, dir_ + "/env", sim);
  env.reset(7);
  Eigen::VectorXf actions = Eigen::VectorXf::Zero(2);
  env.step(actions);
  // Step 1 from rest: every vehicle a = 1 - (2 / gap)^2, so v = 0.1 a.
  const double g[4] = {gap_ahead(0), gap_ahead(1), gap_ahead(2), gap_ahead(3)};
  double v[4];
  for (int k = 0; k < 4; ++k) v[k] = 0.1 * idm_from_rest(g[k]);
  sim.commands.clear();
  actions << -0.25f, -0.5f;  // the base is about +1, the bound: keep inside it
  env.step(actions);
  sim::IdmParams human = sim::IdmParams::from(cfg_.human);
  sim::IdmParams base = human;
  base.v0_mps = 3.0;
  base.time_headway_s = 2.0;
  // Gaps after step 1: each shrank by (v_self - v_leader) * 0.1.
  auto gap = [&](int k) { return g[k] - (v[k] - v[(k + 1) % 4]) * 0.1; };
  const double a_cav0 = sim::idm_accel(base, v[0], v[1], gap(0), true) - 0.25;
  const double a_cav1 = sim::idm_accel(base, v[2], v[3], gap(2), true) - 0.5;
  const double a_h0 = sim::idm_accel(human, v[1], v[2], gap(1), true);
  ASSERT_EQ(sim.commands.size(), 4u);
  EXPECT_EQ(sim.commands[0].first, "cav_0");
  EXPECT_NEAR(sim.commands[0].second, v[0] + 0.1 * a_cav0, 1e-9);
  EXPECT_NEAR(sim.commands[2].second, v[2] + 0.1 * a_cav1, 1e-9);
  EXPECT_NEAR(sim.commands[1].second, v[1] + 0.1 * a_h0, 1e-9);
  // The base differs from the human's IDM at this state, so the test can tell them apart.
  EXPECT_GT(std::abs(sim::idm_accel(human, v[0], v[1], gap(0), true) - 0.25 - a_cav0), 1e-6);
}

TEST_F(FakeSimEnv, IdmResidualBaseTakesItsOwnMaximumAcceleration) {
  // env.residual_a_max_mps2 replaces a in the CAVs' base IDM only. From rest behind standing
  // leaders every IDM term scales with a: a CAV's base is 1.5 (1 - (2 / gap)^2), a human's
  // 1 - (2 / gap)^2, and the action adds to the CAV's.
  cfg_.env.action_mode = ActionMode::kIdmResidual;
  cfg_.env.residual_a_max_mps2 = 1.5;
  cfg_.env.action_max_mps2 = 3.0;  // the base is about 1.5: keep the sum inside the bounds
  cavg_test::FakeTrafficSim sim(spec_, layout_);
  SumoMultiAgentEnv env(cfg_, dir_ + "/env", sim);
  env.reset(7);
  sim.commands.clear();
  Eigen::VectorXf actions(2);
  actions << 0.25f, -0.5f;
  env.step(actions);
  const double g[4] = {gap_ahead(0), gap_ahead(1), gap_ahead(2), gap_ahead(3)};
  ASSERT_EQ(sim.commands.size(), 4u);
  EXPECT_EQ(sim.commands[0].first, "cav_0");
  EXPECT_NEAR(sim.commands[0].second, 0.1 * (1.5 * idm_from_rest(g[0]) + 0.25), 1e-6);
  EXPECT_NEAR(sim.commands[2].second, 0.1 * (1.5 * idm_from_rest(g[2]) - 0.5), 1e-6);
  EXPECT_NEAR(sim.commands[1].second, 0.1 * idm_from_rest(g[1]), 1e-9);
  EXPECT_NEAR(sim.commands[3].second, 0.1 * idm_from_rest(g[3]), 1e-9);
}

}  // namespace
}  // namespace cavg::env
