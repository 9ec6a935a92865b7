// The built-in generated scenarios as entries of the registry: ring, figure eight and merge
// (scenarios.md sections 2-4), each its facts, its networks and its conformance example.
#include <algorithm>
#include <cmath>

#include "cavg/common/error.hpp"
#include "cavg/scenario/equilibrium.hpp"
#include "cavg/scenario/registry.hpp"

namespace cavg::scenario {

namespace {

// The ring of length L (the key); a length range has one network per integer length.
long ring_key(const Config& cfg) {
  const RingConfig& r = cfg.scenario.ring;
  return std::lround(r.length_is_range() ? r.length_max_m : r.length_min_m);
}

void ring_facts(const Config& cfg, ScenarioFacts& f) {
  const RingConfig& r = cfg.scenario.ring;
  f.speed_limit_mps = r.speed_limit_mps;
  f.multi_lane = r.lanes > 1;
  f.ring_length_range = r.length_is_range();
  if (f.ring_length_range) {
    f.ring_length_min_m = std::lround(std::ceil(r.length_min_m));
    f.ring_length_max_m = std::lround(std::floor(r.length_max_m));
  }
}

CompiledNetwork ring_compile(const Config& cfg, long key, const std::string& work_dir) {
  ScenarioSpec spec = build_ring(cfg, static_cast<double>(key));
  const std::string dir = spec.name + "_L" + std::to_string(key);
  CompiledNetwork net = compile_generated(cfg, std::move(spec), work_dir, dir, true);
  net.ring_length_m = static_cast<double>(key);
  return net;
}

// All-human uniform-flow equilibrium (scenarios.md section 2), for the ring's lower length.
std::vector<std::pair<std::string, double>> ring_summary(const Config& cfg) {
  return {{"equilibrium_speed_mps",
           idm_equilibrium_speed(cfg.human, cfg.scenario.ring.length_min_m, cfg.traffic.vehicles,
                                 5.0)}};
}

void eight_facts(const Config& cfg, ScenarioFacts& f) {
  f.speed_limit_mps = cfg.scenario.figure_eight.speed_limit_mps;
  f.multi_lane = cfg.scenario.figure_eight.lanes > 1;
}

void merge_facts(const Config& cfg, ScenarioFacts& f) {
  const MergeConfig& m = cfg.scenario.merge;
  f.speed_limit_mps = m.speed_limit_mps;
  f.multi_lane = m.highway_lanes > 1 || m.merge_lanes > 1;
  f.capacity = 1024;
  f.merge_reward = true;
}

// A generated scenario's netgen: its spec written with `options`.
GeneratedFiles write_generated(const Config& cfg, const WriteOptions& options) {
  return write_scenario(build_scenario(cfg), options);
}

ScenarioSpec ring_spec(const Config& cfg) { return build_ring(cfg, cfg.scenario.ring.length_min_m); }

// An entry whose networks are build(cfg) compiled into <work_dir>/<spec name>.
ScenarioEntry generated(const char* name, void (*facts)(const Config&, ScenarioFacts&),
                        ScenarioSpec (*build)(const Config&), const char* example_yaml) {
  ScenarioEntry e;
  e.config = *find_scenario_config(name);
  e.facts = facts;
  e.spec = build;
  e.first_key = [](const Config&) { return 0L; };
  e.compile = [build](const Config& cfg, long, const std::string& work_dir) {
    ScenarioSpec spec = build(cfg);
    const std::string dir = spec.name;
    return compile_generated(cfg, std::move(spec), work_dir, dir, false);
  };
  e.netgen = write_generated;
  const std::string yaml = example_yaml;
  e.example = [yaml](const std::string&) { return parse_config(yaml, "example"); };
  return e;
}

ScenarioEntry ring_entry() {
  ScenarioEntry e;
  e.config = *find_scenario_config("ring");
  e.facts = ring_facts;
  e.spec = ring_spec;
  e.first_key = ring_key;
  e.compile = ring_compile;
  e.netgen = write_generated;
  e.summary_fields = ring_summary;
  e.example = [](const std::string&) {
    return parse_config(
        "scenario: {name: ring}\ntraffic: {penetration: 0.7727, max_agents: 22}\n"
        "human: {noise_std: 0.2}\nenv: {warmup_steps: 0, horizon: 60}\n",
        "example");
  };
  return e;
}

}  // namespace

// The built-in entries, in the order config parsing lists them.
std::vector<ScenarioEntry> builtin_generated_scenarios() {
  return {ring_entry(),
          generated("figure_eight", eight_facts, build_figure_eight,
                    "scenario: {name: figure_eight}\nenv: {horizon: 60}\n"),
          generated("merge", merge_facts, build_merge,
                    "scenario: {name: merge}\ntraffic: {max_agents: 20}\n"
                    "env: {warmup_steps: 600, horizon: 60}\n")};
}

ScenarioSpec build_scenario(const Config& cfg) {
  const ScenarioEntry& e = scenario_entry(cfg);
  if (!e.spec)
    throw ConfigError(cfg.source, "scenario.name",
                      "'" + cfg.scenario.name + "' is not a generated scenario (no spec to write)");
  return e.spec(cfg);
}

}  // namespace cavg::scenario
