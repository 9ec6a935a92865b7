// The registry of scenarios: the built-in entries, then those registered at run time.
#include "cavg/scenario/registry.hpp"

#include <memory>

#include "cavg/common/error.hpp"

namespace cavg::scenario {

std::vector<ScenarioEntry> builtin_generated_scenarios();  // entries.cpp
ScenarioEntry user_scenario_entry();                       // user_scenario.cpp

namespace {

std::vector<std::unique_ptr<ScenarioEntry>>& entries() {
  static std::vector<std::unique_ptr<ScenarioEntry>> r = [] {
    std::vector<std::unique_ptr<ScenarioEntry>> v;
    for (ScenarioEntry& e : builtin_generated_scenarios())
      v.push_back(std::make_unique<ScenarioEntry>(std::move(e)));
    v.push_back(std::make_unique<ScenarioEntry>(user_scenario_entry()));
    return v;
  }();
  return r;
}

}  // namespace

bool register_scenario(ScenarioEntry entry) {
  register_scenario_config(entry.config);
  for (auto& e : entries())
    if (e->config.name == entry.config.name) {
      *e = std::move(entry);
      return true;
    }
  entries().push_back(std::make_unique<ScenarioEntry>(std::move(entry)));
  return true;
}

const ScenarioEntry& scenario_entry(const Config& cfg) {
  for (const auto& e : entries())
    if (e->config.name == cfg.scenario.name) return *e;
  throw ConfigError(cfg.source, "scenario.name",
                    "'" + cfg.scenario.name + "' is not a registered scenario");
}

void check_scenario_inputs(const Config& cfg, bool training) {
  const ScenarioEntry& e = scenario_entry(cfg);
  if (e.check_inputs) e.check_inputs(cfg, training);
}

std::vector<const ScenarioEntry*> registered_scenarios() {
  std::vector<const ScenarioEntry*> out;
  for (const auto& e : entries()) out.push_back(e.get());
  return out;
}

}  // namespace cavg::scenario
