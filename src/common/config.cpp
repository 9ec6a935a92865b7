// The config schema: one table entry per dotted key, each with its type, its accessor into Config,
// and its allowed range. Parsing, overrides, validation and the resolved YAML all go through it.
#include "cavg/common/config.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <sstream>

#include "cavg/common/error.hpp"
#include "cavg/common/hash.hpp"
#include "common/config_schema.hpp"

namespace cavg {

const char* to_string(AdjacencyMode v) {
  return config_detail::choice_name(config_detail::spellings().adjacency, v);
}
const char* to_string(NoiseScaling v) {
  return config_detail::choice_name(config_detail::spellings().noise, v);
}
const char* to_string(HumanController v) {
  return config_detail::choice_name(config_detail::spellings().controller, v);
}
const char* to_string(ActionMode v) {
  return config_detail::choice_name(config_detail::spellings().action, v);
}
const char* to_string(NnBackend v) { return v == NnBackend::kXsmm ? "xsmm" : "eigen"; }
bool xsmm_built() {
#ifdef CAVG_HAVE_XSMM
  return true;
#else
  return false;
#endif
}
NnBackend default_nn_backend() { return xsmm_built() ? NnBackend::kXsmm : NnBackend::kEigen; }
const char* to_string(CarFollowModel v) {
  return config_detail::choice_name(config_detail::spellings().car_follow, v);
}

namespace {

using namespace config_detail;

// The (key, value) leaves of `node`; an unknown key or a non-mapping section goes to `errors`.
void flatten(const YAML::Node& node, const std::string& prefix, const std::string& source,
             std::vector<std::pair<std::string, YAML::Node>>& out,
             std::vector<ConfigError>& errors) {
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string name = it->first.as<std::string>();
    const std::string key = prefix.empty() ? name : prefix + "." + name;
    const YAML::Node value = it->second;
    if (schema().find(key)) {
      out.emplace_back(key, value);
    } else if (schema().is_prefix(key)) {
      if (value.IsNull()) continue;
      if (!value.IsMap())
        errors.emplace_back(where_of(source, value), key, "expected a mapping");
      else
        flatten(value, key, source, out, errors);
    } else {
      errors.emplace_back(where_of(source, it->first), key, "unknown key");
    }
  }
}

void validate(const Config& c, const std::string& source) {
  if (!(c.env.action_min_mps2 < c.env.action_max_mps2))
    throw ConfigError(source, "env.action_min_mps2", "must be below env.action_max_mps2");
  if (c.eval.automation_on_s > c.env.horizon * c.env.sim_step_s * c.env.sims_per_step)
    throw ConfigError(source, "eval.automation_on_s", "is beyond the episode's end");
  validate_scenario(c);
}

// The sumo scenario's files relative to the config file's directory (SUMO's own convention for
// the paths inside a .sumocfg), made absolute so that a run's config.yaml finds them again.
void resolve_scenario_paths(Config& c) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path base = fs::is_regular_file(c.source, ec) ? fs::absolute(c.source, ec).parent_path()
                                                          : fs::current_path(ec);
  auto resolve = [&](std::string& p) {
    if (!p.empty() && fs::path(p).is_relative()) p = (base / p).lexically_normal().string();
  };
  auto& s = c.scenario.sumo;
  resolve(s.config);
  resolve(s.net);
  for (auto& p : s.routes) resolve(p);
  for (auto& p : s.additional) resolve(p);
}

// Every key-level error (unknown keys, wrong types, out-of-range values, bad overrides) is
// collected and reported together; the cross-key checks of validate() run once those pass.
// The --set key=value overrides as (key, YAML value); each malformed, unknown, repeated or
// unparsable one is an error in `errors` instead.
std::vector<std::pair<std::string, YAML::Node>> parse_overrides(
    const std::vector<std::string>& overrides, std::vector<ConfigError>& errors) {
  std::vector<std::pair<std::string, YAML::Node>> over;
  std::set<std::string> over_keys;
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    if (eq == std::string::npos || eq == 0) {
      errors.emplace_back("--set", o, "expected key=value");
      continue;
    }
    const std::string key = o.substr(0, eq);
    if (!schema().find(key)) {
      errors.emplace_back("--set", key, "unknown key");
      continue;
    }
    if (!over_keys.insert(key).second) {
      errors.emplace_back("--set", key, "given twice; give each key once");
      continue;
    }
    try {
      over.emplace_back(key, load_yaml(o.substr(eq + 1), "--set"));
    } catch (const ConfigError& e) {
      errors.emplace_back("--set", key, std::string("cannot parse value '") + o.substr(eq + 1) +
                                            "': " + e.what());
    }
  }
  return over;
}

Config parse_root(const YAML::Node& root, const std::string& source,
                  const std::vector<std::string>& overrides) {
  std::vector<ConfigError> errors;
  std::vector<std::pair<std::string, YAML::Node>> flat;
  if (root.IsDefined() && !root.IsNull()) {
    if (!root.IsMap()) throw ConfigError(source, "", "top level must be a mapping");
    flatten(root, "", source, flat, errors);
  }
  // One spelling per key: `env.horizon: 1` beside `env: {horizon: 2}` is a duplicate.
  for (std::size_t i = 0; i < flat.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (flat[i].first == flat[j].first)
        errors.emplace_back(where_of(source, flat[i].second), flat[i].first,
                            "duplicate key (also given at " + where_of(source, flat[j].second) +
                                ", spelt another way: dotted or nested)");
  if (flat.empty() && errors.empty() && overrides.empty())
    throw ConfigError(source, "",
                      "empty config (no key): a run states at least its scenario, "
                      "e.g. scenario: {name: ring}");
  const std::vector<std::pair<std::string, YAML::Node>> over = parse_overrides(overrides, errors);

  Config cfg;
  cfg.source = source;
  std::set<std::string> given;
  // scenario.name first: the scenario decides the defaults the rest is laid over.
  auto apply = [&](const std::pair<std::string, YAML::Node>& kv, const std::string& src) {
    try {
      schema().find(kv.first)->set(cfg, kv.second, where_of(src, kv.second));
      given.insert(kv.first);
    } catch (const ConfigError& e) {
      errors.push_back(e);
    }
  };
  for (const auto& kv : flat) apply(kv, source);
  for (const auto& kv : over) apply(kv, "--set");
  if (errors.size() == 1) throw errors.front();
  if (!errors.empty()) throw ConfigError(errors);
  for (const std::string& key : given)
    if (!key_shown(key, cfg))
      errors.emplace_back(source, key, "does not apply to scenario '" + cfg.scenario.name + "'");
  if (!errors.empty()) throw errors.front();
  apply_scenario_defaults(cfg, given);
  apply_method_defaults(cfg, given);
  validate(cfg, source);
  resolve_scenario_paths(cfg);
  return cfg;
}

}  // namespace

Config parse_config(const std::string& yaml_text, const std::string& source,
                    const std::vector<std::string>& overrides) {
  const std::size_t nul = yaml_text.find('\0');
  if (nul != std::string::npos)
    throw ConfigError(source, "", "binary data (a NUL byte at offset " + std::to_string(nul) +
                                      "); a config is YAML text");
  const YAML::Node root = load_yaml(yaml_text, source);
  try {
    return parse_root(root, source, overrides);
  } catch (const YAML::Exception& e) {  // a node shape the schema code did not expect
    throw ConfigError(source, "", std::string("YAML error: ") + e.what());
  }
}

std::string read_config_text(const std::string& path) {
  // stat() before open(): a FIFO or a device is refused without blocking on it or reading it.
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw InputError(path + ": cannot read the config file: " + std::strerror(errno));
  if (S_ISDIR(st.st_mode))
    throw InputError(path + ": cannot read the config file: it is a directory");
  if (!S_ISREG(st.st_mode))
    throw InputError(path + ": cannot read the config file: not a regular file");
  if (st.st_size > static_cast<off_t>(kMaxConfigBytes))
    throw InputError(path + ": cannot read the config file: larger than " +
                     std::to_string(kMaxConfigBytes) + " bytes");
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw InputError(path + ": cannot read the config file: " + std::strerror(errno));
  std::string text;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      throw InputError(path + ": cannot read the config file: " + std::strerror(err));
    }
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > kMaxConfigBytes) {  // grew while being read
      ::close(fd);
      throw InputError(path + ": cannot read the config file: larger than " +
                       std::to_string(kMaxConfigBytes) + " bytes");
    }
  }
  ::close(fd);
  return text;
}

Config load_config(const std::string& path, const std::vector<std::string>& overrides) {
  return parse_config(read_config_text(path), path, overrides);
}

Config load_run_config(const std::string& path, const std::vector<std::string>& overrides) {
  const std::string text = read_config_text(path);
  bool has_backend = true;
  try {
    const YAML::Node root = YAML::Load(text);
    if (root.IsMap()) {  // IsDefined first: a missing key's node throws on IsMap()
      const YAML::Node nn = root["nn"];
      has_backend = nn.IsDefined() && nn.IsMap() && nn["backend"].IsDefined();
    }
  } catch (const YAML::Exception&) {
    // parse_config reports the file's own error below
  }
  std::vector<std::string> sets = overrides;
  const bool set_here = std::any_of(sets.begin(), sets.end(), [](const std::string& o) {
    return o.rfind("nn.backend=", 0) == 0;
  });
  if (!has_backend && !set_here) sets.insert(sets.begin(), "nn.backend=eigen");
  return parse_config(text, path, sets);
}

std::string to_yaml(const Config& cfg) {
  // Nested mapping in schema order, written by hand so the text is stable across yaml-cpp versions.
  std::ostringstream os;
  std::vector<std::string> open;  // currently open mapping path
  for (const auto& e : schema().entries()) {
    if (!key_shown(e.key, cfg)) continue;
    std::vector<std::string> parts;
    std::stringstream ks(e.key);
    for (std::string p; std::getline(ks, p, '.');) parts.push_back(p);
    size_t common = 0;
    while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common])
      ++common;
    open.resize(common);
    for (size_t i = common; i + 1 < parts.size(); ++i) {
      os << std::string(2 * i, ' ') << parts[i] << ":\n";
      open.push_back(parts[i]);
    }
    os << std::string(2 * (parts.size() - 1), ' ') << parts.back() << ": " << e.get(cfg) << "\n";
  }
  return os.str();
}

std::string config_hash(const Config& cfg) {
  const std::string text = to_yaml(cfg);
  const std::uint64_t h = fnv1a64(text);
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::vector<ConfigChange> config_diff(const Config& before, const Config& after) {
  std::vector<ConfigChange> out;
  for (const auto& e : schema().entries()) {
    if (!key_shown(e.key, before) && !key_shown(e.key, after)) continue;
    std::string b = e.get(before), a = e.get(after);
    if (a != b) out.push_back({e.key, std::move(b), std::move(a)});
  }
  return out;
}

std::string canonical_value(const std::string& key, const std::string& value) {
  const KeySpec* spec = schema().find(key);
  if (!spec) throw ConfigError("--set", key, "unknown key");
  Config c;
  spec->set(c, load_yaml(value, "--set"), "--set");
  return spec->get(c);
}

std::vector<std::string> merge_overrides(const std::vector<std::string>& overrides) {
  std::vector<std::string> out;
  for (const std::string& o : overrides) {
    const std::string key = o.substr(0, o.find('='));
    bool replaced = false;
    for (std::string& prev : out)
      if (prev.substr(0, prev.find('=')) == key) {
        prev = o;
        replaced = true;
      }
    if (!replaced) out.push_back(o);
  }
  return out;
}

bool is_config_key(const std::string& key) { return schema().find(key) != nullptr; }

std::vector<std::string> config_keys() {
  std::vector<std::string> keys;
  for (const auto& e : schema().entries()) keys.push_back(e.key);
  return keys;
}

}  // namespace cavg
