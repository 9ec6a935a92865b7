#include "cavg/env/sumo_env.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>

#include "cavg/common/error.hpp"
#include "cavg/sim/libsumo_session.hpp"

namespace cavg::env {

// ---------------------------------------------------------------------------------------------
// construction

namespace {

double speed_limit_of(const Config& cfg) {
  switch (cfg.scenario.name) {
    case ScenarioName::kRing:
      return cfg.scenario.ring.speed_limit_mps;
    case ScenarioName::kFigureEight:
      return cfg.scenario.figure_eight.speed_limit_mps;
    case ScenarioName::kMerge:
    default:
      return cfg.scenario.merge.speed_limit_mps;
  }
}

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6f", v);
  return buf;
}


}  // namespace

SumoMultiAgentEnv::SumoMultiAgentEnv(const Config& cfg, const std::string& work_dir)
    : graph_(cfg.traffic.max_agents) {
  owned_sim_ = std::make_unique<sim::LibsumoSession>();
  sim_ = owned_sim_.get();
  init(cfg, work_dir);
}

SumoMultiAgentEnv::SumoMultiAgentEnv(const Config& cfg, const std::string& work_dir,
                                     sim::TrafficSim& sim)
    : graph_(cfg.traffic.max_agents) {
  sim_ = &sim;
  init(cfg, work_dir);
}

SumoMultiAgentEnv::~SumoMultiAgentEnv() {
  if (owned_sim_) {
    try {
      owned_sim_->close();
    } catch (...) {
    }
  }
}

const std::vector<std::string>& SumoMultiAgentEnv::sumo_args() const { return sim_->args(); }
const std::string& SumoMultiAgentEnv::sumo_version() const { return sim_->version(); }

void SumoMultiAgentEnv::init(const Config& cfg, const std::string& work_dir) {
  cfg_ = cfg;
  work_dir_ = work_dir;
  if (cfg.traffic.max_agents < 1) throw ConfigError(cfg.source, "traffic.max_agents", "must be >= 1");
  dims_.max_agents = cfg.traffic.max_agents;
  dims_.obs_dim = cfg.env.cav_relative_features ? 10 : 6;
  dims_.max_neighbors = cfg.graph.max_neighbors;
  dims_.action_min = static_cast<float>(cfg.env.action_min_mps2);
  dims_.action_max = static_cast<float>(cfg.env.action_max_mps2);
  dims_.horizon = cfg.env.horizon;
  dt_s_ = cfg.env.sim_step_s;
  v_max_ = speed_limit_of(cfg);
  idm_ = sim::IdmParams::from(cfg.human);
  residual_idm_ = idm_;
  if (cfg.env.residual_v0_mps > 0.0) residual_idm_.v0_mps = cfg.env.residual_v0_mps;
  if (cfg.env.residual_time_headway_s > 0.0)
    residual_idm_.time_headway_s = cfg.env.residual_time_headway_s;
  graph_params_ = GraphParams::from(cfg.graph, cfg.env.target_speed_mps);
  reward_params_ = RewardParams::from(cfg);
  human_speed_mode_ = cfg.human.speed_mode;
  cav_speed_mode_ = cfg.traffic.cav_speed_mode;
  sumo_humans_ = cfg.human.controller == HumanController::kSumo;
  idm_residual_ = cfg.env.action_mode == ActionMode::kIdmResidual;
  multi_lane_ = (cfg.scenario.name == ScenarioName::kRing && cfg.scenario.ring.lanes > 1) ||
                (cfg.scenario.name == ScenarioName::kFigureEight &&
                 cfg.scenario.figure_eight.lanes > 1) ||
                (cfg.scenario.name == ScenarioName::kMerge &&
                 (cfg.scenario.merge.highway_lanes > 1 || cfg.scenario.merge.merge_lanes > 1));
  cav_control_ = cfg.method.name != MethodName::kIdm;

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

  capacity_ = cfg.scenario.name == ScenarioName::kMerge ? 1024 : std::max(cfg.traffic.vehicles, 1);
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

  // The network of a fixed-length scenario is built once here; a ring length range is built per
  // drawn length at reset (cached).
  const bool range =
      cfg.scenario.name == ScenarioName::kRing && cfg.scenario.ring.length_is_range();
  prepare_network(range ? cfg.scenario.ring.length_max_m : cfg.scenario.ring.length_min_m);

  double v_cap = v_max_;
  for (const auto& t : spec_.vtypes) v_cap = std::max(v_cap, t.max_speed_mps);
  const double a_abs_max = std::max(std::abs(cfg.env.action_min_mps2),
                                    std::abs(cfg.env.action_max_mps2));
  collision_penalty_ =
      cfg.env.collision_penalty < 0.0
          ? default_collision_penalty(reward_params_, cfg.env.horizon, v_cap, a_abs_max)
          : -cfg.env.collision_penalty;
}

void SumoMultiAgentEnv::prepare_network(double ring_length_m) {
  const bool ring = cfg_.scenario.name == ScenarioName::kRing;
  const long key = ring ? std::lround(ring_length_m) : 0;
  auto it = nets_.find(key);
  if (it == nets_.end()) {
    CachedNet net;
    net.spec = ring ? scenario::build_ring(cfg_, static_cast<double>(key))
                    : scenario::build_scenario(cfg_);
    const std::string dir =
        (std::filesystem::path(work_dir_) /
         (ring ? net.spec.name + "_L" + std::to_string(key) : net.spec.name))
            .string();
    std::filesystem::create_directories(dir);
    scenario::WriteOptions wo;
    wo.net_dir = dir;
    wo.netconvert = cfg_.sumo.netconvert;
    wo.netconvert_timeout_s = cfg_.sumo.netconvert_timeout_s;
    wo.config_source = cfg_.source;
    net.files = scenario::write_scenario(net.spec, wo);
    net.layout = scenario::read_layout(net.files.net_xml, net.spec);
    it = nets_.emplace(key, std::move(net)).first;
  }
  if (net_ == &it->second) return;
  net_ = &it->second;
  ring_length_m_ = ring ? static_cast<double>(key) : 0.0;
  spec_ = net_->spec;
  layout_ = net_->layout;
  build_tables();
  ordered_loop_ = tiles_the_lap();
  type_length_m_.clear();
  for (const auto& t : spec_.vtypes) type_length_m_[t.id] = t.length_m;
  if (spec_.closed && static_cast<int>(spec_.vehicles.size()) > capacity_)
    throw RuntimeError("scenario has more initial vehicles than traffic.vehicles");
}

// ---------------------------------------------------------------------------------------------
// episode

// The simulator's arguments of the current episode.
std::vector<std::string> SumoMultiAgentEnv::start_args() const {
  return {"sumo",
                                         "-c",
                                         net_->files.sumocfg,
                                         "--step-length",
                                         fmt(dt_s_),
                                         "--seed",
                                         std::to_string(sumo_seed_),
                                         "--time-to-teleport",
                                         "-1",
                                         "--collision.check-junctions",
                                         "true",
                                         "--collision.action",
                                         "warn",
                                         "--collision.mingap-factor",
                                         "0",
                                         "--no-step-log",
                                         "true",
                                         "--no-warnings",
                                         "true"};
}

const EnvOutput& SumoMultiAgentEnv::reset(std::uint64_t seed) {
  sumo_seed_ = static_cast<int>(sim::stream_seed(seed, sim::EpisodeStream::kSumo) % 2147483648ULL);
  noise_rng_.seed(sim::stream_seed(seed, sim::EpisodeStream::kNoise));
  normal_.reset();
  if (cfg_.scenario.name == ScenarioName::kRing && cfg_.scenario.ring.length_is_range()) {
    std::mt19937_64 len_rng(sim::stream_seed(seed, sim::EpisodeStream::kRingLength));
    const long lo = std::lround(std::ceil(cfg_.scenario.ring.length_min_m));
    const long hi = std::lround(std::floor(cfg_.scenario.ring.length_max_m));
    std::uniform_int_distribution<long> dist(lo, std::max(lo, hi));
    prepare_network(static_cast<double>(dist(len_rng)));
  }

  sim_->start(start_args());

  // Empty vehicle table.
  active_.clear();
  free_.clear();
  for (int r = capacity_ - 1; r >= 0; --r) free_.push_back(r);
  index_.clear();
  std::fill(slot_rec_.begin(), slot_rec_.end(), -1);
  next_slot_ = 0;
  controlling_ = false;
  collided_ = false;
  arrived_total_ = 0;
  arrived_step_ = 0;
  collisions_step_ = 0;
  out_.step = 0;
  out_.reward = 0.0f;
  out_.done = false;
  out_.collided = false;

  if (spec_.closed) {
    for (const auto& v : spec_.vehicles) {
      sim::VehicleInsert ins;
      ins.id = v.id;
      ins.route_id = v.route_id;
      ins.type_id = v.cav ? "cav" : "human";
      ins.depart_lane = std::to_string(v.lane);
      ins.depart_pos = fmt(v.pos_m);
      ins.depart_speed = fmt(v.speed_mps);
      sim_->add_vehicle(ins);
    }
  }
  // Insertion step: vehicles added "now" enter at the end of it without moving.
  sim_->step();
  if (sim_->colliding_number() > 0) collided_ = true;
  register_departed();
  read_state();
  if (spec_.closed && active_.size() != spec_.vehicles.size()) {
    throw RuntimeError("scenario '" + spec_.name + "': only " + std::to_string(active_.size()) +
                       " of " + std::to_string(spec_.vehicles.size()) +
                       " initial vehicles could be inserted");
  }
  for (int k = 0; k < cfg_.env.warmup_steps && !collided_; ++k) sim_step(nullptr);
  controlling_ = true;
  assign_new_slots();
  arrived_step_ = 0;
  collisions_step_ = 0;
  write_output();
  out_.reward = 0.0f;
  out_.done = collided_;
  out_.collided = collided_;
  return out_;
}

const EnvOutput& SumoMultiAgentEnv::step(const Eigen::Ref<const Eigen::VectorXf>& actions) {
  if (out_.done) throw RuntimeError("SumoMultiAgentEnv::step called after the episode ended");
  if (actions.size() != dims_.max_agents)
    throw RuntimeError("SumoMultiAgentEnv::step: actions must have max_agents entries");
  arrived_step_ = 0;
  collisions_step_ = 0;
  for (int k = 0; k < cfg_.env.sims_per_step && !collided_; ++k) sim_step(&actions);
  ++out_.step;
  write_output();
  out_.done = collided_ || out_.step >= dims_.horizon;
  out_.collided = collided_;
  if (collided_) out_.reward += static_cast<float>(collision_penalty_);
  return out_;
}

void SumoMultiAgentEnv::sim_step(const Eigen::Ref<const Eigen::VectorXf>* actions) {
  const bool policy = actions != nullptr && controlling_ && cav_control_;
  const double noise_std = sim::idm_noise_std(idm_, dt_s_);
  for (const int r : active_) {
    Veh& h = vehs_[r];
    h.commanded = false;
    h.sumo_driven = false;
    const bool policy_driven = policy && h.slot >= 0;
    const int mode = policy_driven ? cav_speed_mode_ : human_speed_mode_;
    if (mode != h.speed_mode) {
      sim_->set_speed_mode(ids_[r], mode);
      h.speed_mode = mode;
    }
    const bool internal = lanes_[h.lane_ref].internal;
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
    // setSpeed is persistent: a command equal to the one in force is not sent again.
    const double v_next = sim::next_speed(h.v, a, dt_s_);
    if (!h.speed_held || v_next != h.speed_cmd) {
      sim_->set_speed(ids_[r], v_next);
      h.speed_held = true;
      h.speed_cmd = v_next;
    }
    h.a_cmd = a;
    h.commanded = true;
  }
  sim_->step();
  const int colliding = sim_->colliding_number();
  if (colliding > 0) {
    collided_ = true;
    collisions_step_ += (colliding + 1) / 2;
  }
  if (!spec_.closed) {
    remove_arrived();
    register_departed();
  }
  read_state();
  if (controlling_) assign_new_slots();
}

}  // namespace cavg::env
