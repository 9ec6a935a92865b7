// Who drives whom: env.action_mode idm_residual (a CAV's action is added to the noise-free IDM's)
// and human.controller sumo (SUMO's own car following drives the humans), on real SUMO.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <string>

#include "cavg/env/sumo_env.hpp"
#include "sumo_test_util.hpp"

namespace cavg {
namespace {

/// Speeds of every vehicle at every step of one episode with all actions 0.
std::vector<double> speeds_with_zero_actions(const Config& cfg, bool cav_control) {
  env::SumoMultiAgentEnv e(cfg, testing::scratch_dir());
  e.set_cav_control(cav_control);
  e.reset(3);
  e.set_cav_control(cav_control);
  std::vector<double> v;
  Eigen::VectorXf act = Eigen::VectorXf::Zero(e.dims().max_agents);
  while (!e.output().done) {
    e.step(act);
    for (const env::VehicleRecord& r : e.vehicles()) v.push_back(r.speed_mps);
  }
  return v;
}

TEST(Controllers, IdmResidualWithZeroActionDrivesLikeTheIdm) {
  // Noise-free ring from rest: the uniform flow accelerates within the action bounds, so a CAV
  // commanded IDM + 0 moves exactly as under the IDM baseline.
  Config cfg = testing::ring_config(230.0, 4, 0.0);
  cfg.traffic.max_agents = 4;
  cfg.env.horizon = 300;
  cfg.env.action_mode = ActionMode::kIdmResidual;
  const std::vector<double> residual = speeds_with_zero_actions(cfg, true);
  const std::vector<double> idm = speeds_with_zero_actions(cfg, false);
  ASSERT_EQ(residual.size(), idm.size());
  EXPECT_GT(*std::max_element(idm.begin(), idm.end()), 1.0);  // the flow did move
  for (size_t i = 0; i < idm.size(); ++i) ASSERT_DOUBLE_EQ(residual[i], idm[i]) << i;
  // The paper's action (the acceleration itself): a CAV given 0 holds its speed of 0.
  cfg.env.action_mode = ActionMode::kAccel;
  const std::vector<double> accel = speeds_with_zero_actions(cfg, true);
  EXPECT_NE(accel, idm);
}

/// Largest realised acceleration of a human over a step it spent wholly on the highway's
/// pre-merge edge, where the project's controller (if any) commands it (m/s^2).
double max_human_accel(const Config& cfg) {
  env::SumoMultiAgentEnv e(cfg, testing::scratch_dir());
  e.reset(5);
  Eigen::VectorXf act = Eigen::VectorXf::Zero(e.dims().max_agents);
  std::map<std::string, std::string> edge_before;
  double a_max = 0.0;
  while (!e.output().done) {
    e.step(act);
    std::map<std::string, std::string> edge_now;
    for (const env::VehicleRecord& r : e.vehicles()) {
      edge_now[r.id] = r.edge;
      const auto it = edge_before.find(r.id);
      if (!r.cav && r.edge == "left" && it != edge_before.end() && it->second == "left")
        a_max = std::max(a_max, r.accel_mps2);
    }
    edge_before.swap(edge_now);
  }
  return a_max;
}

TEST(Controllers, SumoDrivenHumansUseTheirVTypeNotTheIdm) {
  // Noise-free Flow IDM caps every commanded acceleration at a_max = 1 m/s^2; SUMO's own model of
  // the merge's vType (accel 2.6) accelerates harder out of the merge's queues.
  Config cfg = testing::merge_config(2000, 0.0);
  cfg.method.name = "idm";
  cfg.human.noise_std = 0.0;
  cfg.env.warmup_steps = 600;
  cfg.env.horizon = 600;
  ASSERT_EQ(cfg.human.controller, HumanController::kSumo);
  const double sumo = max_human_accel(cfg);
  cfg.human.controller = HumanController::kIdm;
  const double idm = max_human_accel(cfg);
  std::printf("largest human acceleration: SUMO-driven %.3f, Flow IDM %.3f m/s^2\n", sumo, idm);
  EXPECT_LE(idm, 1.0 + 1e-6);
  EXPECT_GT(sumo, 1.5);
}

}  // namespace
}  // namespace cavg
