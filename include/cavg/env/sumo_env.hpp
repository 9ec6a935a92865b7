// SumoMultiAgentEnv: the MultiAgentEnv of the ring, figure-eight and merge scenarios on SUMO.
//
// Per decision step (sims_per_step SUMO steps, each):
//  1. every vehicle on a normal edge gets a next-speed command v_next = max(v + a dt, 0) through
//     Vehicle::setSpeed (in SUMO 1.15 setSpeed sets the next speed exactly, filtered by the speed
//     mode; slowDown(v, dt) only reaches half of the change in one step). `a` is, for a CAV holding
//     an agent slot while CAV control is on, its action (env.action_mode accel) or its action plus
//     the noise-free IDM acceleration (idm_residual), clipped to the action bounds; for every
//     other vehicle Flow's IDM plus Gaussian noise.
//     Vehicles on internal ':' lanes get no command: their speed hold is released
//     (setSpeed(-1)) and SUMO's own car following drives them until they reach a normal edge,
//     as in Flow; their actions are ignored.
//  2. closed networks: a vehicle on the last edge of its route gets the loop route starting at its
//     current edge (Flow's continuous router);
//  3. SUMO steps; collisions (--collision.action warn keeps the vehicles, so the state stays
//     readable) end the episode; arrivals/departures update the vehicle table (merge);
//  4. the state of every vehicle is read once (speed, lane position, lane, leader) and the
//     observations, adjacency, reward and info are written into preallocated buffers.
//
// Cost of a step (the libsumo calls, each ~0.1-0.3 us, dominate the project's share):
//  - speed and lane position: one call each per vehicle and SUMO step;
//  - lane: on networks whose edges all have one lane a vehicle cannot leave its lane except by
//    driving off its end, so when the new lane position is the old one plus v_new * dt (SUMO's
//    Euler update, within 1e-6 m) and not past the lane's end the lane is known; otherwise (and
//    on multi-lane networks) Vehicle::getLaneID is asked;
//  - leader: on a single-lane ring whose lanes tile the lap [0, L), the leader is the next vehicle along the lap by position x and the gap is
//    (x_leader - length_leader - x) mod L (what SUMO's getLeader + minGap measures along the
//    lane continuation); elsewhere (the figure eight's crossing, the merge) Vehicle::getLeader;
//  - x/y: read for agent slots once per decision step (the graph); for the other vehicles only
//    when vehicles() is called (the space-time recorder), from the same SUMO state;
//  - speed command: setSpeed is persistent, so a command equal to the one in force is not
//    re-issued.
//
// Agent slots: at the end of the warm-up every CAV present gets a slot in insertion order; CAVs
// entering later (merge) get the next unused slot; a vacated slot is never reused in the episode;
// CAVs beyond max_agents drive with the human model.
// Speed modes: human.speed_mode for every vehicle no policy drives, traffic.cav_speed_mode for a
// CAV while its policy drives it (scenario defaults: 1 on the ring, 9 on the merge). With
// human.controller sumo, the vehicles no policy drives get no speed command at all: SUMO's car
// following of their vType drives them (Flow's SimCarFollowingController), and their acceleration
// statistics are of the realised acceleration. CAVs on multi-lane networks get lane-change mode
// 512 (no lane changes of their own, safety checks kept).
#pragma once

#include <map>
#include <memory>
#include <random>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/env/graph.hpp"
#include "cavg/env/multi_agent_env.hpp"
#include "cavg/env/reward.hpp"
#include "cavg/scenario/scenario.hpp"
#include "cavg/sim/idm.hpp"
#include "cavg/sim/traffic_sim.hpp"

namespace cavg::env {

/// Fixed-capacity open-addressing index from vehicle id to record number; no allocation after
/// construction (keys are looked up in the caller's id table).
class IdIndex {
 public:
  explicit IdIndex(int capacity = 0);
  void clear();
  /// Inserts record `rec` whose id is ids[rec]; RuntimeError when full.
  void insert(const std::vector<std::string>& ids, int rec);
  /// Record of `id`, or -1.
  int find(const std::vector<std::string>& ids, std::string_view id) const;
  void erase(const std::vector<std::string>& ids, std::string_view id);

 private:
  std::vector<int> table_;  ///< record number or -1; size is a power of two
  size_t mask_ = 0;
};

class SumoMultiAgentEnv final : public MultiAgentEnv {
 public:
  /// Owns a LibsumoSession (so at most one such env per process). `work_dir` receives the generated
  /// network files (one sub-directory per ring length).
  SumoMultiAgentEnv(const Config& cfg, const std::string& work_dir);
  /// Uses an external simulator port (tests wrap the session this way); `sim` must outlive the env.
  SumoMultiAgentEnv(const Config& cfg, const std::string& work_dir, sim::TrafficSim& sim);
  ~SumoMultiAgentEnv() override;

  const EnvDims& dims() const override { return dims_; }
  const EnvOutput& reset(std::uint64_t seed) override;
  const EnvOutput& step(const Eigen::Ref<const Eigen::VectorXf>& actions) override;
  const EnvOutput& output() const override { return out_; }
  const std::vector<VehicleRecord>& vehicles() const override;
  int vehicle_count() const override { return static_cast<int>(active_.size()); }
  /// Default: true unless method.name is idm.
  void set_cav_control(bool enabled) override { cav_control_ = enabled; }
  bool cav_control() const { return cav_control_; }
  void set_sim_timing(bool enabled) override { sim_->set_timing(enabled); }
  double sim_busy_s() const override { return sim_->busy_s(); }
  const std::string& sim_version() const override { return sumo_version(); }
  const std::vector<std::string>& sim_args() const override { return sumo_args(); }

  /// The network of the current episode.
  double network_length_m() const { return layout_.total_length_m; }
  double ring_length_m() const { return ring_length_m_; }
  /// SUMO --seed of the current episode and the full argument list / version (for sumo.txt).
  int sumo_seed() const { return sumo_seed_; }
  const std::vector<std::string>& sumo_args() const;
  const std::string& sumo_version() const;
  /// The terminal penalty added on a collision (config value, or the derived default).
  double collision_penalty() const { return collision_penalty_; }
  /// Speed limit v_max of the observations (m/s).
  double speed_limit_mps() const { return v_max_; }
  /// Vehicles that left the network since reset (merge outflow).
  long arrived_total() const { return arrived_total_; }

 private:
  struct LaneInfo {
    int edge = -1;  ///< index into edges_
    int lane = 0;
    bool internal = false;
    double length_m = 0.0;
  };
  struct EdgeInfo {
    std::string id;
    double offset_m = 0.0;
    int loop_route = -1;  ///< index into loop_route_ids_ (closed networks), -1 = none
    int loop_last_edge = -1;  ///< last edge of that loop route
  };
  struct Veh {
    bool cav = false;
    int slot = -1;
    int lane_ref = -1;     ///< index into lanes_
    int route_last_edge = -1;  ///< last edge of the vehicle's current route (closed networks)
    double min_gap_m = 0.0, length_m = 5.0;
    double v = 0.0, v_prev = 0.0, lane_pos = 0.0, x = 0.0, y = 0.0;
    int leader = -1, follower = -1;
    double gap = 0.0, follower_gap = 0.0;  ///< bumper-to-bumper (m)
    double a_cmd = 0.0;     ///< commanded acceleration of the last step
    bool commanded = false; ///< received a command in the last step (or SUMO drove it)
    bool sumo_driven = false;  ///< SUMO's car following drove it on a normal edge last step
    int speed_mode = -1;       ///< SUMO speed mode in force
    bool speed_held = false;
    double speed_cmd = 0.0;  ///< the setSpeed value in force while speed_held
    long xy_stamp = -1;      ///< output_stamp_ of the step whose x/y are in x, y
    bool is_new = true;
    bool slot_denied = false;  ///< entered when every slot was used: drives as a human
  };

  void init(const Config& cfg, const std::string& work_dir);
  void prepare_network(double ring_length_m);
  void build_tables();
  bool tiles_the_lap() const;
  std::vector<std::string> start_args() const;
  /// One SUMO step; `actions` null = everyone human (warm-up).
  void sim_step(const Eigen::Ref<const Eigen::VectorXf>* actions);
  void register_departed();
  void remove_arrived();
  void read_state();
  /// Leaders and bumper gaps of every vehicle: by sorting positions along the lap when
  /// ordered_loop_, else by Vehicle::getLeader.
  void find_leaders();
  void assign_new_slots();
  /// Sums over the agent slots of one output, for the step information.
  struct AgentStats {
    double a_sum = 0.0, h_sum = 0.0, h_min = 0.0;
    int a_n = 0, h_n = 0;
  };
  /// The observation/reward writer: every output of reset() and step().
  void write_output();
  void write_records(StepInfo& info);
  void write_agent(int slot, int rec, double L, AgentStats& st);
  void write_cav_relative(int rec, double L, Eigen::Ref<Eigen::RowVectorXf> o);

  Config cfg_;
  std::string work_dir_;
  std::unique_ptr<sim::TrafficSim> owned_sim_;
  sim::TrafficSim* sim_ = nullptr;
  EnvDims dims_;
  EnvOutput out_;
  sim::IdmParams idm_;
  sim::IdmParams residual_idm_;  ///< the base of idm_residual (env.residual_*)
  GraphParams graph_params_;
  RewardParams reward_params_;
  GraphBuilder graph_;
  double dt_s_ = 0.1;
  double v_max_ = 30.0;
  double collision_penalty_ = 0.0;
  int human_speed_mode_ = 1;  ///< human.speed_mode: vehicles no policy drives
  int cav_speed_mode_ = 1;    ///< traffic.cav_speed_mode: CAVs while their policy drives them
  bool sumo_humans_ = false;  ///< human.controller sumo: SUMO's car following drives the humans
  bool idm_residual_ = false;  ///< env.action_mode idm_residual: action added to the IDM's
  bool multi_lane_ = false;
  bool single_lane_edges_ = false;  ///< every edge of the network has exactly one lane
  bool ordered_loop_ = false;       ///< ring, single-lane, lanes tile [0, total_length_m)
  bool cav_control_ = true;
  bool controlling_ = false;  ///< warm-up over
  bool collided_ = false;
  double ring_length_m_ = 0.0;
  int sumo_seed_ = 0;
  std::mt19937_64 noise_rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};

  // network of the current episode
  scenario::ScenarioSpec spec_;
  scenario::NetworkLayout layout_;
  struct CachedNet {
    scenario::ScenarioSpec spec;
    scenario::GeneratedFiles files;
    scenario::NetworkLayout layout;
  };
  std::map<long, CachedNet> nets_;  ///< by ring length (m); fixed networks under key 0
  const CachedNet* net_ = nullptr;
  std::vector<EdgeInfo> edges_;
  std::vector<LaneInfo> lanes_;
  std::unordered_map<std::string, int> lane_index_;  ///< lane id -> lanes_ (built per network)
  std::vector<std::string> loop_route_ids_;
  std::unordered_map<std::string, double> type_length_m_;

  // vehicle table (capacity fixed at construction)
  int capacity_ = 0;
  std::vector<std::string> ids_;   ///< record -> SUMO id
  std::vector<std::string> lane_buf_;  ///< record -> lane id of the last read
  std::vector<Veh> vehs_;
  std::vector<int> free_;          ///< free records
  std::vector<int> active_;        ///< records present, in insertion order
  std::vector<int> slot_rec_;      ///< slot -> record (-1 = dead or unused)
  int next_slot_ = 0;
  IdIndex index_;
  std::vector<std::string> departed_buf_, arrived_buf_;
  std::string str_buf_;
  std::string type_buf_;
  long arrived_total_ = 0;
  int arrived_step_ = 0;
  int collisions_step_ = 0;

  std::vector<std::pair<double, int>> order_;  ///< (x along the lap, record), capacity_ scratch

  // per-slot scratch for the graph
  Eigen::VectorXd slot_x_, slot_y_, slot_v_;
  /// Filled by write_output() except x_m / y_m of vehicles without an agent slot, which
  /// vehicles() reads lazily (once per output_stamp_) from the unchanged SUMO state.
  mutable std::vector<VehicleRecord> records_;
  long output_stamp_ = 0;  ///< incremented by every write_output()
  mutable long records_xy_stamp_ = -1;
};

}  // namespace cavg::env
