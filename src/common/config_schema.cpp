// The config schema's table: every key, its accessor into Config, its type and its range.
#include <limits>

#include "common/config_schema.hpp"

namespace cavg::config_detail {

#define CAVG_REF(type, member) [](Config& c) -> type& { return c.member; }

namespace {

/// `key`: the name of an entry of a registry (`known` says whether one is registered, `names`
/// lists them for the error).
KeySpec registry_name_key(const std::string& key, const std::string& help,
                          bool (*known)(const std::string&), std::vector<std::string> (*names)(),
                          std::string& (*ref)(Config&)) {
  return {key, help,
          [=](Config& c, const YAML::Node& n, const std::string& w) {
            const std::string v = scalar_as<std::string>(n, w, key, "a string");
            if (!known(v)) {
              std::string allowed;
              for (const auto& name : names()) allowed += (allowed.empty() ? "" : ", ") + name;
              throw ConfigError(w, key, "unknown value '" + v + "' (allowed: " + allowed + ")");
            }
            ref(c) = v;
          },
          [=](const Config& c) { return ref(const_cast<Config&>(c)); }};
}

/// scenario.name: an entry of the scenario registry.
void add_scenario_name_key(Schema& s) {
  s.add_custom(registry_name_key(
      "scenario.name", "scenario (an entry of the scenario registry)",
      [](const std::string& v) { return find_scenario_config(v) != nullptr; },
      scenario_config_names, [](Config& c) -> std::string& { return c.scenario.name; }));
}

/// scenario.ring.length_m: a length, or a [min, max] range drawn per reset.
void add_ring_length_key(Schema& s) {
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
}

/// The keys of seed and scenario.*.
void add_seed_and_scenario_keys(Schema& s) {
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
  add_scenario_name_key(s);
  add_ring_length_key(s);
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
}

/// The keys of scenario.sumo.* (a user's own files).
void add_user_scenario_keys(Schema& s) {
  s.add_string("scenario.sumo.config", CAVG_REF(std::string, scenario.sumo.config),
               "a .sumocfg (relative to the config file)");
  s.add_string("scenario.sumo.net", CAVG_REF(std::string, scenario.sumo.net),
               "a .net.xml, when scenario.sumo.config is not set");
  s.add_string_list("scenario.sumo.routes", CAVG_REF(std::vector<std::string>, scenario.sumo.routes),
                    "route files, with scenario.sumo.net");
  s.add_string_list("scenario.sumo.additional",
                    CAVG_REF(std::vector<std::string>, scenario.sumo.additional),
                    "additional files, with scenario.sumo.net");
  s.add_double("scenario.sumo.v_max_mps", CAVG_REF(double, scenario.sumo.v_max_mps), 0, 100,
               "v_max of the observations; 0 = the network's highest lane speed");
  s.add_bool("scenario.sumo.merge_reward", CAVG_REF(bool, scenario.sumo.merge_reward),
             "the merge's reward form (headway term) instead of the ring's");
}

/// The keys of traffic.*.
void add_traffic_keys(Schema& s) {
  s.add_int("traffic.vehicles", CAVG_REF(int, traffic.vehicles), 1, 1000,
            "vehicles on closed networks");
  s.add_double("traffic.penetration", CAVG_REF(double, traffic.penetration), 0, 1, "CAV share");
  s.add_int("traffic.max_agents", CAVG_REF(int, traffic.max_agents), 1, 1000, "agent slots");
  s.add_double("traffic.cav_min_gap_m", CAVG_REF(double, traffic.cav_min_gap_m), 0, 20,
               "SUMO minGap of CAVs is at least this");
  s.add_int("traffic.cav_speed_mode", CAVG_REF(int, traffic.cav_speed_mode), 0, 63,
            "SUMO speed mode of policy-driven CAVs");
  s.add_string_list("traffic.cav_vtypes", CAVG_REF(std::vector<std::string>, traffic.cav_vtypes),
                    "sumo scenario: vTypes whose vehicles become CAVs with probability "
                    "traffic.penetration");
}

/// The keys of human.* (the IDM, then the SUMO vType).
void add_human_keys(Schema& s) {
  s.add_double("human.v0_mps", CAVG_REF(double, human.v0_mps), 0.1, 100, "IDM v0");
  s.add_double("human.time_headway_s", CAVG_REF(double, human.time_headway_s), 0, 10, "IDM T");
  s.add_double("human.a_max_mps2", CAVG_REF(double, human.a_max_mps2), 0.01, 20, "IDM a");
  s.add_double("human.b_mps2", CAVG_REF(double, human.b_mps2), 0.01, 20, "IDM b");
  s.add_double("human.delta", CAVG_REF(double, human.delta), 0.1, 20, "IDM delta");
  s.add_double("human.s0_m", CAVG_REF(double, human.s0_m), 0, 50, "IDM s0");
  s.add_double("human.noise_std", CAVG_REF(double, human.noise_std), 0, 10,
               "IDM acceleration noise std (m/s^2)");
  s.add_enum<NoiseScaling>("human.noise_scaling", CAVG_REF(NoiseScaling, human.noise_scaling),
                           spellings().noise, "noise form");
  s.add_enum<HumanController>("human.controller", CAVG_REF(HumanController, human.controller),
                              spellings().controller, "who drives vehicles no policy drives");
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
                             spellings().car_follow, "SUMO carFollowModel");
}

/// The keys of env.*.
void add_env_keys(Schema& s) {
  s.add_int("env.horizon", CAVG_REF(int, env.horizon), 1, 1000000, "decision steps");
  s.add_int("env.warmup_steps", CAVG_REF(int, env.warmup_steps), 0, 1000000, "warm-up steps");
  s.add_double("env.sim_step_s", CAVG_REF(double, env.sim_step_s), 0.001, 10, "SUMO step");
  s.add_int("env.sims_per_step", CAVG_REF(int, env.sims_per_step), 1, 100, "");
  s.add_double("env.target_speed_mps", CAVG_REF(double, env.target_speed_mps), 0, 100,
               "v_T (> 0: the velocity adjacency and the speed reward divide by it)", true);
  s.add_double("env.action_min_mps2", CAVG_REF(double, env.action_min_mps2), -20, 0, "a_dec");
  s.add_double("env.action_max_mps2", CAVG_REF(double, env.action_max_mps2), 0, 20, "a_acc");
  s.add_enum<ActionMode>("env.action_mode", CAVG_REF(ActionMode, env.action_mode),
                         spellings().action, "what a CAV's action means");
  s.add_double("env.residual_v0_mps", CAVG_REF(double, env.residual_v0_mps), 0, 100,
               "idm_residual base IDM v0 (0 = human.v0_mps)");
  s.add_double("env.residual_time_headway_s", CAVG_REF(double, env.residual_time_headway_s), 0,
               100, "idm_residual base IDM T (0 = human.time_headway_s)");
  s.add_double("env.residual_a_max_mps2", CAVG_REF(double, env.residual_a_max_mps2), 0, 20,
               "idm_residual base IDM a (0 = human.a_max_mps2)");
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
  s.add_bool("env.reward_waiting_at_zero", CAVG_REF(bool, env.reward_waiting_at_zero),
             "open networks' reward: vehicles waiting to enter count at 0 m/s in v_bar");
  s.add_double("env.lookahead_m", CAVG_REF(double, env.lookahead_m), 1, 100000,
               "sumo scenario: leader/follower search along the route (m)");
}

/// The keys of graph.*.
void add_graph_keys(Schema& s) {
  s.add_double("graph.scan_scale_m", CAVG_REF(double, graph.scan_scale_m), 0, 10000, "SC");
  s.add_int("graph.max_neighbors", CAVG_REF(int, graph.max_neighbors), 0, 256, "m");
  s.add_enum<AdjacencyMode>("graph.adjacency", CAVG_REF(AdjacencyMode, graph.adjacency),
                            spellings().adjacency, "adjacency information");
  s.add_double("graph.length_scale_m", CAVG_REF(double, graph.length_scale_m), 1e-3, 10000,
               "sigma");
  s.add_double("graph.amplitude", CAVG_REF(double, graph.amplitude), 1e-6, 1e6, "A");
}

/// The keys of model.*.
void add_model_keys(Schema& s) {
  s.add_int("model.hidden", CAVG_REF(int, model.hidden), 1, 4096, "hidden width");
  s.add_int("model.heads", CAVG_REF(int, model.heads), 0, 64, "attention heads");
  s.add_int("model.head_dim", CAVG_REF(int, model.head_dim), 1, 1024, "width per head");
  s.add_double("model.init_log_std", CAVG_REF(double, model.init_log_std), -10, 2, "");
  s.add_custom({"nn.backend", "GEMM backend of the networks: eigen | xsmm (libxsmm builds)",
                [](Config& c, const YAML::Node& n, const std::string& w) {
                  const std::string v = scalar_as<std::string>(n, w, "nn.backend", "a string");
                  if (v == "eigen") {
                    c.nn.backend = NnBackend::kEigen;
                  } else if (v != "xsmm") {
                    throw ConfigError(w, "nn.backend",
                                      "unknown value '" + v + "' (allowed: eigen, xsmm)");
                  } else if (!xsmm_built()) {
                    throw ConfigError(w, "nn.backend",
                                      "xsmm: this cavg was built without libxsmm (install "
                                      "libxsmm-dev and reconfigure), use eigen");
                  } else {
                    c.nn.backend = NnBackend::kXsmm;
                  }
                },
                [](const Config& c) { return std::string(to_string(c.nn.backend)); }});
}

/// The keys of method.*.
void add_method_keys(Schema& s) {
  s.add_custom(registry_name_key(
      "method.name", "method (an entry of the method registry)",
      [](const std::string& v) { return find_method_config(v) != nullptr; }, method_config_names,
      [](Config& c) -> std::string& { return c.method.name; }));
}

/// The keys of train.*: the settings of every method, then the PPO section, then the off-policy one
/// (interleaved as the keys have always been ordered; every key stays train.<name>).
void add_train_keys(Schema& s) {
  s.add_int("train.episodes", CAVG_REF(int, train.episodes), 1, 10000000, "");
  s.add_int("train.episodes_per_update", CAVG_REF(int, train.episodes_per_update), 1, 100000,
            "");
  s.add_int("train.epochs", CAVG_REF(int, train.ppo.epochs), 1, 1000, "");
  s.add_int("train.minibatch", CAVG_REF(int, train.ppo.minibatch), 1, 10000000,
            "rows per minibatch when train.minibatches is 0");
  s.add_int("train.minibatches", CAVG_REF(int, train.ppo.minibatches), 0, 100000,
            "minibatches (Adam steps) per epoch; 0 = from train.minibatch");
  s.add_double("train.lr", CAVG_REF(double, train.lr), 0, 1, "");
  s.add_double("train.gamma", CAVG_REF(double, train.gamma), 0, 1, "");
  s.add_double("train.gae_lambda", CAVG_REF(double, train.ppo.gae_lambda), 0, 1, "");
  s.add_double("train.clip", CAVG_REF(double, train.ppo.clip), 0, 10, "");
  s.add_double("train.vf_coef", CAVG_REF(double, train.ppo.vf_coef), 0, 1000, "");
  s.add_double("train.ent_coef", CAVG_REF(double, train.ppo.ent_coef), 0, 1000, "");
  s.add_double("train.max_grad_norm", CAVG_REF(double, train.max_grad_norm), 0, 1e9,
               "0 = no clipping");
  s.add_bool("train.normalize_advantages", CAVG_REF(bool, train.ppo.normalize_advantages), "");
  s.add_double("train.reward_scale", CAVG_REF(double, train.reward_scale), 1e-9, 1e9,
               "learner reward = env reward * reward_scale");
  s.add_int("train.checkpoint_every", CAVG_REF(int, train.checkpoint_every), 1, 1000000, "");
  s.add_int("train.replay_size", CAVG_REF(int, train.off_policy.replay_size), 1, 100000000, "");
  s.add_int("train.batch_size", CAVG_REF(int, train.off_policy.batch_size), 1, 1000000, "");
  s.add_double("train.tau", CAVG_REF(double, train.off_policy.tau), 0, 1, "Polyak rate, (0, 1]",
               true);
  s.add_double("train.exploration_std", CAVG_REF(double, train.off_policy.exploration_std), 0,
               100, "");
  s.add_double("train.noise_anticorrelation", CAVG_REF(double, train.noise_anticorrelation), 0,
               0.999, "rho of the training-time action noise");
  s.add_bool("train.warm_start_uniform", CAVG_REF(bool, train.off_policy.warm_start_uniform),
             "off-policy warm start: uniform actions (else actor + noise)");
  s.add_int("train.warm_start_steps", CAVG_REF(int, train.off_policy.warm_start_steps), 0,
            100000000, "");
  s.add_int("train.update_every_steps", CAVG_REF(int, train.off_policy.update_every_steps), 1,
            1000000, "off-policy: env steps per gradient step");
}

/// The keys of eval.*.
void add_eval_keys(Schema& s) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  s.add_int("eval.episodes", CAVG_REF(int, eval.episodes), 1, 100000, "");
  s.add_double("eval.automation_on_s", CAVG_REF(double, eval.automation_on_s), 0, kInf, "");
  s.add_int("eval.spacetime_every", CAVG_REF(int, eval.spacetime_every), 0, 1000000,
            "0 = no space-time CSV");
}

/// The keys of sumo.*.
void add_sumo_keys(Schema& s) {
  s.add_string("sumo.netconvert", CAVG_REF(std::string, sumo.netconvert),
               "netconvert executable");
  s.add_string("sumo.network_dir", CAVG_REF(std::string, sumo.network_dir),
               "generated network dir; empty = <out>/network");
  s.add_double("sumo.netconvert_timeout_s", CAVG_REF(double, sumo.netconvert_timeout_s), 0,
               1e6, "netconvert is stopped (an error) after this long", true);
}

}  // namespace

/// Every key, in the order config.yaml lists them.
const Schema& schema() {
  static const Schema s = [] {
    Schema s;
    add_seed_and_scenario_keys(s);
    add_user_scenario_keys(s);
    add_traffic_keys(s);
    add_human_keys(s);
    add_env_keys(s);
    add_graph_keys(s);
    add_model_keys(s);
    add_method_keys(s);
    add_train_keys(s);
    add_eval_keys(s);
    add_sumo_keys(s);
    return s;
  }();
  return s;
}

}  // namespace cavg::config_detail
