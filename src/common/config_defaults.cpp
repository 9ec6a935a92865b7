// The scenario- and method-dependent defaults: the values a scenario or a method gives the keys a
// config leaves out (config.cpp applies them after parsing, before the cross-key checks).
#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "common/config_schema.hpp"

namespace cavg::config_detail {

namespace {

// Figure-eight calibration (scenarios.md section 7).
constexpr double kEightHumanMinGapM = 2.5;
constexpr int kEightHumanSpeedMode = 25;  // safe speed + right of way + brake hard at red

}  // namespace

// Scenario-dependent defaults for keys the user did not give.
void apply_scenario_defaults(Config& c, const std::set<std::string>& given) {
  auto def = [&](const char* key, auto& field, auto value) {
    if (!given.count(key)) field = value;
  };
  switch (c.scenario.name) {
    case ScenarioName::kRing:
      def("traffic.vehicles", c.traffic.vehicles, 22);
      def("traffic.penetration", c.traffic.penetration, 0.18);
      def("env.horizon", c.env.horizon, 3000);
      def("env.warmup_steps", c.env.warmup_steps, 750);
      def("env.action_min_mps2", c.env.action_min_mps2, -1.0);
      def("env.action_max_mps2", c.env.action_max_mps2, 1.0);
      def("env.target_speed_mps", c.env.target_speed_mps, 30.0 / 3.6);
      def("env.w_v", c.env.w_v, 2.0);
      // The ring keeps the vType that matched the analytic equilibrium (scenarios.md section 2).
      def("human.vtype.min_gap_m", c.human.vtype.min_gap_m, 0.0);
      break;
    case ScenarioName::kFigureEight:
      def("traffic.vehicles", c.traffic.vehicles, 14);
      def("traffic.penetration", c.traffic.penetration, 0.5);
      def("env.horizon", c.env.horizon, 1500);
      def("env.warmup_steps", c.env.warmup_steps, 0);
      def("env.action_min_mps2", c.env.action_min_mps2, -3.0);
      def("env.action_max_mps2", c.env.action_max_mps2, 3.0);
      def("env.target_speed_mps", c.env.target_speed_mps, 25.0 / 3.6);
      def("env.w_v", c.env.w_v, 2.0);
      // Calibrated against Flow's figure-eight benchmark (scenarios.md section 7).
      def("human.vtype.min_gap_m", c.human.vtype.min_gap_m, kEightHumanMinGapM);
      def("human.speed_mode", c.human.speed_mode, kEightHumanSpeedMode);
      // Car following plus a learned residual, from a small initial std at a small step size:
      // under `accel` every method learned to crawl (README, "Human drivers, actions and the
      // optimisation budget"), and larger steps drifted away from the car-following start.
      def("env.action_mode", c.env.action_mode, ActionMode::kIdmResidual);
      def("env.residual_time_headway_s", c.env.residual_time_headway_s, 0.5);
      def("model.init_log_std", c.model.init_log_std, -1.6);
      def("train.lr", c.train.lr, 1e-4);
      break;
    case ScenarioName::kMerge:
      def("traffic.penetration", c.traffic.penetration, 0.25);
      def("traffic.max_agents", c.traffic.max_agents, 24);
      def("env.horizon", c.env.horizon, 600);
      def("env.warmup_steps", c.env.warmup_steps, 3000);
      def("env.action_min_mps2", c.env.action_min_mps2, -1.5);
      def("env.action_max_mps2", c.env.action_max_mps2, 1.5);
      def("env.target_speed_mps", c.env.target_speed_mps, 30.0 / 3.6);
      def("env.w_v", c.env.w_v, 1.0);
      // Flow's merge benchmark: SUMO's own car following with Flow's later vType, speed mode 9
      // (scenarios.md section 7).
      def("human.controller", c.human.controller, HumanController::kSumo);
      def("human.speed_mode", c.human.speed_mode, 9);
      def("traffic.cav_speed_mode", c.traffic.cav_speed_mode, 9);
      def("human.vtype.accel_mps2", c.human.vtype.accel_mps2, 2.6);
      def("human.vtype.decel_mps2", c.human.vtype.decel_mps2, 4.5);
      def("human.vtype.min_gap_m", c.human.vtype.min_gap_m, 2.5);
      def("human.vtype.speed_dev", c.human.vtype.speed_dev, 0.1);
      def("env.action_mode", c.env.action_mode, ActionMode::kIdmResidual);
      // The residual's base accelerates up to the action bound, not the human IDM's 1 m/s^2:
      // the merge's queue discharges at the rate its vehicles accelerate (README, "Human
      // drivers, actions and the optimisation budget").
      def("env.residual_a_max_mps2", c.env.residual_a_max_mps2, 1.5);
      break;
  }
  if (c.scenario.name != ScenarioName::kMerge && !given.count("traffic.max_agents")) {
    // One slot per CAV on closed networks (at least one so shapes are never empty).
    c.traffic.max_agents =
        std::max(1, static_cast<int>(std::lround(c.traffic.penetration * c.traffic.vehicles)));
  }
}

// Method-dependent defaults for keys the user did not give.
void apply_method_defaults(Config& c, const std::set<std::string>& given) {
  // MADDPG's shared actor runs on every agent slot of each sampled frame: 64 frames are 1024
  // actor rows with 16 CAVs (a PPO-family minibatch on that ring is about 1500), a quarter of
  // what 256 frames cost (README, "Optimisation budget"). DDPG's joint actor keeps 256 frames.
  if (c.method.name == MethodName::kMaddpg && !given.count("train.batch_size")) {
    c.train.off_policy.batch_size = 64;
  }
}

}  // namespace cavg::config_detail
