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
#include <cstdio>
#include <cstdlib>
#include <cerrno>
#include <cstring>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <sstream>

#include "cavg/common/hash.hpp"
#include "common/config_schema.hpp"
#include "cavg/common/error.hpp"

namespace cavg {

const char* to_string(ScenarioName v) {
  switch (v) {
    case ScenarioName::kRing: return "ring";
    case ScenarioName::kFigureEight: return "figure_eight";
    case ScenarioName::kMerge: return "merge";
  }
  return "?";
}
const char* to_string(AdjacencyMode v) {
  switch (v) {
    case AdjacencyMode::kBoth: return "both";
    case AdjacencyMode::kPosition: return "position";
    case AdjacencyMode::kVelocity: return "velocity";
  }
  return "?";
}
const char* to_string(NoiseScaling v) {
  switch (v) {
    case NoiseScaling::kPerStep: return "per_step";
    case NoiseScaling::kSqrtDt: return "sqrt_dt";
  }
  return "?";
}
const char* to_string(MethodName v) {
  switch (v) {
    case MethodName::kIdm: return "idm";
    case MethodName::kPpo: return "ppo";
    case MethodName::kDdpg: return "ddpg";
    case MethodName::kMappo: return "mappo";
    case MethodName::kMaddpg: return "maddpg";
    case MethodName::kMarlCavg: return "marl_cavg";
  }
  return "?";
}
const char* to_string(HumanController v) {
  switch (v) {
    case HumanController::kIdm: return "idm";
    case HumanController::kSumo: return "sumo";
  }
  return "?";
}
const char* to_string(ActionMode v) {
  switch (v) {
    case ActionMode::kAccel: return "accel";
    case ActionMode::kIdmResidual: return "idm_residual";
  }
  return "?";
}
const char* to_string(CarFollowModel v) {
  switch (v) {
    case CarFollowModel::kIdm: return "IDM";
    case CarFollowModel::kKrauss: return "Krauss";
  }
  return "?";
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
  if (c.scenario.name != ScenarioName::kMerge) {
    const int n_cav = static_cast<int>(std::lround(c.traffic.penetration * c.traffic.vehicles));
    if (c.traffic.max_agents < n_cav)
      throw ConfigError(source, "traffic.max_agents",
                        "is " + std::to_string(c.traffic.max_agents) + " but the scenario has " +
                            std::to_string(n_cav) + " CAVs");
  }
  if (c.eval.automation_on_s > c.env.horizon * c.env.sim_step_s * c.env.sims_per_step)
    throw ConfigError(source, "eval.automation_on_s", "is beyond the episode's end");
  if (c.env.reward_waiting_at_zero && c.scenario.name != ScenarioName::kMerge)
    throw ConfigError(source, "env.reward_waiting_at_zero",
                      "applies to the merge's reward only (no vehicle waits to enter a closed "
                      "network)");
}

// What yaml-cpp's node API accepts silently but a config must not: a key given twice in one
// mapping (block or flow), a key that is not a scalar (`? [a, b]`), and a second document. The
// event parser reports every node with its mark, so each offence is named with its line.
class StructureCheck : public YAML::EventHandler {
 public:
  explicit StructureCheck(std::string source) : source_(std::move(source)) {}

  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents_ > 1)
      throw ConfigError(at(mark), "",
                        "a second YAML document ('---'); a config is a single document");
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { node(mark, nullptr, false); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { node(mark, nullptr, true); }
  void OnScalar(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t,
                const std::string& value) override {
    const bool is_key = !frames_.empty() && frames_.back().map && frames_.back().expect_key;
    const std::string path = node(mark, &value, false);
    check_scalar(mark, path, tag, value, is_key);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    const std::string path = node(mark, nullptr, true);
    check_collection_tag(mark, path, tag, "tag:yaml.org,2002:seq");
    frames_.push_back({false, true, path, {}, "", 0});
  }
  void OnSequenceEnd() override { frames_.pop_back(); }
  void OnMapStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    const std::string path = node(mark, nullptr, true);
    check_collection_tag(mark, path, tag, "tag:yaml.org,2002:map");
    frames_.push_back({true, true, path, {}, "", 0});
  }
  void OnMapEnd() override { frames_.pop_back(); }

 private:
  struct Frame {
    bool map;
    bool expect_key;  // map: the next node is a key
    std::string path;  // dotted path of this collection
    std::set<std::string> keys;
    std::string key;  // map: the key whose value comes next
    int index;        // sequence: next element index
  };

  std::string at(const YAML::Mark& m) const {
    return m.line >= 0 ? source_ + ":" + std::to_string(m.line + 1) : source_;
  }
  std::string child(const std::string& parent, const std::string& name) const {
    return parent.empty() ? name : parent + "." + name;
  }

  void check_collection_tag(const YAML::Mark& mark, const std::string& path,
                            const std::string& tag, const char* core) const {
    if (tag.empty() || tag == "?" || tag == "!" || tag == core) return;
    throw ConfigError(at(mark), path, "explicit YAML tag '" + tag + "': write the plain value");
  }

  // One spelling per value: no control character (a NUL from "\0" included), no quoted number or
  // boolean, and no explicit tag but the plain scalar type the text already is.
  void check_scalar(const YAML::Mark& mark, const std::string& path, const std::string& tag,
                    const std::string& value, bool is_key) const {
    for (const char ch : value) {
      const auto c = static_cast<unsigned char>(ch);
      if (c < 0x20 || c == 0x7f) {
        char code[8];
        std::snprintf(code, sizeof code, "0x%02x", c);
        throw ConfigError(at(mark), path,
                          std::string("a control character (") + code + ") in a " +
                              (is_key ? "key" : "value") + "; a config holds plain text");
      }
    }
    const std::string plain = plain_type(value);
    if (tag.empty() || tag == "?") return;
    const std::string core = "tag:yaml.org,2002:";
    if (tag == "!" || tag == core + "str") {
      if (is_key || plain == "str") return;
      throw ConfigError(at(mark), path,
                        (tag == "!" ? "a quoted " : "a " + std::string("!!str-tagged ")) + plain +
                            " ('" + value + "'): write it without quotes or tag");
    }
    if (tag == core + plain) return;  // e.g. !!int 100: the type the plain text already has
    throw ConfigError(at(mark), path, "explicit YAML tag '" + tag + "' on '" + value +
                                          "': write the plain value");
  }

  // The YAML 1.2 core-schema type of a plain scalar: int, float, bool or str.
  static std::string plain_type(const std::string& v) {
    auto all = [&](std::size_t from, const char* set) {
      return from < v.size() && v.find_first_not_of(set, from) == std::string::npos;
    };
    if (v == "true" || v == "True" || v == "TRUE" || v == "false" || v == "False" ||
        v == "FALSE")
      return "bool";
    const std::size_t sign = !v.empty() && (v[0] == '+' || v[0] == '-') ? 1 : 0;
    if (all(sign, "0123456789")) return "int";
    if (v.rfind("0x", 0) == 0 && all(2, "0123456789abcdefABCDEF")) return "int";
    if (v.rfind("0o", 0) == 0 && all(2, "01234567")) return "int";
    const std::string rest = v.substr(sign);
    if (rest == ".inf" || rest == ".Inf" || rest == ".INF" || v == ".nan" || v == ".NaN" ||
        v == ".NAN")
      return "float";
    char* end = nullptr;
    if (!rest.empty() && (std::isdigit(static_cast<unsigned char>(rest[0])) || rest[0] == '.')) {
      std::strtod(rest.c_str(), &end);
      if (end && *end == '\0' && rest.find_first_of("xXpP") == std::string::npos) return "float";
    }
    return "str";
  }

  // A node starts: checks it as a key when it is one; returns the path of a value node.
  std::string node(const YAML::Mark& mark, const std::string* scalar, bool complex) {
    if (frames_.empty()) return "";
    Frame& f = frames_.back();
    if (!f.map) return f.path + "[" + std::to_string(f.index++) + "]";
    if (f.expect_key) {
      f.expect_key = false;
      if (complex || !scalar) {
        throw ConfigError(at(mark), f.path,
                          complex ? "a key must be a plain name, not a list, mapping or alias"
                                  : "a key must be a plain name, not empty or null");
      }
      const std::string key = child(f.path, *scalar);
      if (!f.keys.insert(*scalar).second) throw ConfigError(at(mark), key, "duplicate key");
      f.key = key;
      return key;
    }
    f.expect_key = true;
    return f.key;
  }

  std::string source_;
  int documents_ = 0;
  std::vector<Frame> frames_;
};

YAML::Node load_yaml(const std::string& text, const std::string& source) {
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    StructureCheck check(source);
    while (parser.HandleNextDocument(check)) {
    }
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(e.mark.line >= 0 ? source + ":" + std::to_string(e.mark.line + 1) : source,
                      "", "YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source, "", std::string("YAML error: ") + e.what());
  }
}

// Every key-level error (unknown keys, wrong types, out-of-range values, bad overrides) is
// collected and reported together; the cross-key checks of validate() run once those pass.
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
                            "duplicate key (also given at " +
                                where_of(source, flat[j].second) +
                                ", spelt another way: dotted or nested)");
  if (flat.empty() && errors.empty() && overrides.empty())
    throw ConfigError(source, "", "empty config (no key): a run states at least its scenario, "
                                  "e.g. scenario: {name: ring}");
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
  apply_scenario_defaults(cfg, given);
  apply_method_defaults(cfg, given);
  validate(cfg, source);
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

void validate_for_training(const Config& c) {
  if (c.scenario.name == ScenarioName::kMerge) {
    if (!(c.traffic.penetration > 0.0))
      throw ConfigError(c.source, "traffic.penetration",
                        "is 0: the merge inflow holds no CAV, so there is no agent to train");
    if (!(c.scenario.merge.inflow_vph > 0.0))
      throw ConfigError(c.source, "scenario.merge.inflow_vph",
                        "is 0: no vehicle (and no CAV) enters, so there is no agent to train");
    return;
  }
  const long n_cav = std::lround(c.traffic.penetration * c.traffic.vehicles);
  if (n_cav < 1) {
    std::ostringstream os;
    os << "gives no CAV (" << c.traffic.penetration << " x " << c.traffic.vehicles
       << " vehicles rounds to 0), so there is no agent to train";
    throw ConfigError(c.source, "traffic.penetration", os.str());
  }
}

std::string to_yaml(const Config& cfg) {
  // Nested mapping in schema order, written by hand so the text is stable across yaml-cpp versions.
  std::ostringstream os;
  std::vector<std::string> open;  // currently open mapping path
  for (const auto& e : schema().entries()) {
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
