#include "suite/suite_checks.hpp"

#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"

namespace cavg::suite::detail {

namespace {

bool runner_key(const std::string& key) { return key == "method.name" || key == "seed"; }

bool starts(const std::string& key, const char* prefix) { return key.rfind(prefix, 0) == 0; }

// Keys whose value an evaluation never reads.
bool eval_inert(const std::string& key) {
  return starts(key, "train.") || starts(key, "model.") || starts(key, "method.") ||
         starts(key, "sumo.");
}

std::string key_of(const std::string& set) { return set.substr(0, set.find('=')); }

void check_not_runner(const Suite& s, const std::string& where, const std::string& key) {
  if (runner_key(key))
    throw ConfigError(s.source, where,
                      "'" + key + "' is set by the sweep itself for every run (from `" +
                          (key == "seed" ? "seeds" : "methods") +
                          "`): a value here would mislabel the runs");
}

void check_eval_key(const Suite& s, const std::string& where, const std::string& key) {
  check_not_runner(s, where, key);
  if (eval_inert(key))
    throw ConfigError(s.source, where,
                      "'" + key +
                          "' has no effect on an evaluation (train.*, model.*, method.* "
                          "and sumo.* are the run's): the evaluations would differ only in label");
}

// Two values that parse to the same setting make identical runs under different labels.
void check_distinct(const Suite& s, const std::string& where, const std::string& key,
                    const std::vector<std::string>& values) {
  std::vector<std::string> seen;
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::string canon;
    try {
      canon = canonical_value(key, values[i]);
    } catch (const ConfigError& e) {
      throw ConfigError(s.source, where, "value '" + values[i] + "': " + e.what());
    }
    for (std::size_t j = 0; j < seen.size(); ++j)
      if (seen[j] == canon)
        throw ConfigError(s.source, where,
                          "'" + values[j] + "' and '" + values[i] + "' are the same value (" +
                              canon + ") for " + key + ": the runs would be identical");
    seen.push_back(canon);
  }
}

}  // namespace

void check_suite_keys(const Suite& s) {
  for (const auto& o : s.sets) check_not_runner(s, "set." + key_of(o), key_of(o));
  for (const auto& sc : s.scenarios)
    for (const auto& o : sc.sets)
      check_not_runner(s, "scenarios." + sc.label + ".set." + key_of(o), key_of(o));
  if (!s.sweep_key.empty()) {
    check_not_runner(s, "sweep.key", s.sweep_key);
    if (!is_config_key(s.sweep_key))
      throw ConfigError(s.source, "sweep.key", "unknown config key '" + s.sweep_key + "'");
    check_distinct(s, "sweep.values", s.sweep_key, s.sweep_values);
  }
  if (!s.eval_key.empty()) {
    check_eval_key(s, "eval.key", s.eval_key);
    if (!is_config_key(s.eval_key))
      throw ConfigError(s.source, "eval.key", "unknown config key '" + s.eval_key + "'");
    check_distinct(s, "eval.values", s.eval_key, s.eval_values);
    for (const auto& o : s.eval_sets) {
      check_eval_key(s, "eval.set." + key_of(o), key_of(o));
      if (key_of(o) == s.eval_key)
        throw ConfigError(s.source, "eval.set." + key_of(o), "is eval.key itself");
    }
  }
}

}  // namespace cavg::suite::detail
