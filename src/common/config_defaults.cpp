// The scenario-dependent defaults: the values a scenario gives the keys a
// config leaves out (config.cpp applies them after parsing, before the cross-key checks).
#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <string>

#include "cavg/common/named_registry.hpp"
#include "common/config_schema.hpp"

namespace cavg::config_detail {

namespace {

// Figure-eight calibration (scenarios.md section 7).
constexpr double kEightHumanMinGapM = 2.5;
constexpr int kEightHumanSpeedMode = 25;  // safe speed + right of way + brake hard at red

}  // namespace

namespace {

using Given = std::set<std::string>;

// The defaults of one scenario: def(key, field, value) sets field unless the config gave key.
struct Defaults {
  Config& c;
  const Given& given;
  template <class T, class V>
  void operator()(const char* key, T& field, V value) const {
    if (!given.count(key)) field = static_cast<T>(value);
  }
};

// Closed networks: one slot per CAV (at least one so shapes are never empty).
void closed_max_agents(Config& c, const Given& given) {
  if (!given.count("traffic.max_agents"))
    c.traffic.max_agents =
        std::max(1, static_cast<int>(std::lround(c.traffic.penetration * c.traffic.vehicles)));
}

void ring_defaults(Config& c, const Given& given) {
  const Defaults def{c, given};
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
  closed_max_agents(c, given);
}

void figure_eight_defaults(Config& c, const Given& given) {
  const Defaults def{c, given};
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
  closed_max_agents(c, given);
}

void merge_defaults(Config& c, const Given& given) {
  const Defaults def{c, given};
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
}

// A user's network: SUMO drives every vehicle no policy drives, with the vTypes of the user's
// files; SUMO's speed mode 31 (every check, red lights included) for humans and CAVs.
void sumo_defaults(Config& c, const Given& given) {
  const Defaults def{c, given};
  def("traffic.penetration", c.traffic.penetration, 0.25);
  def("traffic.max_agents", c.traffic.max_agents, 32);
  def("env.horizon", c.env.horizon, 1000);
  def("env.warmup_steps", c.env.warmup_steps, 600);
  def("env.action_min_mps2", c.env.action_min_mps2, -3.0);
  def("env.action_max_mps2", c.env.action_max_mps2, 3.0);
  def("env.target_speed_mps", c.env.target_speed_mps, 30.0 / 3.6);
  def("env.w_v", c.env.w_v, 1.0);
  def("human.controller", c.human.controller, HumanController::kSumo);
  def("human.speed_mode", c.human.speed_mode, 31);
  def("traffic.cav_speed_mode", c.traffic.cav_speed_mode, 31);
  def("env.action_mode", c.env.action_mode, ActionMode::kIdmResidual);
}

// Closed networks: the slots hold every CAV.
void closed_validate(const Config& c) {
  const int n_cav = static_cast<int>(std::lround(c.traffic.penetration * c.traffic.vehicles));
  if (c.traffic.max_agents < n_cav)
    throw ConfigError(c.source, "traffic.max_agents",
                      "is " + std::to_string(c.traffic.max_agents) + " but the scenario has " +
                          std::to_string(n_cav) + " CAVs");
  if (c.env.reward_waiting_at_zero)
    throw ConfigError(c.source, "env.reward_waiting_at_zero",
                      "applies to the merge's reward only (no vehicle waits to enter a closed "
                      "network)");
}

void closed_training_check(const Config& c) {
  const long n_cav = std::lround(c.traffic.penetration * c.traffic.vehicles);
  if (n_cav < 1) {
    std::ostringstream os;
    os << "gives no CAV (" << c.traffic.penetration << " x " << c.traffic.vehicles
       << " vehicles rounds to 0), so there is no agent to train";
    throw ConfigError(c.source, "traffic.penetration", os.str());
  }
}

void merge_training_check(const Config& c) {
  if (!(c.traffic.penetration > 0.0))
    throw ConfigError(c.source, "traffic.penetration",
                      "is 0: the merge inflow holds no CAV, so there is no agent to train");
  if (!(c.scenario.merge.inflow_vph > 0.0))
    throw ConfigError(c.source, "scenario.merge.inflow_vph",
                      "is 0: no vehicle (and no CAV) enters, so there is no agent to train");
}

void sumo_validate(const Config& c) {
  const auto& s = c.scenario.sumo;
  if (s.config.empty() && s.net.empty())
    throw ConfigError(c.source, "scenario.sumo.config",
                      "is not set: name a .sumocfg, or scenario.sumo.net and scenario.sumo.routes");
  if (!s.config.empty() && (!s.net.empty() || !s.routes.empty()))
    throw ConfigError(c.source, "scenario.sumo.net",
                      "is set beside scenario.sumo.config: give one or the other");
  if (s.config.empty() && s.routes.empty())
    throw ConfigError(c.source, "scenario.sumo.routes",
                      "is empty: a network without routes holds no vehicle");
}

// What the files can make a CAV is only known once they are read (scenario layer); here the
// config itself must allow one.
void sumo_training_check(const Config& c) {
  if (!(c.traffic.penetration > 0.0) && c.traffic.cav_vtypes.empty()) return;
  if (!c.traffic.cav_vtypes.empty() && !(c.traffic.penetration > 0.0))
    throw ConfigError(c.source, "traffic.penetration",
                      "is 0: no vehicle of traffic.cav_vtypes becomes a CAV, so there is no agent "
                      "to train");
}

std::vector<ScenarioConfigEntry>& registry() {
  static std::vector<ScenarioConfigEntry> r = {
      {"ring", false, ring_defaults, closed_validate, closed_training_check, {}},
      {"figure_eight", false, figure_eight_defaults, closed_validate, closed_training_check, {}},
      {"merge", true, merge_defaults, nullptr, merge_training_check, {}},
      {"sumo",
       true,
       sumo_defaults,
       sumo_validate,
       sumo_training_check,
       {"scenario.sumo.config", "scenario.sumo.net", "scenario.sumo.routes",
        "scenario.sumo.additional", "scenario.sumo.v_max_mps", "scenario.sumo.merge_reward",
        "traffic.cav_vtypes", "env.lookahead_m"}},
  };
  return r;
}

}  // namespace

// Scenario-dependent defaults for keys the user did not give.
void apply_scenario_defaults(Config& c, const std::set<std::string>& given) {
  const ScenarioConfigEntry* e = find_scenario_config(c.scenario.name);
  if (e && e->defaults) e->defaults(c, given);
}

void validate_scenario(const Config& c) {
  const ScenarioConfigEntry* e = find_scenario_config(c.scenario.name);
  if (e && e->validate) e->validate(c);
}

bool key_shown(const std::string& key, const Config& c) {
  bool owned = false;
  for (const ScenarioConfigEntry& e : registry()) {
    if (std::find(e.own_keys.begin(), e.own_keys.end(), key) == e.own_keys.end()) continue;
    if (e.name == c.scenario.name) return true;
    owned = true;
  }
  return !owned;
}

}  // namespace cavg::config_detail

namespace cavg {

void register_scenario_config(ScenarioConfigEntry entry) {
  put_by_name(config_detail::registry(), std::move(entry),
              [](const ScenarioConfigEntry& e) { return e.name; });
}

const ScenarioConfigEntry* find_scenario_config(const std::string& name) {
  return find_by_name(config_detail::registry(), name,
                      [](const ScenarioConfigEntry& e) { return e.name; });
}

std::vector<std::string> scenario_config_names() {
  std::vector<std::string> out;
  for (const auto& e : config_detail::registry()) out.push_back(e.name);
  return out;
}

void validate_for_training(const Config& c) {
  const ScenarioConfigEntry* e = find_scenario_config(c.scenario.name);
  if (e && e->training_check) e->training_check(c);
}

}  // namespace cavg
