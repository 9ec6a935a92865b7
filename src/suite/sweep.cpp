// Suite expansion and the parallel, restartable sweep runner.
//
// Suite file format (YAML; every key but `scenarios`, `methods` and `seeds` is optional):
//
//   name: paper-tables                 # free text, shown in reports
//   scenarios:                         # label -> base config, paths relative to this file
//     ring: ../ring-v0.yaml            #   short form
//     merge:                           #   long form, with overrides for this scenario only
//       config: ../merge-v0.yaml
//       set: {traffic.penetration: 0.25}
//   methods: [idm, ppo, ddpg, mappo, maddpg, marl_cavg]
//   seeds: 10                          # a count (seeds 1..N) or an explicit list [1, 7, 9]
//   set:                               # --set overrides of every run
//     train.episodes: 100
//   sweep:                             # one swept key: one run per value
//     key: traffic.penetration
//     values: [0.2, 0.4, 0.6]
//   eval:                              # extra evaluations after each run, into RUN/eval_<v>/
//     key: env.target_speed_mps
//     values: [11.11, 16.67]
//     set: {eval.episodes: 5}          # overrides of every extra evaluation
//
// Override values are YAML scalars (or flow lists such as [220, 270]) passed verbatim as
// `--set key=value`. Run directories are named scenario__method[__<last key part>-<value>]__s<seed>.
#include "cavg/suite/sweep.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <set>
#include <thread>

#include "cavg/common/config.hpp"
#include "cavg/common/csv.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/process.hpp"
#include "cavg/common/run_layout.hpp"
#include "suite/index.hpp"
#include "suite/suite_checks.hpp"

namespace fs = std::filesystem;

namespace cavg::suite {

using namespace detail;


namespace {

// A YAML value as the text of a --set override: scalars verbatim, sequences in flow style.
std::string value_text(const YAML::Node& n, const std::string& source, const std::string& key) {
  if (n.IsScalar()) return n.Scalar();
  if (n.IsSequence()) {
    std::string s = "[";
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (!n[i].IsScalar())
        throw ConfigError(source, key, "list values must hold scalars");
      s += (i ? "," : "") + n[i].Scalar();
    }
    return s + "]";
  }
  throw ConfigError(source, key, "expected a scalar or a list of scalars");
}

std::vector<std::string> sets_of(const YAML::Node& n, const std::string& source,
                                 const std::string& key) {
  std::vector<std::string> out;
  if (!n) return out;
  if (!n.IsMap()) throw ConfigError(source, key, "expected a mapping of dotted.key: value");
  for (const auto& kv : n) {
    const std::string k = kv.first.as<std::string>();
    if (k.empty() || k.find('=') != std::string::npos)
      throw ConfigError(source, key, "bad override key '" + k + "'");
    out.push_back(k + "=" + value_text(kv.second, source, key + "." + k));
  }
  return out;
}

std::vector<std::string> value_list(const YAML::Node& n, const std::string& source,
                                    const std::string& key) {
  if (!n || !n.IsSequence() || n.size() == 0)
    throw ConfigError(source, key, "expected a non-empty list");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n.size(); ++i) out.push_back(value_text(n[i], source, key));
  return out;
}

void check_keys(const YAML::Node& n, const std::string& source, const std::string& where,
                const std::set<std::string>& allowed) {
  for (const auto& kv : n) {
    const std::string k = kv.first.as<std::string>();
    if (!allowed.count(k))
      throw ConfigError(source, where.empty() ? k : where + "." + k, "unknown key");
  }
}

std::string last_part(const std::string& dotted) {
  const auto p = dotted.rfind('.');
  return p == std::string::npos ? dotted : dotted.substr(p + 1);
}

bool is_valid_method(const std::string& m) { return find_method_config(m) != nullptr; }

}  // namespace

std::string sanitize_name(const std::string& value) {
  std::string s = value;
  for (char& c : s) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '+' || c == '-';
    if (!ok) c = '_';
  }
  return s.empty() ? "_" : s;
}

namespace {

// The `scenarios` mapping: label -> a config path, or {config, set}; paths relative to base_dir.
std::vector<SuiteScenario> parse_scenarios(const YAML::Node& sc, const std::string& source,
                                           const std::string& base_dir) {
  if (!sc || !sc.IsMap() || sc.size() == 0)
    throw ConfigError(source, "scenarios", "expected a non-empty mapping label -> config");
  std::vector<SuiteScenario> out;
  for (const auto& kv : sc) {
    SuiteScenario e;
    e.label = kv.first.as<std::string>();
    if (sanitize_name(e.label) != e.label || e.label.find("__") != std::string::npos)
      throw ConfigError(source, "scenarios." + e.label,
                        "labels may use only [A-Za-z0-9._+-], without '__'");
    std::string rel;
    if (kv.second.IsScalar()) {
      rel = kv.second.Scalar();
    } else if (kv.second.IsMap()) {
      check_keys(kv.second, source, "scenarios." + e.label, {"config", "set"});
      if (!kv.second["config"])
        throw ConfigError(source, "scenarios." + e.label + ".config", "missing");
      rel = kv.second["config"].as<std::string>();
      e.sets = sets_of(kv.second["set"], source, "scenarios." + e.label + ".set");
    } else {
      throw ConfigError(source, "scenarios." + e.label, "expected a path or {config, set}");
    }
    fs::path p(rel);
    if (p.is_relative()) p = fs::path(base_dir) / p;
    e.config_path = fs::absolute(p).lexically_normal().string();
    out.push_back(e);
  }
  return out;
}

// The `methods` list, each one a method name.
std::vector<std::string> parse_methods(const YAML::Node& m, const std::string& source) {
  std::vector<std::string> out;
  for (const auto& v : value_list(m, source, "methods")) {
    if (!is_valid_method(v)) {
      std::string names;
      for (const std::string& n : method_config_names()) names += (names.empty() ? "" : ", ") + n;
      throw ConfigError(source, "methods", "unknown method '" + v + "' (" + names + ")");
    }
    out.push_back(v);
  }
  return out;
}

// `seeds`: a count N (seeds 1..N) or an explicit list, without repeats.
std::vector<std::uint64_t> parse_seeds(const YAML::Node& sd, const std::string& source) {
  std::vector<std::uint64_t> out;
  if (!sd) throw ConfigError(source, "seeds", "missing (a count or a list)");
  if (sd.IsScalar()) {
    long long n = 0;
    try {
      n = sd.as<long long>();
    } catch (const YAML::Exception&) {
      throw ConfigError(source, "seeds",
                        "expected a count or a list of seeds, got '" + sd.Scalar() + "'");
    }
    if (n < 1 || n > 100000) throw ConfigError(source, "seeds", "count must be in [1, 100000]");
    for (long long i = 1; i <= n; ++i) out.push_back(static_cast<std::uint64_t>(i));
  } else if (sd.IsSequence() && sd.size() > 0) {
    for (std::size_t i = 0; i < sd.size(); ++i) {
      try {
        out.push_back(sd[i].as<std::uint64_t>());
      } catch (const YAML::Exception&) {
        throw ConfigError(source, "seeds",
                          "expected non-negative integer seeds, got '" +
                              (sd[i].IsScalar() ? sd[i].Scalar() : "?") + "'");
      }
    }
  } else {
    throw ConfigError(source, "seeds", "expected a count or a non-empty list");
  }
  if (std::set<std::uint64_t>(out.begin(), out.end()).size() != out.size())
    throw ConfigError(source, "seeds", "seeds repeat");
  return out;
}

// The optional `sweep` {key, values} and `eval` {key, values, set} sections, into `s`.
void parse_sweep_and_eval(const YAML::Node& root, const std::string& source, Suite& s) {
  if (const YAML::Node sw = root["sweep"]) {
    if (!sw.IsMap()) throw ConfigError(source, "sweep", "expected {key, values}");
    check_keys(sw, source, "sweep", {"key", "values"});
    if (!sw["key"]) throw ConfigError(source, "sweep.key", "missing");
    s.sweep_key = sw["key"].as<std::string>();
    s.sweep_values = value_list(sw["values"], source, "sweep.values");
  }
  if (const YAML::Node ev = root["eval"]) {
    if (!ev.IsMap()) throw ConfigError(source, "eval", "expected {key, values, set}");
    check_keys(ev, source, "eval", {"key", "values", "set"});
    if (!ev["key"]) throw ConfigError(source, "eval.key", "missing");
    s.eval_key = ev["key"].as<std::string>();
    s.eval_values = value_list(ev["values"], source, "eval.values");
    s.eval_sets = sets_of(ev["set"], source, "eval.set");
    std::set<std::string> dirs;
    for (const auto& v : s.eval_values)
      if (!dirs.insert(sanitize_name(v)).second)
        throw ConfigError(source, "eval.values", "two values share the directory eval_" +
                                                     sanitize_name(v));
  }
}

}  // namespace

Suite parse_suite(const std::string& yaml_text, const std::string& source,
                  const std::string& base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source, "", std::string("YAML syntax: ") + e.what());
  }
  if (!root.IsMap()) throw ConfigError(source, "", "a suite file must be a YAML mapping");
  check_keys(root, source, "", {"name", "scenarios", "methods", "seeds", "set", "sweep", "eval"});
  Suite s;
  s.source = source;
  try {
    s.name = root["name"] ? root["name"].as<std::string>() : fs::path(source).stem().string();
    s.scenarios = parse_scenarios(root["scenarios"], source, base_dir);
    s.methods = parse_methods(root["methods"], source);
    s.seeds = parse_seeds(root["seeds"], source);
    s.sets = sets_of(root["set"], source, "set");
    parse_sweep_and_eval(root, source, s);
    check_suite_keys(s);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source, "", std::string("bad value: ") + e.what());
  }
  return s;
}

Suite load_suite(const std::string& path) {
  if (!path_exists(path)) throw InputError("suite file not found: " + path);
  const std::string dir = fs::absolute(fs::path(path)).parent_path().string();
  return parse_suite(read_text_file(path), path, dir);
}

std::vector<RunSpec> expand_suite(const Suite& suite, bool validate) {
  std::vector<RunSpec> runs;
  std::set<std::string> names;
  const std::vector<std::string> no_sweep = {""};
  const auto& values = suite.sweep_key.empty() ? no_sweep : suite.sweep_values;
  for (const auto& sc : suite.scenarios) {
    if (!path_exists(sc.config_path))
      throw InputError(suite.source + ": scenario '" + sc.label + "': config not found: " +
                       sc.config_path);
    for (const auto& method : suite.methods) {
      for (const auto& value : values) {
        for (const std::uint64_t seed : suite.seeds) {
          RunSpec r;
          r.scenario = sc.label;
          r.method = method;
          r.sweep_value = value;
          r.seed = seed;
          r.config_path = sc.config_path;
          r.name = sc.label + "__" + method;
          if (!suite.sweep_key.empty())
            r.name += "__" + sanitize_name(last_part(suite.sweep_key)) + "-" + sanitize_name(value);
          r.name += "__s" + std::to_string(seed);
          r.sets = suite.sets;
          r.sets.insert(r.sets.end(), sc.sets.begin(), sc.sets.end());
          r.sets.push_back("method.name=" + method);
          if (!suite.sweep_key.empty()) r.sets.push_back(suite.sweep_key + "=" + value);
          r.sets.push_back("seed=" + std::to_string(seed));
          r.sets = merge_overrides(r.sets);  // a scenario's `set` wins over the suite's
          r.eval_values = suite.eval_values;
          if (!names.insert(r.name).second)
            throw ConfigError(suite.source, suite.sweep_key.empty() ? "scenarios" : "sweep.values",
                              "two runs share the directory name '" + r.name + "'");
          runs.push_back(std::move(r));
        }
      }
    }
  }
  // Validate after the name check, so that a name clash is reported as such.
  if (validate)
    for (const RunSpec& r : runs) {
      try {
        load_config(r.config_path, r.sets);
        for (const auto& v : r.eval_values) {
          std::vector<std::string> ev = r.sets;
          ev.insert(ev.end(), suite.eval_sets.begin(), suite.eval_sets.end());
          ev.push_back(suite.eval_key + "=" + v);
          load_config(r.config_path, merge_overrides(ev));
        }
      } catch (const ConfigError& e) {  // name the suite and the run, keep the config's message
        throw ConfigError(suite.source, e.key(), "run " + r.name + ": " + e.what());
      }
    }
  return runs;
}

std::string summary_relpath(const RunSpec& run) {
  const RunLayout in_run("");  // relative to the run directory
  return method_trains(run.method) ? in_run.eval().summary() : in_run.summary();
}

std::vector<RunStep> run_steps(const Suite& suite, const RunSpec& run,
                               const std::string& out_dir) {
  const std::string dir = path_join(out_dir, run.name);
  std::vector<RunStep> steps;
  auto add_sets = [](std::vector<std::string>& argv, const std::vector<std::string>& sets) {
    for (const auto& s : sets) {
      argv.push_back("--set");
      argv.push_back(s);
    }
  };
  const bool idm = !method_trains(run.method);
  RunStep main;
  main.argv = {idm ? "simulate" : "train", "--config", run.config_path, "--out", dir};
  add_sets(main.argv, run.sets);
  main.output = path_join(dir, summary_relpath(run));
  main.remove_before = dir;
  steps.push_back(main);
  for (const auto& v : run.eval_values) {
    const std::string edir = path_join(dir, "eval_" + sanitize_name(v));
    RunStep e;
    std::vector<std::string> sets = idm ? run.sets : std::vector<std::string>{};
    sets.insert(sets.end(), suite.eval_sets.begin(), suite.eval_sets.end());
    sets.push_back(suite.eval_key + "=" + v);
    if (idm)
      e.argv = {"simulate", "--config", run.config_path, "--out", edir};
    else
      e.argv = {"eval", "--run", dir, "--out", edir};
    add_sets(e.argv, merge_overrides(sets));
    e.output = RunLayout(edir).summary();
    e.remove_before = edir;
    steps.push_back(e);
  }
  return steps;
}

const char* to_string(RunStatus s) {
  switch (s) {
    case RunStatus::kPending: return "pending";
    case RunStatus::kComplete: return "complete";
    case RunStatus::kFailed: return "failed";
  }
  return "?";
}

}  // namespace cavg::suite
