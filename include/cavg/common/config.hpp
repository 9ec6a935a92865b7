// Typed run configuration. YAML (and `--set key=value` overrides) is parsed once into these structs
// by load_config(); every key is described in one schema table in config.cpp, so unknown keys, wrong
// types and out-of-range values are all reported with the file and the dotted key. Defaults that
// depend on the scenario (horizon, warm-up, action bounds, vehicle counts) are filled in by
// load_config() after parsing unless the key was given.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace cavg {

enum class AdjacencyMode { kBoth, kPosition, kVelocity };
enum class NoiseScaling { kPerStep, kSqrtDt };
/// Who drives a vehicle that no policy controls: the project's Flow IDM (computed each step and
/// commanded through setSpeed) or SUMO's own car-following model of its vType (Flow's
/// SimCarFollowingController).
enum class HumanController { kIdm, kSumo };
enum class CarFollowModel { kIdm, kKrauss };
/// What a CAV's action means: the acceleration itself (the paper), or a correction added to the
/// acceleration the (noise-free) human IDM would choose in its place, so that the untrained policy
/// follows its leader instead of holding whatever speed it has, zero included.
enum class ActionMode { kAccel, kIdmResidual };
/// The GEMM backend of the networks' matrix products (nn.backend; nn/backend.hpp).
enum class NnBackend { kEigen, kXsmm };

const char* to_string(AdjacencyMode v);
const char* to_string(NoiseScaling v);
const char* to_string(HumanController v);
const char* to_string(CarFollowModel v);
const char* to_string(ActionMode v);
const char* to_string(NnBackend v);
/// True when this build has the libxsmm backend (nn.backend: xsmm).
bool xsmm_built();
/// nn.backend's default: xsmm in builds with libxsmm (measured faster on the ring and as fast on
/// the merge, the ring's 10-seed claim unchanged: docs/performance.md), else eigen.
NnBackend default_nn_backend();

struct RingConfig {
  double length_min_m = 230.0;  ///< ring length L; equal to length_max_m for a fixed ring
  double length_max_m = 230.0;  ///< a two-element list [min, max] draws an integer L per reset
  int lanes = 1;
  double speed_limit_mps = 30.0;
  bool length_is_range() const { return length_max_m > length_min_m; }
};

struct FigureEightConfig {
  double radius_m = 30.0;
  int lanes = 1;
  double speed_limit_mps = 30.0;
};

struct MergeConfig {
  double inflow_vph = 2000.0;        ///< total highway inflow (humans + CAVs)
  double ramp_inflow_vph = 100.0;    ///< ramp inflow, humans only
  double inflow_length_m = 100.0;    ///< inflow_highway edge
  double premerge_length_m = 500.0;  ///< "left" edge
  double postmerge_length_m = 100.0; ///< "center" edge
  double ramp_inflow_length_m = 100.0;  ///< inflow_merge edge
  double merge_length_m = 100.0;     ///< "bottom" edge
  int highway_lanes = 1;
  int merge_lanes = 1;
  double speed_limit_mps = 30.0;
  double highway_depart_speed_mps = 10.0;
  double ramp_depart_speed_mps = 7.5;
};

/// A user's own SUMO scenario (scenarios.md section 9): a .sumocfg, or a net with route files.
/// Relative paths are relative to the config file (resolved by load_config()).
struct SumoScenarioConfig {
  std::string config;                   ///< a .sumocfg; "" = net + routes
  std::string net;                      ///< a .net.xml (when config is "")
  std::vector<std::string> routes;      ///< route files (when config is "")
  std::vector<std::string> additional;  ///< additional files (e.g. traffic-light programs)
  double v_max_mps = 0.0;  ///< v_max of the observations; 0 = the network's highest lane speed
  bool merge_reward = false;  ///< the merge's reward form (headway term), else the ring's
};

struct ScenarioConfig {
  /// An entry of the scenario registry: ring, figure_eight, merge, sumo (see
  /// scenario_config_names()).
  std::string name = "ring";
  RingConfig ring;
  FigureEightConfig figure_eight;
  MergeConfig merge;
  SumoScenarioConfig sumo;
};

struct TrafficConfig {
  int vehicles = 22;          ///< vehicle count on closed networks (ring, figure eight)
  double penetration = 0.18;  ///< CAV share
  int max_agents = 22;        ///< agent slots (merge: CAVs beyond this drive as humans)
  double cav_min_gap_m = 1.0; ///< SUMO minGap of CAVs at least this (safe-speed buffer)
  int cav_speed_mode = 1;     ///< SUMO speed mode of a CAV while its policy drives it
  /// sumo scenario: vTypes whose vehicles become CAVs with probability penetration (a draw per
  /// vehicle seeded by the episode seed and the vehicle id).
  std::vector<std::string> cav_vtypes;
};

/// The SUMO vType of the humans (scenarios.md section 7), kept apart from the IDM's parameters:
/// SUMO applies it inside junctions, in its safe-speed filter, and everywhere when
/// human.controller is sumo. CAVs share it except minGap >= traffic.cav_min_gap_m and speedDev 0.
struct HumanVTypeConfig {
  double accel_mps2 = 1.0;
  double decel_mps2 = 1.5;
  double min_gap_m = 0.0;
  double tau_s = 1.0;
  double speed_dev = 0.0;  ///< deviation of SUMO's speedFactor
  double sigma = 0.5;      ///< Krauss driver imperfection (unused by SUMO's IDM)
  CarFollowModel car_follow_model = CarFollowModel::kIdm;
};

struct HumanConfig {
  double v0_mps = 30.0;
  double time_headway_s = 1.0;  ///< T
  double a_max_mps2 = 1.0;
  double b_mps2 = 1.5;
  double delta = 4.0;
  double s0_m = 2.0;
  double noise_std = 0.2;  ///< m/s^2
  NoiseScaling noise_scaling = NoiseScaling::kPerStep;
  HumanController controller = HumanController::kIdm;
  int speed_mode = 1;  ///< SUMO speed mode of every vehicle no policy drives
  HumanVTypeConfig vtype;
};

struct EnvConfig {
  int horizon = 3000;       ///< decision steps after warm-up
  int warmup_steps = 750;   ///< steps with every vehicle human before control starts
  double sim_step_s = 0.1;
  int sims_per_step = 1;
  double target_speed_mps = 30.0 / 3.6;  ///< v_T
  double action_min_mps2 = -1.0;
  double action_max_mps2 = 1.0;
  /// accel: a = clip(action); idm_residual: a = clip(a_IDM + action), both to the action bounds.
  ActionMode action_mode = ActionMode::kAccel;
  /// The car-following base of idm_residual: the human IDM with these values replaced when they
  /// are > 0 (0: the human's v0, T and a).
  double residual_v0_mps = 0.0;
  double residual_time_headway_s = 0.0;
  double residual_a_max_mps2 = 0.0;
  double w_v = 2.0;
  double w_a = 4.0;
  double w_h = 0.1;
  double accel_threshold_mps2 = 0.0;  ///< a_hat
  double t_min_s = 1.0;
  double collision_penalty = -1.0;  ///< < 0: derived so a crash is worse than any full episode
  bool cav_relative_features = false;  ///< add leading/following CAV relative features
  /// Merge reward: v_bar counts the vehicles waiting to enter at 0 m/s (speed_with_waiting_mps),
  /// so that holding traffic outside is not rewarded. Off: the paper's v_bar.
  bool reward_waiting_at_zero = false;
  /// sumo scenario: leader and follower search distance along the route (m); gaps are divided
  /// by it.
  double lookahead_m = 200.0;
};

struct GraphConfig {
  double scan_scale_m = 40.0;  ///< SC: Euclidean radius of the neighbour set
  int max_neighbors = 6;       ///< m: neighbours besides self
  AdjacencyMode adjacency = AdjacencyMode::kBoth;
  double length_scale_m = 4.0;  ///< sigma of the position kernel
  double amplitude = 1.0;       ///< A
};

struct ModelConfig {
  int hidden = 64;
  int heads = 8;  ///< 0 = no attention
  int head_dim = 8;
  double init_log_std = -0.5;
};

struct NnConfig {
  NnBackend backend = default_nn_backend();  ///< xsmm only in builds with libxsmm
};

struct MethodConfig {
  /// An entry of the method registry: idm, ppo, ddpg, mappo, maddpg, marl_cavg (see
  /// method_config_names()).
  std::string name = "marl_cavg";
};

/// The PPO family's update settings (ppo, mappo, marl_cavg). YAML keys stay flat: train.epochs,
/// train.clip, ...
struct PpoConfig {
  int epochs = 4;
  int minibatch = 4096;         ///< samples (time x agent) per minibatch, used when minibatches = 0
  /// Minibatches per epoch, whatever the method and agent count: every PPO-family update makes
  /// epochs * minibatches Adam steps (method.md "Optimisation budget"). 0 = from train.minibatch.
  int minibatches = 32;
  double gae_lambda = 0.95;
  double clip = 0.2;
  double vf_coef = 0.5;
  double ent_coef = 0.0;
  bool normalize_advantages = true;
};

/// The off-policy methods' settings (ddpg, maddpg). YAML keys stay flat: train.replay_size, ...
struct OffPolicyConfig {
  int replay_size = 200000;
  int batch_size = 256;
  double tau = 0.005;
  double exploration_std = 0.2;
  /// Warm start: actions uniform over the bounds (true), or the untrained actor plus the
  /// exploration noise (false).
  bool warm_start_uniform = false;
  int warm_start_steps = 1000;
  int update_every_steps = 4;  ///< one gradient step every N env steps
};

/// The training settings: those every method uses, then one section per method family. Every key
/// is train.<name> in YAML, whatever its section.
struct TrainConfig {
  int episodes = 100;           ///< total training episodes
  int episodes_per_update = 1;  ///< rollout length in episodes
  double lr = 3e-4;
  double gamma = 0.99;
  double max_grad_norm = 0.5;  ///< global gradient clipping of every network (0 = none)
  double reward_scale = 0.01;  ///< the learner sees reward * reward_scale (metrics are unscaled)
  int checkpoint_every = 5;  ///< updates
  /// Anti-correlation rho of the training-time action noise, every method (method.md
  /// "Exploration in traffic"): the unit noise of step t is (e_t - rho e_(t-1)) / sqrt(1 + rho^2)
  /// with e i.i.d. N(0, 1), so each step's noise keeps its variance while its sum over steps,
  /// the speed a CAV drifts by, shrinks by (1 - rho) / sqrt(1 + rho^2). 0 = independent noise.
  double noise_anticorrelation = 0.0;
  PpoConfig ppo;
  OffPolicyConfig off_policy;
};

struct EvalConfig {
  int episodes = 3;
  double automation_on_s = 0.0;  ///< CAV control switches on at this time after warm-up
  int spacetime_every = 1;       ///< write every N-th step to spacetime.csv
};

struct SumoConfig {
  std::string netconvert = "netconvert";  ///< netconvert executable (name on PATH or path)
  std::string network_dir = "";           ///< where generated networks go; "" = <out>/network
  double netconvert_timeout_s = 120.0;    ///< netconvert is killed after this long (an error)
};

struct Config {
  std::uint64_t seed = 1;
  ScenarioConfig scenario;
  TrafficConfig traffic;
  HumanConfig human;
  EnvConfig env;
  GraphConfig graph;
  ModelConfig model;
  NnConfig nn;
  MethodConfig method;
  TrainConfig train;
  EvalConfig eval;
  SumoConfig sumo;

  std::string source;  ///< where it came from (file name) for error messages
};

/// The config half of an entry of the scenario registry (the scenario layer's ScenarioEntry holds
/// the rest: its builder and its facts). Config parsing finds the scenario here by name.
struct ScenarioConfigEntry {
  std::string name;
  bool open = false;  ///< vehicles enter and leave (the open-network metrics and report columns)
  /// Defaults of the keys the config did not give (`given`: the keys it set).
  std::function<void(Config&, const std::set<std::string>& given)> defaults;
  /// Cross-key checks after the defaults (ConfigError naming the file and the key).
  std::function<void(const Config&)> validate;
  /// The checks only training needs: the scenario holds at least one possible agent.
  std::function<void(const Config&)> training_check;
  /// Keys config.yaml lists only for this scenario (so that a run of another scenario keeps its
  /// config.yaml and config hash): this scenario's own keys.
  std::vector<std::string> own_keys;
};

/// Adds `entry` to the scenarios config parsing knows (an entry of the same name is replaced).
/// The built-in entries (ring, figure_eight, merge, sumo) are always there.
void register_scenario_config(ScenarioConfigEntry entry);
/// The entry named `name`, or nullptr.
const ScenarioConfigEntry* find_scenario_config(const std::string& name);
/// The names of every registered scenario, built-ins first, in registration order.
std::vector<std::string> scenario_config_names();

/// Which section of train.* a method reads and which algorithm of the rl layer trains it.
enum class MethodFamily { kFixed, kOnPolicy, kOffPolicy };
/// "fixed", "on_policy", "off_policy".
const char* to_string(MethodFamily v);

/// The config half of an entry of the method registry (the rl layer's MethodEntry holds the rest:
/// its policy and algorithm factories). Config parsing finds the method here by name.
struct MethodConfigEntry {
  std::string name;
  MethodFamily family = MethodFamily::kFixed;
  /// A policy is trained (false: a fixed controller, idm, which `cavg simulate` runs).
  bool trains = false;
  /// The section of TrainConfig it reads ("train.ppo", "train.off_policy"; "" for none).
  std::string section;
  /// Defaults of the keys the config did not give (`given`: the keys it set); may be empty.
  std::function<void(Config&, const std::set<std::string>& given)> defaults;
};

/// Adds `entry` to the methods config parsing knows (an entry of the same name is replaced).
/// The built-in entries (idm, ppo, ddpg, mappo, maddpg, marl_cavg) are always there.
void register_method_config(MethodConfigEntry entry);
/// The entry named `name`, or nullptr.
const MethodConfigEntry* find_method_config(const std::string& name);
/// The entry of cfg.method.name (a parsed config always names a registered method); ConfigError
/// naming method.name otherwise.
const MethodConfigEntry& method_config(const Config& cfg);
/// The names of every registered method, built-ins first, in registration order.
std::vector<std::string> method_config_names();
/// False when `name` is a registered method that trains no policy (idm); true otherwise, also
/// for a name this build does not know (a run of a method registered elsewhere).
bool method_trains(const std::string& name);

/// Largest config file load_config() reads (bytes).
constexpr std::size_t kMaxConfigBytes = 1 << 20;

/// The text of config file `path`. InputError naming the file when it is missing, unreadable, a
/// directory or anything but a regular file (a FIFO, a device such as /dev/zero), or larger than
/// kMaxConfigBytes.
std::string read_config_text(const std::string& path);

/// Loads `path` (YAML), applies `overrides` ("dotted.key=value", value parsed as YAML), validates
/// every key (unknown -> ConfigError naming the key; wrong type; out of range), then fills the
/// scenario-dependent defaults of keys that were not given. Missing or unreadable file ->
/// InputError (see read_config_text()). A key given twice in one mapping, a key that is not a
/// plain scalar, a second YAML document and binary data are ConfigErrors naming the file (and
/// line).
Config load_config(const std::string& path, const std::vector<std::string>& overrides = {});
/// A run's stored config.yaml, as load_config; a file written before nn.backend existed gets
/// eigen, the backend that run had (the only one then), unless `overrides` set it.
Config load_run_config(const std::string& path, const std::vector<std::string>& overrides = {});

/// As load_config() but from YAML text (`source` names it in errors).
Config parse_config(const std::string& yaml_text, const std::string& source,
                    const std::vector<std::string>& overrides = {});

/// The checks only training needs (ConfigError naming the file and the key): the scenario must
/// hold at least one CAV, i.e. one agent (ring, figure eight: round(penetration x vehicles) >= 1;
/// merge: penetration > 0 and inflow_vph > 0).
void validate_for_training(const Config& cfg);

/// The resolved config as YAML, every key present, in schema order. Parsing it gives back an equal
/// Config.
std::string to_yaml(const Config& cfg);

/// Stable 64-bit FNV-1a hash of to_yaml(cfg), as 16 hex digits.
std::string config_hash(const Config& cfg);

/// One key whose value differs between two configs (values as resolved YAML flow text).
struct ConfigChange {
  std::string key, before, after;
};
/// The keys whose values differ between `before` and `after`, in schema order.
std::vector<ConfigChange> config_diff(const Config& before, const Config& after);

/// Every dotted key of the schema (for --help and tests).
/// The resolved text of `value` for `key` ("8.00" -> "8.0"), parsed and range-checked as a
/// --set override would be: two values with the same text configure the same run. ConfigError
/// (source "--set") for an unknown key or a bad value.
std::string canonical_value(const std::string& key, const std::string& value);

/// Splits "key=value" overrides by key, keeping each key once with its last value, at the place
/// of its first appearance: the same config as the list itself (a later override wins).
std::vector<std::string> merge_overrides(const std::vector<std::string>& overrides);

/// `key` is a key of the schema.
bool is_config_key(const std::string& key);

std::vector<std::string> config_keys();

}  // namespace cavg
