// The config schema: one table entry per dotted key, each with its type, its accessor into Config,
// and its allowed range. Parsing, overrides, validation and the resolved YAML all go through it.
#include "cavg/common/config.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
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

std::string format_double(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof(buf), v);
  std::string s(buf, res.ptr);
  // Keep a float-looking literal so the YAML reads back as a number of the same kind.
  if (s.find_first_of(".eE") == std::string::npos && s.find("inf") == std::string::npos &&
      s.find("nan") == std::string::npos)
    s += ".0";
  return s;
}

std::string where_of(const std::string& source, const YAML::Node& node) {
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

double as_double(const YAML::Node& n, const std::string& where, const std::string& key) {
  const double v = scalar_as<double>(n, where, key, "a number");
  if (!std::isfinite(v)) throw ConfigError(where, key, "must be finite");
  return v;
}

void check_range(double v, double lo, double hi, const std::string& where,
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

#define CAVG_REF(type, member) [](Config& c) -> type& { return c.member; }

const Schema& schema() {
  static const Schema s = [] {
    Schema s;
    constexpr double kInf = std::numeric_limits<double>::infinity();
    s.add_custom({"seed", "run seed; episode seeds derive from it",
                  [](Config& c, const YAML::Node& n, const std::string& w) {
                    const std::string text = n.IsScalar() ? n.Scalar() : std::string();
                    std::uint64_t v = 0;
                    auto res = std::from_chars(text.data(), text.data() + text.size(), v);
                    if (!n.IsScalar() || res.ec != std::errc() ||
                        res.ptr != text.data() + text.size())
                      throw ConfigError(w, "seed",
                                        "expected a non-negative integer, got '" + text + "'");
                    c.seed = v;
                  },
                  [](const Config& c) { return std::to_string(c.seed); }});
    s.add_enum<ScenarioName>("scenario.name", CAVG_REF(ScenarioName, scenario.name),
                             {{"ring", ScenarioName::kRing},
                              {"figure_eight", ScenarioName::kFigureEight},
                              {"merge", ScenarioName::kMerge}},
                             "scenario");
    s.add_custom(
        {"scenario.ring.length_m", "ring length L (m), or [min, max] drawn per reset",
         [](Config& c, const YAML::Node& n, const std::string& w) {
           const std::string key = "scenario.ring.length_m";
           double lo = 0, hi = 0;
           if (n.IsSequence()) {
             if (n.size() != 2) throw ConfigError(w, key, "expected a number or [min, max]");
             lo = as_double(n[0], w, key);
             hi = as_double(n[1], w, key);
             if (hi < lo) throw ConfigError(w, key, "range [min, max] has max < min");
           } else {
             lo = hi = as_double(n, w, key);
           }
           check_range(lo, 50.0, 5000.0, w, key);
           check_range(hi, 50.0, 5000.0, w, key);
           c.scenario.ring.length_min_m = lo;
           c.scenario.ring.length_max_m = hi;
         },
         [](const Config& c) {
           const auto& r = c.scenario.ring;
           if (!r.length_is_range()) return format_double(r.length_min_m);
           return "[" + format_double(r.length_min_m) + ", " + format_double(r.length_max_m) + "]";
         }});
    s.add_int("scenario.ring.lanes", CAVG_REF(int, scenario.ring.lanes), 1, 4, "ring lanes");
    s.add_double("scenario.ring.speed_limit_mps", CAVG_REF(double, scenario.ring.speed_limit_mps),
                 1, 70, "ring speed limit");
    s.add_double("scenario.figure_eight.radius_m",
                 CAVG_REF(double, scenario.figure_eight.radius_m), 5, 1000, "ring radius r");
    s.add_int("scenario.figure_eight.lanes", CAVG_REF(int, scenario.figure_eight.lanes), 1, 4,
              "lanes");
    s.add_double("scenario.figure_eight.speed_limit_mps",
                 CAVG_REF(double, scenario.figure_eight.speed_limit_mps), 1, 70, "speed limit");
    s.add_double("scenario.merge.inflow_vph", CAVG_REF(double, scenario.merge.inflow_vph), 0,
                 10000, "highway inflow (veh/h)");
    s.add_double("scenario.merge.ramp_inflow_vph",
                 CAVG_REF(double, scenario.merge.ramp_inflow_vph), 0, 10000, "ramp inflow");
    s.add_double("scenario.merge.inflow_length_m",
                 CAVG_REF(double, scenario.merge.inflow_length_m), 1, 10000, "");
    s.add_double("scenario.merge.premerge_length_m",
                 CAVG_REF(double, scenario.merge.premerge_length_m), 1, 10000, "");
    s.add_double("scenario.merge.postmerge_length_m",
                 CAVG_REF(double, scenario.merge.postmerge_length_m), 1, 10000, "");
    s.add_double("scenario.merge.ramp_inflow_length_m",
                 CAVG_REF(double, scenario.merge.ramp_inflow_length_m), 1, 10000, "");
    s.add_double("scenario.merge.merge_length_m", CAVG_REF(double, scenario.merge.merge_length_m),
                 1, 10000, "");
    s.add_int("scenario.merge.highway_lanes", CAVG_REF(int, scenario.merge.highway_lanes), 1, 4,
              "");
    s.add_int("scenario.merge.merge_lanes", CAVG_REF(int, scenario.merge.merge_lanes), 1, 4, "");
    s.add_double("scenario.merge.speed_limit_mps",
                 CAVG_REF(double, scenario.merge.speed_limit_mps), 1, 70, "");
    s.add_double("scenario.merge.highway_depart_speed_mps",
                 CAVG_REF(double, scenario.merge.highway_depart_speed_mps), 0, 70, "");
    s.add_double("scenario.merge.ramp_depart_speed_mps",
                 CAVG_REF(double, scenario.merge.ramp_depart_speed_mps), 0, 70, "");

    s.add_int("traffic.vehicles", CAVG_REF(int, traffic.vehicles), 1, 1000,
              "vehicles on closed networks");
    s.add_double("traffic.penetration", CAVG_REF(double, traffic.penetration), 0, 1, "CAV share");
    s.add_int("traffic.max_agents", CAVG_REF(int, traffic.max_agents), 1, 1000, "agent slots");
    s.add_double("traffic.cav_min_gap_m", CAVG_REF(double, traffic.cav_min_gap_m), 0, 20,
                 "SUMO minGap of CAVs is at least this");
    s.add_int("traffic.cav_speed_mode", CAVG_REF(int, traffic.cav_speed_mode), 0, 63,
              "SUMO speed mode of policy-driven CAVs");

    s.add_double("human.v0_mps", CAVG_REF(double, human.v0_mps), 0.1, 100, "IDM v0");
    s.add_double("human.time_headway_s", CAVG_REF(double, human.time_headway_s), 0, 10, "IDM T");
    s.add_double("human.a_max_mps2", CAVG_REF(double, human.a_max_mps2), 0.01, 20, "IDM a");
    s.add_double("human.b_mps2", CAVG_REF(double, human.b_mps2), 0.01, 20, "IDM b");
    s.add_double("human.delta", CAVG_REF(double, human.delta), 0.1, 20, "IDM delta");
    s.add_double("human.s0_m", CAVG_REF(double, human.s0_m), 0, 50, "IDM s0");
    s.add_double("human.noise_std", CAVG_REF(double, human.noise_std), 0, 10,
                 "IDM acceleration noise std (m/s^2)");
    s.add_enum<NoiseScaling>("human.noise_scaling", CAVG_REF(NoiseScaling, human.noise_scaling),
                             {{"per_step", NoiseScaling::kPerStep},
                              {"sqrt_dt", NoiseScaling::kSqrtDt}},
                             "noise form");
    s.add_enum<HumanController>("human.controller", CAVG_REF(HumanController, human.controller),
                                {{"idm", HumanController::kIdm}, {"sumo", HumanController::kSumo}},
                                "who drives vehicles no policy drives");
    s.add_int("human.speed_mode", CAVG_REF(int, human.speed_mode), 0, 63,
              "SUMO speed mode of vehicles no policy drives");
    s.add_double("human.vtype.accel_mps2", CAVG_REF(double, human.vtype.accel_mps2), 0.01, 20,
                 "SUMO vType accel");
    s.add_double("human.vtype.decel_mps2", CAVG_REF(double, human.vtype.decel_mps2), 0.01, 20,
                 "SUMO vType decel");
    s.add_double("human.vtype.min_gap_m", CAVG_REF(double, human.vtype.min_gap_m), 0, 20,
                 "SUMO vType minGap");
    s.add_double("human.vtype.tau_s", CAVG_REF(double, human.vtype.tau_s), 0.01, 10,
                 "SUMO vType tau");
    s.add_double("human.vtype.speed_dev", CAVG_REF(double, human.vtype.speed_dev), 0, 1,
                 "SUMO vType speedDev");
    s.add_double("human.vtype.sigma", CAVG_REF(double, human.vtype.sigma), 0, 1,
                 "SUMO vType sigma (Krauss)");
    s.add_enum<CarFollowModel>("human.vtype.car_follow_model",
                               CAVG_REF(CarFollowModel, human.vtype.car_follow_model),
                               {{"IDM", CarFollowModel::kIdm}, {"Krauss", CarFollowModel::kKrauss}},
                               "SUMO carFollowModel");

    s.add_int("env.horizon", CAVG_REF(int, env.horizon), 1, 1000000, "decision steps");
    s.add_int("env.warmup_steps", CAVG_REF(int, env.warmup_steps), 0, 1000000, "warm-up steps");
    s.add_double("env.sim_step_s", CAVG_REF(double, env.sim_step_s), 0.001, 10, "SUMO step");
    s.add_int("env.sims_per_step", CAVG_REF(int, env.sims_per_step), 1, 100, "");
    s.add_double("env.target_speed_mps", CAVG_REF(double, env.target_speed_mps), 0, 100,
                 "v_T (> 0: the velocity adjacency and the speed reward divide by it)", true);
    s.add_double("env.action_min_mps2", CAVG_REF(double, env.action_min_mps2), -20, 0, "a_dec");
    s.add_double("env.action_max_mps2", CAVG_REF(double, env.action_max_mps2), 0, 20, "a_acc");
    s.add_enum<ActionMode>("env.action_mode", CAVG_REF(ActionMode, env.action_mode),
                           {{"accel", ActionMode::kAccel},
                            {"idm_residual", ActionMode::kIdmResidual}},
                           "what a CAV's action means");
    s.add_double("env.w_v", CAVG_REF(double, env.w_v), 0, 1000, "speed weight");
    s.add_double("env.w_a", CAVG_REF(double, env.w_a), 0, 1000, "acceleration weight");
    s.add_double("env.w_h", CAVG_REF(double, env.w_h), 0, 1000, "headway weight");
    s.add_double("env.accel_threshold_mps2", CAVG_REF(double, env.accel_threshold_mps2), 0, 20,
                 "a_hat");
    s.add_double("env.t_min_s", CAVG_REF(double, env.t_min_s), 0.01, 100, "t_min");
    s.add_double("env.collision_penalty", CAVG_REF(double, env.collision_penalty), -1e12, 0,
                 "terminal penalty (< 0); -1 = derived default");
    s.add_bool("env.cav_relative_features", CAVG_REF(bool, env.cav_relative_features),
               "add leading/following CAV features");

    s.add_double("graph.scan_scale_m", CAVG_REF(double, graph.scan_scale_m), 0, 10000, "SC");
    s.add_int("graph.max_neighbors", CAVG_REF(int, graph.max_neighbors), 0, 256, "m");
    s.add_enum<AdjacencyMode>("graph.adjacency", CAVG_REF(AdjacencyMode, graph.adjacency),
                              {{"both", AdjacencyMode::kBoth},
                               {"position", AdjacencyMode::kPosition},
                               {"velocity", AdjacencyMode::kVelocity}},
                              "adjacency information");
    s.add_double("graph.length_scale_m", CAVG_REF(double, graph.length_scale_m), 1e-3, 10000,
                 "sigma");
    s.add_double("graph.amplitude", CAVG_REF(double, graph.amplitude), 1e-6, 1e6, "A");

    s.add_int("model.hidden", CAVG_REF(int, model.hidden), 1, 4096, "hidden width");
    s.add_int("model.heads", CAVG_REF(int, model.heads), 0, 64, "attention heads");
    s.add_int("model.head_dim", CAVG_REF(int, model.head_dim), 1, 1024, "width per head");
    s.add_double("model.init_log_std", CAVG_REF(double, model.init_log_std), -10, 2, "");

    s.add_enum<MethodName>("method.name", CAVG_REF(MethodName, method.name),
                           {{"idm", MethodName::kIdm},
                            {"ppo", MethodName::kPpo},
                            {"ddpg", MethodName::kDdpg},
                            {"mappo", MethodName::kMappo},
                            {"maddpg", MethodName::kMaddpg},
                            {"marl_cavg", MethodName::kMarlCavg}},
                           "method");

    s.add_int("train.episodes", CAVG_REF(int, train.episodes), 1, 10000000, "");
    s.add_int("train.episodes_per_update", CAVG_REF(int, train.episodes_per_update), 1, 100000,
              "");
    s.add_int("train.epochs", CAVG_REF(int, train.epochs), 1, 1000, "");
    s.add_int("train.minibatch", CAVG_REF(int, train.minibatch), 1, 10000000,
              "rows per minibatch when train.minibatches is 0");
    s.add_int("train.minibatches", CAVG_REF(int, train.minibatches), 0, 100000,
              "minibatches (Adam steps) per epoch; 0 = from train.minibatch");
    s.add_double("train.lr", CAVG_REF(double, train.lr), 0, 1, "");
    s.add_double("train.gamma", CAVG_REF(double, train.gamma), 0, 1, "");
    s.add_double("train.gae_lambda", CAVG_REF(double, train.gae_lambda), 0, 1, "");
    s.add_double("train.clip", CAVG_REF(double, train.clip), 0, 10, "");
    s.add_double("train.vf_coef", CAVG_REF(double, train.vf_coef), 0, 1000, "");
    s.add_double("train.ent_coef", CAVG_REF(double, train.ent_coef), 0, 1000, "");
    s.add_double("train.max_grad_norm", CAVG_REF(double, train.max_grad_norm), 0, 1e9,
                 "0 = no clipping");
    s.add_bool("train.normalize_advantages", CAVG_REF(bool, train.normalize_advantages), "");
    s.add_double("train.reward_scale", CAVG_REF(double, train.reward_scale), 1e-9, 1e9,
                 "learner reward = env reward * reward_scale");
    s.add_int("train.checkpoint_every", CAVG_REF(int, train.checkpoint_every), 1, 1000000, "");
    s.add_int("train.replay_size", CAVG_REF(int, train.replay_size), 1, 100000000, "");
    s.add_int("train.batch_size", CAVG_REF(int, train.batch_size), 1, 1000000, "");
    s.add_double("train.tau", CAVG_REF(double, train.tau), 0, 1, "");
    s.add_double("train.exploration_std", CAVG_REF(double, train.exploration_std), 0, 100, "");
    s.add_double("train.noise_anticorrelation", CAVG_REF(double, train.noise_anticorrelation), 0,
                 0.999, "rho of the training-time action noise");
    s.add_bool("train.warm_start_uniform", CAVG_REF(bool, train.warm_start_uniform),
               "off-policy warm start: uniform actions (else actor + noise)");
    s.add_int("train.warm_start_steps", CAVG_REF(int, train.warm_start_steps), 0, 100000000, "");
    s.add_int("train.update_every_steps", CAVG_REF(int, train.update_every_steps), 1, 1000000,
              "off-policy: env steps per gradient step");

    s.add_int("eval.episodes", CAVG_REF(int, eval.episodes), 1, 100000, "");
    s.add_double("eval.automation_on_s", CAVG_REF(double, eval.automation_on_s), 0, kInf, "");
    s.add_int("eval.spacetime_every", CAVG_REF(int, eval.spacetime_every), 0, 1000000,
              "0 = no space-time CSV");

    s.add_string("sumo.netconvert", CAVG_REF(std::string, sumo.netconvert),
                 "netconvert executable");
    s.add_string("sumo.network_dir", CAVG_REF(std::string, sumo.network_dir),
                 "generated network dir; empty = <out>/network");
    s.add_double("sumo.netconvert_timeout_s", CAVG_REF(double, sumo.netconvert_timeout_s), 0,
                 1e6, "netconvert is stopped (an error) after this long", true);
    return s;
  }();
  return s;
}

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

// Figure-eight calibration (scenarios.md section 7).
constexpr double kEightHumanMinGapM = 2.5;
constexpr int kEightHumanSpeedMode = 25;  // safe speed + right of way + brake hard at red

// Scenario-dependent defaults for keys the user did not give.
void apply_scenario_defaults(Config& c, const std::set<std::string>& given) {
  auto def = [&](const char* key, auto& field, auto value) {
    if (!given.count(key)) field = value;
  };
  switch (c.scenario.name) {
    case ScenarioName::kRing:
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
      break;
    case ScenarioName::kFigureEight:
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
      break;
    case ScenarioName::kMerge:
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
      break;
  }
  if (c.scenario.name != ScenarioName::kMerge && !given.count("traffic.max_agents")) {
    // One slot per CAV on closed networks (at least one so shapes are never empty).
    c.traffic.max_agents = std::max(
        1, static_cast<int>(std::lround(c.traffic.penetration * c.traffic.vehicles)));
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
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                const std::string& value) override {
    node(mark, &value, false);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    const std::string path = node(mark, nullptr, true);
    frames_.push_back({false, true, path, {}, "", 0});
  }
  void OnSequenceEnd() override { frames_.pop_back(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    const std::string path = node(mark, nullptr, true);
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
  std::vector<std::pair<std::string, YAML::Node>> over;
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

std::vector<std::string> config_keys() {
  std::vector<std::string> keys;
  for (const auto& e : schema().entries()) keys.push_back(e.key);
  return keys;
}

}  // namespace cavg
