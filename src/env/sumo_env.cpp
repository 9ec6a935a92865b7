// The episode driver of SumoMultiAgentEnv (construction, reset, step, one SUMO step) and the
// forwarding of the public interface to its Impl.
#include "cavg/env/sumo_env.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "cavg/common/error.hpp"
#include "cavg/sim/libsumo_session.hpp"
#include "env/initial_vehicles.hpp"
#include "env/sumo_env_impl.hpp"

namespace cavg::env {

// ---------------------------------------------------------------------------------------------
// construction

namespace {

void check_max_agents(const EnvSettings& s) {
  if (s.traffic.max_agents < 1) throw ConfigError(s.source, "traffic.max_agents", "must be >= 1");
}

}  // namespace

EnvSettings EnvSettings::from(const Config& cfg) {
  return {.env = cfg.env,
          .traffic = cfg.traffic,
          .graph = cfg.graph,
          .human = cfg.human,
          .cav_control = method_config(cfg).trains,
          .source = cfg.source};
}

SumoMultiAgentEnv::SumoMultiAgentEnv(const Config& cfg, const scenario::CompiledScenario& scenario) {
  auto session = std::make_unique<sim::LibsumoSession>();
  impl_ = std::make_unique<Impl>(EnvSettings::from(cfg), scenario, *session);
  impl_->owned_sim_ = std::move(session);
}

SumoMultiAgentEnv::SumoMultiAgentEnv(const Config& cfg, const scenario::CompiledScenario& scenario,
                                     sim::TrafficSim& sim)
    : impl_(std::make_unique<Impl>(EnvSettings::from(cfg), scenario, sim)) {}

SumoMultiAgentEnv::SumoMultiAgentEnv(const Config& cfg, const std::string& work_dir) {
  auto session = std::make_unique<sim::LibsumoSession>();
  const EnvSettings settings = EnvSettings::from(cfg);
  check_max_agents(settings);
  auto scenario = std::make_unique<const scenario::CompiledScenario>(cfg, work_dir);
  impl_ = std::make_unique<Impl>(settings, *scenario, *session);
  impl_->owned_sim_ = std::move(session);
  impl_->owned_scenario_ = std::move(scenario);
}

SumoMultiAgentEnv::SumoMultiAgentEnv(const Config& cfg, const std::string& work_dir,
                                     sim::TrafficSim& sim) {
  const EnvSettings settings = EnvSettings::from(cfg);
  check_max_agents(settings);
  auto scenario = std::make_unique<const scenario::CompiledScenario>(cfg, work_dir);
  impl_ = std::make_unique<Impl>(settings, *scenario, sim);
  impl_->owned_scenario_ = std::move(scenario);
}

SumoMultiAgentEnv::~SumoMultiAgentEnv() = default;

SumoMultiAgentEnv::Impl::Impl(const EnvSettings& cfg, const scenario::CompiledScenario& scenario,
                              sim::TrafficSim& sim)
    : cfg_(cfg),
      scenario_(&scenario),
      facts_(&scenario.facts()),
      net_(&scenario.network()),
      sim_(&sim),
      graph_(cfg.traffic.max_agents) {
  check_max_agents(cfg);
  dims_.max_agents = cfg.traffic.max_agents;
  dims_.obs_dim = cfg.env.cav_relative_features ? 10 : 6;
  dims_.max_neighbors = cfg.graph.max_neighbors;
  dims_.action_min = static_cast<float>(cfg.env.action_min_mps2);
  dims_.action_max = static_cast<float>(cfg.env.action_max_mps2);
  dims_.horizon = cfg.env.horizon;
  dt_s_ = cfg.env.sim_step_s;
  v_max_ = facts_->speed_limit_mps;
  idm_ = sim::IdmParams::from(cfg.human);
  residual_idm_ = idm_;
  if (cfg.env.residual_v0_mps > 0.0) residual_idm_.v0_mps = cfg.env.residual_v0_mps;
  if (cfg.env.residual_time_headway_s > 0.0)
    residual_idm_.time_headway_s = cfg.env.residual_time_headway_s;
  if (cfg.env.residual_a_max_mps2 > 0.0) residual_idm_.a_max_mps2 = cfg.env.residual_a_max_mps2;
  graph_params_ = GraphParams::from(cfg.graph, cfg.env.target_speed_mps);
  reward_params_ = RewardParams::from(cfg.env, *facts_);
  sumo_humans_ = cfg.human.controller == HumanController::kSumo;
  idm_residual_ = cfg.env.action_mode == ActionMode::kIdmResidual;
  cav_control_ = cfg.cav_control;
  allocate_buffers();

  const double a_abs_max = std::max(std::abs(cfg.env.action_min_mps2),
                                    std::abs(cfg.env.action_max_mps2));
  collision_penalty_ = cfg.env.collision_penalty < 0.0
                           ? default_collision_penalty(reward_params_, cfg.env.horizon,
                                                       facts_->max_speed_mps, a_abs_max)
                           : -cfg.env.collision_penalty;
}

void SumoMultiAgentEnv::Impl::allocate_buffers() {
  const int a = dims_.max_agents, k = dims_.neighbor_slots();
  out_.obs = RowMatXf::Zero(a, dims_.obs_dim);
  out_.central_obs = RowMatXf::Zero(1, dims_.central_obs_dim());
  out_.alive = Eigen::VectorXf::Zero(a);
  out_.nbr_idx = RowMatXi::Constant(a, k, -1);
  out_.nbr_w = RowMatXf::Zero(a, k);
  slot_x_ = Eigen::VectorXd::Zero(a);
  slot_y_ = Eigen::VectorXd::Zero(a);
  slot_v_ = Eigen::VectorXd::Zero(a);
  slot_rec_.assign(a, -1);
  slot_free_from_.assign(a, 0);
  slot_uid_.assign(a, -1);
  slot_left_.assign(a, 0);
  out_.terminated = Eigen::VectorXf::Zero(a);
  out_.agent_uid = Eigen::VectorXi::Constant(a, -1);

  capacity_ = facts_->capacity;
  ids_.assign(capacity_, std::string());
  lane_buf_.assign(capacity_, std::string());
  for (auto& s : ids_) s.reserve(48);
  for (auto& s : lane_buf_) s.reserve(48);
  vehs_.assign(capacity_, Veh{});
  free_.reserve(capacity_);
  active_.reserve(capacity_);
  order_.reserve(capacity_);
  index_ = IdIndex(capacity_);
  departed_buf_.reserve(64);
  arrived_buf_.reserve(64);
  str_buf_.reserve(64);
  type_buf_.reserve(64);
  records_.assign(capacity_, VehicleRecord{});
  for (auto& r : records_) {
    r.id.reserve(48);
    r.edge.reserve(48);
  }
}

SumoMultiAgentEnv::Impl::~Impl() {
  if (owned_sim_) {
    try {
      owned_sim_->close();
    } catch (...) {
    }
  }
}

// ---------------------------------------------------------------------------------------------
// the public interface

const EnvDims& SumoMultiAgentEnv::dims() const { return impl_->dims_; }
const EnvOutput& SumoMultiAgentEnv::reset(std::uint64_t seed) {
  impl_->reset(seed);
  return impl_->out_;
}
const EnvOutput& SumoMultiAgentEnv::step(const Eigen::Ref<const Eigen::VectorXf>& actions) {
  impl_->step(actions);
  return impl_->out_;
}
const EnvOutput& SumoMultiAgentEnv::output() const { return impl_->out_; }
const std::vector<VehicleRecord>& SumoMultiAgentEnv::vehicles() const { return impl_->vehicles(); }
int SumoMultiAgentEnv::vehicle_count() const { return static_cast<int>(impl_->active_.size()); }
void SumoMultiAgentEnv::set_cav_control(bool enabled) { impl_->cav_control_ = enabled; }
bool SumoMultiAgentEnv::cav_control() const { return impl_->cav_control_; }
void SumoMultiAgentEnv::set_sim_timing(bool enabled) { impl_->sim_->set_timing(enabled); }
double SumoMultiAgentEnv::sim_busy_s() const { return impl_->sim_->busy_s(); }
double SumoMultiAgentEnv::network_length_m() const { return impl_->net_->layout.total_length_m; }
double SumoMultiAgentEnv::ring_length_m() const { return impl_->net_->ring_length_m; }
int SumoMultiAgentEnv::sumo_seed() const { return impl_->sumo_seed_; }
const std::vector<std::string>& SumoMultiAgentEnv::sumo_args() const { return impl_->sim_->args(); }
const std::string& SumoMultiAgentEnv::sumo_version() const { return impl_->sim_->version(); }
double SumoMultiAgentEnv::collision_penalty() const { return impl_->collision_penalty_; }
double SumoMultiAgentEnv::speed_limit_mps() const { return impl_->v_max_; }
long SumoMultiAgentEnv::arrived_total() const { return impl_->arrived_total_; }

// ---------------------------------------------------------------------------------------------
// episode

// The simulator's arguments of the current episode.
// A user's network keeps the teleports of its .sumocfg (SUMO's default: after 300 s of waiting).
std::vector<std::string> SumoMultiAgentEnv::Impl::start_args() const {
  std::vector<std::string> args = {"sumo", "-c", net_->files.sumocfg, "--step-length", sumo_number(dt_s_),
                                   "--seed", std::to_string(sumo_seed_)};
  if (!facts_->teleports) args.insert(args.end(), {"--time-to-teleport", "-1"});
  // The benchmarks check junctions and keep colliding vehicles in place (a collision ends the
  // episode); a user's network keeps SUMO's own collision handling.
  if (facts_->collisions_end_episode)
    args.insert(args.end(), {"--collision.check-junctions", "true", "--collision.action", "warn",
                             "--collision.mingap-factor", "0"});
  args.insert(args.end(), {"--no-step-log", "true", "--no-warnings", "true"});
  return args;
}

void SumoMultiAgentEnv::Impl::reset(std::uint64_t seed) {
  sumo_seed_ = static_cast<int>(sim::stream_seed(seed, sim::EpisodeStream::kSumo) % 2147483648ULL);
  noise_rng_.seed(sim::stream_seed(seed, sim::EpisodeStream::kNoise));
  episode_seed_ = seed;
  teleport_depart_s_.clear();
  normal_.reset();
  if (facts_->ring_length_range) {
    std::mt19937_64 len_rng(sim::stream_seed(seed, sim::EpisodeStream::kRingLength));
    const long lo = facts_->ring_length_min_m, hi = facts_->ring_length_max_m;
    std::uniform_int_distribution<long> dist(lo, std::max(lo, hi));
    net_ = &scenario_->ring_network(dist(len_rng));
  }

  sim_->start(start_args());

  clear_vehicles();
  controlling_ = false;
  collided_ = false;
  arrived_step_ = 0;
  collisions_step_ = 0;
  out_.step = 0;
  out_.reward = 0.0f;
  out_.done = false;
  out_.collided = false;

  const scenario::ScenarioSpec& spec = net_->spec;
  if (spec.closed) insert_initial_vehicles(*sim_, spec);
  // Insertion step: vehicles added "now" enter at the end of it without moving.
  sim_->step();
  if (sim_->colliding_number() > 0 && facts_->collisions_end_episode) collided_ = true;
  register_departed();
  read_state();
  if (spec.closed && active_.size() != spec.vehicles.size()) {
    throw RuntimeError("scenario '" + spec.name + "': only " + std::to_string(active_.size()) +
                       " of " + std::to_string(spec.vehicles.size()) +
                       " initial vehicles could be inserted");
  }
  for (int k = 0; k < cfg_.env.warmup_steps && !collided_; ++k) sim_step(nullptr);
  controlling_ = true;
  assign_new_slots();
  arrived_step_ = 0;
  arrived_travel_s_ = 0.0;
  teleports_step_ = 0;
  collisions_step_ = 0;
  write_output();
  out_.reward = 0.0f;
  out_.done = collided_;
  out_.collided = collided_;
}

void SumoMultiAgentEnv::Impl::step(const Eigen::Ref<const Eigen::VectorXf>& actions) {
  if (out_.done) throw RuntimeError("SumoMultiAgentEnv::step called after the episode ended");
  if (actions.size() != dims_.max_agents)
    throw RuntimeError("SumoMultiAgentEnv::step: actions must have max_agents entries");
  arrived_step_ = 0;
  arrived_travel_s_ = 0.0;
  teleports_step_ = 0;
  collisions_step_ = 0;
  for (int k = 0; k < cfg_.env.sims_per_step && !collided_; ++k) sim_step(&actions);
  ++out_.step;
  write_output();
  out_.done = collided_ || out_.step >= dims_.horizon;
  out_.collided = collided_;
  if (collided_) out_.reward += static_cast<float>(collision_penalty_);
}

void SumoMultiAgentEnv::Impl::command_speed(int r, double a_mps2) {
  Veh& h = vehs_[r];
  // setSpeed is persistent: a command equal to the one in force is not sent again.
  const double v_next = sim::next_speed(h.v, a_mps2, dt_s_);
  if (!h.speed_held || v_next != h.speed_cmd) {
    sim_->set_speed(ids_[r], v_next);
    h.speed_held = true;
    h.speed_cmd = v_next;
  }
  h.a_cmd = a_mps2;
  h.commanded = true;
}

void SumoMultiAgentEnv::Impl::sim_step(const Eigen::Ref<const Eigen::VectorXf>* actions) {
  const bool policy = actions != nullptr && controlling_ && cav_control_;
  const double noise_std = sim::idm_noise_std(idm_, dt_s_);
  for (const int r : active_) {
    Veh& h = vehs_[r];
    h.commanded = false;
    h.sumo_driven = false;
    const bool policy_driven = policy && h.slot >= 0;
    const int mode = policy_driven ? facts_->cav_speed_mode : facts_->human_speed_mode;
    if (mode != h.speed_mode) {
      sim_->set_speed_mode(ids_[r], mode);
      h.speed_mode = mode;
    }
    const bool internal = net_->lanes[h.lane_ref].internal;
    if (internal || (sumo_humans_ && !policy_driven)) {
      // Inside a junction SUMO drives (as in Flow), and everywhere it drives the vehicles of
      // human.controller sumo: release any speed hold.
      if (h.speed_held) {
        sim_->set_speed(ids_[r], -1.0);
        h.speed_held = false;
      }
      h.sumo_driven = !internal;
      continue;
    }
    double a;
    const bool has_leader = h.leader >= 0;
    const double a_idm =
        policy_driven && !idm_residual_
            ? 0.0
            : sim::idm_accel(policy_driven ? residual_idm_ : idm_, h.v,
                             has_leader ? vehs_[h.leader].v : 0.0, h.gap, has_leader);
    if (policy_driven) {
      a = std::clamp(static_cast<double>((*actions)[h.slot]) + a_idm, cfg_.env.action_min_mps2,
                     cfg_.env.action_max_mps2);
    } else {
      a = a_idm;
      if (noise_std > 0.0) a += noise_std * normal_(noise_rng_);
    }
    command_speed(r, a);
  }
  sim_->step();
  const int colliding = sim_->colliding_number();
  if (colliding > 0) {
    if (facts_->collisions_end_episode) collided_ = true;
    collisions_step_ += (colliding + 1) / 2;
  }
  if (!facts_->closed) {
    remove_arrived();
    register_departed();
    if (facts_->teleports) handle_teleports();
  }
  read_state();
  if (controlling_) assign_new_slots();
}

}  // namespace cavg::env
