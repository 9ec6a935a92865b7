// A test-only scenario added to the registry from the tests: a straight two-edge corridor with a
// human and a CAV inflow. The whole scenario is this file plus its one register_scenario() line;
// the conformance test then runs it through the same checks as every built-in scenario.
#include "cavg/scenario/registry.hpp"

namespace cavg::testing {
namespace {

scenario::ScenarioSpec corridor_spec(const Config& cfg) {
  using namespace scenario;
  ScenarioSpec spec;
  spec.name = "test_corridor";
  spec.closed = false;
  spec.nodes = {{"w", 0.0, 0.0}, {"m", 150.0, 0.0}, {"e", 300.0, 0.0}};
  EdgeSpec a;
  a.id = "west", a.from = "w", a.to = "m", a.speed_mps = 15.0;
  EdgeSpec b = a;
  b.id = "east", b.from = "m", b.to = "e";
  spec.edges = {a, b};
  VehicleTypeSpec human;
  human.id = "human";
  human.max_speed_mps = 15.0;
  human.min_gap_m = 2.5;
  human.speed_dev = 0.1;  // SUMO draws each vehicle's speed factor from the episode seed
  VehicleTypeSpec cav = human;
  cav.id = "cav";
  spec.vtypes = {human, cav};
  spec.routes = {{"through", {"west", "east"}}};
  const double q = 1200.0, pr = cfg.traffic.penetration;
  spec.flows = {{"flow_human", "human", "through", (1.0 - pr) * q, "free", 10.0},
                {"flow_cav", "cav", "through", pr * q, "free", 10.0}};
  spec.route_edges = {"west", "east"};
  spec.nominal_length_m = 300.0;
  return spec;
}

scenario::ScenarioEntry corridor_entry() {
  scenario::ScenarioEntry e;
  e.config.name = "test_corridor";
  e.config.open = true;
  e.config.defaults = [](Config& c, const std::set<std::string>& given) {
    if (!given.count("traffic.penetration")) c.traffic.penetration = 0.5;
    if (!given.count("traffic.max_agents")) c.traffic.max_agents = 8;
    if (!given.count("env.warmup_steps")) c.env.warmup_steps = 200;
    if (!given.count("human.controller")) c.human.controller = HumanController::kSumo;
  };
  e.facts = [](const Config&, scenario::ScenarioFacts& f) {
    f.speed_limit_mps = 15.0;
    f.capacity = 256;
  };
  e.spec = corridor_spec;
  e.first_key = [](const Config&) { return 0L; };
  e.compile = [](const Config& cfg, long, const std::string& work_dir) {
    return scenario::compile_generated(cfg, corridor_spec(cfg), work_dir, "test_corridor", false);
  };
  e.netgen = [](const Config& cfg, const scenario::WriteOptions& o) {
    return scenario::write_scenario(corridor_spec(cfg), o);
  };
  e.example = [](const std::string&) {
    return parse_config("scenario: {name: test_corridor}\nenv: {horizon: 60}\n", "example");
  };
  return e;
}

}  // namespace

// The registry line.
const bool kCorridorRegistered = scenario::register_scenario(corridor_entry());

}  // namespace cavg::testing
