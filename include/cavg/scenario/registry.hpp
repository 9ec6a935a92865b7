// The open registry of scenarios: each entry is data plus a builder. Its config half
// (ScenarioConfigEntry: name, key defaults, checks, own keys, open or closed) is what config
// parsing knows; the rest says how the entry compiles into a CompiledScenario: its facts (speed
// limit, lanes, capacity, reward form), its networks and the example the conformance test runs.
//
// Built-in entries: ring, figure_eight, merge (generated networks, src/scenario/entries.cpp)
// and sumo (a user's own files, src/scenario/user_scenario.cpp). Adding one is one file that
// defines its ScenarioEntry and one register_scenario() call (tests/sumo/test_scenario.cpp
// registers a test-only scenario that way).
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/scenario/compiled.hpp"

namespace cavg::scenario {

struct ScenarioEntry {
  ScenarioConfigEntry config;  ///< name, defaults, checks (handed to config parsing)
  /// The facts the config alone decides: speed limit, multi_lane, capacity, reward form and the
  /// range of network keys (the ring's lengths). CompiledScenario sets the speed modes and, from
  /// the first network, closed and max_speed_mps.
  std::function<void(const Config&, ScenarioFacts&)> facts;
  /// A generated scenario's spec (the ring: of its lower length); empty for a scenario made of
  /// files (sumo). build_scenario() calls it.
  std::function<ScenarioSpec(const Config&)> spec;
  /// The key of the network compiled first (the ring: its longest length; else 0).
  std::function<long(const Config&)> first_key;
  /// Compiles network `key` into `work_dir` (its own sub-directory there).
  std::function<CompiledNetwork(const Config&, long key, const std::string& work_dir)> compile;
  /// `cavg netgen`: writes (or copies and checks) the scenario's SUMO files into `options`'
  /// directories.
  std::function<GeneratedFiles(const Config&, const WriteOptions& options)> netgen;
  /// Scenario-specific numbers of summary.json (the ring: its all-human equilibrium speed).
  std::function<std::vector<std::pair<std::string, double>>(const Config&)> summary_fields;
  /// Checks of the scenario's input files before anything is written (a user's files: missing,
  /// unreadable, undefined vTypes; `training`: some vehicle can become a CAV). May be empty.
  std::function<void(const Config&, bool training)> check_inputs;
  /// The conformance test's example: a config of a short episode with at least one agent,
  /// whose files (if any) are written into `dir`.
  std::function<Config(const std::string& dir)> example;
};

/// Adds `entry` (replacing one of the same name) and its config half to config parsing; returns
/// true (so that a file can register an entry in a static initialiser).
bool register_scenario(ScenarioEntry entry);
/// The entry of cfg.scenario.name; ConfigError naming scenario.name when none is registered.
const ScenarioEntry& scenario_entry(const Config& cfg);
/// The entry's check_inputs (if any) for cfg.
void check_scenario_inputs(const Config& cfg, bool training);
/// Every registered entry, built-ins first.
std::vector<const ScenarioEntry*> registered_scenarios();

/// The generated scenarios' compile step: writes `spec` into <work_dir>/<dir_name> (netconvert),
/// reads its layout back and builds the tables; `ordered_ring` lets a single-lane ring order its
/// vehicles by position (CompiledNetwork::ordered_loop).
CompiledNetwork compile_generated(const Config& cfg, ScenarioSpec spec, const std::string& work_dir,
                                  const std::string& dir_name, bool ordered_ring);
/// The edge and lane tables of `net` from its spec and layout (compiled.cpp).
void build_network_tables(CompiledNetwork& net, bool ordered_ring);

}  // namespace cavg::scenario
