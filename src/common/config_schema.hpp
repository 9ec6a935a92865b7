// Internal to common: the config schema, one entry per dotted key with its parser, its range and
// its YAML rendering (config.cpp parses, validates and writes configs through it).
#pragma once

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"

namespace cavg::config_detail {


inline std::string format_double(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof(buf), v);
  std::string s(buf, res.ptr);
  // Keep a float-looking literal so the YAML reads back as a number of the same kind.
  if (s.find_first_of(".eE") == std::string::npos && s.find("inf") == std::string::npos &&
      s.find("nan") == std::string::npos)
    s += ".0";
  return s;
}

inline std::string where_of(const std::string& source, const YAML::Node& node) {
  const YAML::Mark m = node.Mark();
  if (m.line >= 0 && source != "--set") return source + ":" + std::to_string(m.line + 1);
  return source;
}

// One schema entry. `set` parses and range-checks a YAML value; `get` renders the current value as
// YAML flow text.
struct KeySpec {
  std::string key;
  std::string help;
  std::function<void(Config&, const YAML::Node&, const std::string& where)> set;
  std::function<std::string(const Config&)> get;
};

template <typename T>
T scalar_as(const YAML::Node& n, const std::string& where, const std::string& key,
            const char* type_name) {
  if (!n.IsScalar()) throw ConfigError(where, key, std::string("expected ") + type_name);
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw ConfigError(where, key,
                      std::string("expected ") + type_name + ", got '" + n.Scalar() + "'");
  }
}

inline double as_double(const YAML::Node& n, const std::string& where, const std::string& key) {
  const double v = scalar_as<double>(n, where, key, "a number");
  if (!std::isfinite(v)) throw ConfigError(where, key, "must be finite");
  return v;
}

inline void check_range(double v, double lo, double hi, const std::string& where,
                 const std::string& key, bool lo_open = false) {
  if (v < lo || v > hi || (lo_open && v == lo)) {
    std::ostringstream os;
    os << "value " << format_double(v) << " out of range " << (lo_open ? "(" : "[")
       << format_double(lo) << ", " << format_double(hi) << "]";
    throw ConfigError(where, key, os.str());
  }
}

template <typename E>
struct EnumChoice {
  const char* name;
  E value;
};

// Each config enum's spellings, once: the schema parses by them and to_string() prints by them.
// One function-local static, so that no static initialiser can see them unconstructed.
struct EnumSpellings {
  std::vector<EnumChoice<AdjacencyMode>> adjacency = {{"both", AdjacencyMode::kBoth},
                                                      {"position", AdjacencyMode::kPosition},
                                                      {"velocity", AdjacencyMode::kVelocity}};
  std::vector<EnumChoice<NoiseScaling>> noise = {{"per_step", NoiseScaling::kPerStep},
                                                 {"sqrt_dt", NoiseScaling::kSqrtDt}};
  std::vector<EnumChoice<HumanController>> controller = {{"idm", HumanController::kIdm},
                                                         {"sumo", HumanController::kSumo}};
  std::vector<EnumChoice<ActionMode>> action = {{"accel", ActionMode::kAccel},
                                                {"idm_residual", ActionMode::kIdmResidual}};
  std::vector<EnumChoice<CarFollowModel>> car_follow = {{"IDM", CarFollowModel::kIdm},
                                                        {"Krauss", CarFollowModel::kKrauss}};
};
inline const EnumSpellings& spellings() {
  static const EnumSpellings s;
  return s;
}

// The spelling of v in choices ("?" for a value the table lacks).
template <typename E>
const char* choice_name(const std::vector<EnumChoice<E>>& choices, E v) {
  for (const auto& c : choices)
    if (c.value == v) return c.name;
  return "?";
}

class Schema {
 public:
  using DoubleRef = std::function<double&(Config&)>;
  using IntRef = std::function<int&(Config&)>;

  /// `lo_open`: the lower bound itself is excluded (the value must be > lo).
  void add_double(const std::string& key, DoubleRef ref, double lo, double hi,
                  const std::string& help, bool lo_open = false) {
    entries_.push_back(
        {key, help,
         [=](Config& c, const YAML::Node& n, const std::string& w) {
           const double v = as_double(n, w, key);
           check_range(v, lo, hi, w, key, lo_open);
           ref(c) = v;
         },
         [=](const Config& c) { return format_double(ref(const_cast<Config&>(c))); }});
  }
  void add_int(const std::string& key, IntRef ref, long lo, long hi, const std::string& help) {
    entries_.push_back(
        {key, help,
         [=](Config& c, const YAML::Node& n, const std::string& w) {
           const std::string text = n.IsScalar() ? n.Scalar() : std::string();
           long v = 0;
           auto res = std::from_chars(text.data(), text.data() + text.size(), v);
           if (!n.IsScalar() || res.ec != std::errc() || res.ptr != text.data() + text.size())
             throw ConfigError(w, key, "expected an integer, got '" + text + "'");
           check_range(static_cast<double>(v), static_cast<double>(lo), static_cast<double>(hi),
                       w, key);
           ref(c) = static_cast<int>(v);
         },
         [=](const Config& c) { return std::to_string(ref(const_cast<Config&>(c))); }});
  }
  void add_bool(const std::string& key, std::function<bool&(Config&)> ref,
                const std::string& help) {
    entries_.push_back({key, help,
                        [=](Config& c, const YAML::Node& n, const std::string& w) {
                          ref(c) = scalar_as<bool>(n, w, key, "true or false");
                        },
                        [=](const Config& c) {
                          return std::string(ref(const_cast<Config&>(c)) ? "true" : "false");
                        }});
  }
  void add_string(const std::string& key, std::function<std::string&(Config&)> ref,
                  const std::string& help) {
    entries_.push_back({key, help,
                        [=](Config& c, const YAML::Node& n, const std::string& w) {
                          ref(c) = scalar_as<std::string>(n, w, key, "a string");
                        },
                        [=](const Config& c) {
                          YAML::Emitter e;
                          e << YAML::DoubleQuoted << ref(const_cast<Config&>(c));
                          return std::string(e.c_str());
                        }});
  }
  template <typename E>
  void add_enum(const std::string& key, std::function<E&(Config&)> ref,
                std::vector<EnumChoice<E>> choices, const std::string& help) {
    entries_.push_back(
        {key, help,
         [=](Config& c, const YAML::Node& n, const std::string& w) {
           const std::string s = scalar_as<std::string>(n, w, key, "a string");
           std::string allowed;
           for (const auto& ch : choices) {
             if (s == ch.name) {
               ref(c) = ch.value;
               return;
             }
             allowed += (allowed.empty() ? "" : ", ") + std::string(ch.name);
           }
           throw ConfigError(w, key, "unknown value '" + s + "' (allowed: " + allowed + ")");
         },
         [=](const Config& c) { return std::string(to_string(ref(const_cast<Config&>(c)))); }});
  }
  /// A list of strings: a YAML sequence, or one string for a list of one.
  void add_string_list(const std::string& key,
                       std::function<std::vector<std::string>&(Config&)> ref,
                       const std::string& help) {
    entries_.push_back({key, help,
                        [=](Config& c, const YAML::Node& n, const std::string& w) {
                          std::vector<std::string> v;
                          if (n.IsSequence()) {
                            for (const auto& item : n)
                              v.push_back(scalar_as<std::string>(item, w, key, "a string"));
                          } else if (!n.IsNull()) {
                            v.push_back(scalar_as<std::string>(n, w, key, "a list of strings"));
                          }
                          ref(c) = std::move(v);
                        },
                        [=](const Config& c) {
                          YAML::Emitter e;
                          e << YAML::Flow << YAML::BeginSeq;
                          for (const auto& s : ref(const_cast<Config&>(c)))
                            e << YAML::DoubleQuoted << s;
                          e << YAML::EndSeq;
                          return std::string(e.c_str());
                        }});
  }
  void add_custom(KeySpec spec) { entries_.push_back(std::move(spec)); }

  const KeySpec* find(const std::string& key) const {
    for (const auto& e : entries_)
      if (e.key == key) return &e;
    return nullptr;
  }
  bool is_prefix(const std::string& prefix) const {
    const std::string p = prefix + ".";
    for (const auto& e : entries_)
      if (e.key.compare(0, p.size(), p) == 0) return true;
    return false;
  }
  const std::vector<KeySpec>& entries() const { return entries_; }

 private:
  std::vector<KeySpec> entries_;
};

/// Parses one YAML document after the event-level checks of config_yaml.cpp: a key given twice in
/// one mapping, a non-scalar key, a second document, an explicit tag other than the plain type, a
/// quoted number or boolean, a control character. ConfigError naming `source` and the line.
YAML::Node load_yaml(const std::string& text, const std::string& source);

/// The schema of every key (built once).
const Schema& schema();

/// Scenario- and method-dependent defaults for keys the user did not give (`given`: the keys set
/// by the config or by --set); config_defaults.cpp.
void apply_scenario_defaults(Config& c, const std::set<std::string>& given);
void apply_method_defaults(Config& c, const std::set<std::string>& given);
/// The scenario's cross-key checks (its registry entry's validate).
void validate_scenario(const Config& c);
/// Whether config.yaml lists `key` for c's scenario: a key that is some scenario's own key
/// (ScenarioConfigEntry::own_keys) only for that scenario, every other key always.
bool key_shown(const std::string& key, const Config& c);

}  // namespace cavg::config_detail
