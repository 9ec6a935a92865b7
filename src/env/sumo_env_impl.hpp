// The state and the private helpers of SumoMultiAgentEnv (internal to env/): the episode driver
// (sumo_env.cpp), the vehicle table (vehicle_table.cpp), the leader search (leaders.cpp) and the
// observation/reward writer (observation.cpp) are member functions of SumoMultiAgentEnv::Impl.
// The network they run on is a scenario::CompiledNetwork of the env's CompiledScenario.
#pragma once

#include <memory>
#include <random>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/env/graph.hpp"
#include "cavg/env/reward.hpp"
#include "cavg/env/sumo_env.hpp"
#include "cavg/scenario/compiled.hpp"
#include "cavg/sim/idm.hpp"
#include "cavg/sim/traffic_sim.hpp"
#include "env/id_index.hpp"

namespace cavg::env {

struct SumoMultiAgentEnv::Impl {
  /// A vehicle record.
  struct Veh {
    bool cav = false;
    int slot = -1;
    int lane_ref = -1;     ///< index into the network's lanes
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
    bool slot_denied = false;  ///< found every slot taken: drives as a human until one frees
    double depart_s = 0.0;     ///< when it entered the network
    double route_length_m = 0.0;  ///< a user's network: the length of its route's edges
  };
  /// Sums over the agent slots of one output, for the step information.
  struct AgentStats {
    double a_sum = 0.0, h_sum = 0.0, h_min = 0.0;
    int a_n = 0, h_n = 0;
  };

  /// `scenario` (compiled from `cfg`) and `sim` must outlive the Impl, unless they are handed
  /// to owned_scenario_ and owned_sim_ (an owned simulator is closed by the destructor).
  Impl(const EnvSettings& settings, const scenario::CompiledScenario& scenario,
       sim::TrafficSim& sim);
  ~Impl();
  /// The output's and the vehicle table's buffers, sized once (no allocation per step).
  void allocate_buffers();

  // episode driver (sumo_env.cpp)
  std::vector<std::string> start_args() const;
  void reset(std::uint64_t seed);
  void step(const Eigen::Ref<const Eigen::VectorXf>& actions);
  /// One SUMO step; `actions` null = everyone human (warm-up).
  void sim_step(const Eigen::Ref<const Eigen::VectorXf>* actions);
  /// Vehicle record r commanded to the next speed of acceleration `a_mps2` (setSpeed persists:
  /// a command equal to the one in force is not sent again).
  void command_speed(int r, double a_mps2);

  // vehicle table (vehicle_table.cpp)
  void clear_vehicles();
  void register_departed();
  void register_ids(const std::vector<std::string>& ids);
  void remove_arrived();
  void read_state();
  void assign_new_slots();
  /// Whether a vehicle of vType `type` with id `id` is a CAV (the network's CAV types, or a
  /// drawn type and the draw of the episode seed and the id says so).
  bool is_cav(const std::string& type, const std::string& id) const;
  /// A user's network: vehicles that start a teleport leave (a CAV: its terminal step), those
  /// that end one enter again.
  void handle_teleports();
  void remove_record(int r);
  void user_network_record(const std::string& id, Veh& h);

  /// Leaders and bumper gaps of every vehicle: by sorting positions along the lap on an
  /// ordered loop, else by Vehicle::getLeader (leaders.cpp).
  void find_leaders();

  // observation/reward writer: every output of reset() and step() (observation.cpp)
  const std::vector<VehicleRecord>& vehicles() const;
  void write_output();
  void write_records(StepInfo& info);
  void write_agent(int slot, int rec, double L, AgentStats& st);
  void write_cav_relative(int rec, double L, Eigen::Ref<Eigen::RowVectorXf> o);

  EnvSettings cfg_;  ///< the config's sections the env reads (EnvSettings::from)
  std::unique_ptr<const scenario::CompiledScenario> owned_scenario_;
  const scenario::CompiledScenario* scenario_ = nullptr;
  const scenario::ScenarioFacts* facts_ = nullptr;
  const scenario::CompiledNetwork* net_ = nullptr;  ///< network of the current episode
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
  bool sumo_humans_ = false;  ///< human.controller sumo: SUMO's car following drives the humans
  bool idm_residual_ = false;  ///< env.action_mode idm_residual: action added to the IDM's
  bool cav_control_ = true;
  bool controlling_ = false;  ///< warm-up over
  bool collided_ = false;
  int sumo_seed_ = 0;
  std::uint64_t episode_seed_ = 0;
  std::vector<std::string> route_buf_;  ///< a vehicle's route edges (user networks)
  std::unordered_map<std::string, double> teleport_depart_s_;  ///< teleporting: departure time
  std::mt19937_64 noise_rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};

  // vehicle table (capacity fixed at construction)
  int capacity_ = 0;
  std::vector<std::string> ids_;   ///< record -> SUMO id
  std::vector<std::string> lane_buf_;  ///< record -> lane id of the last read
  std::vector<Veh> vehs_;
  std::vector<int> free_;          ///< free records
  std::vector<int> active_;        ///< records present, in insertion order
  std::vector<int> slot_rec_;      ///< slot -> record (-1 = dead or unused)
  int next_slot_ = 0;              ///< slots below it have been used in this episode
  /// slot -> the decision step (out_.step) from which a vacated slot takes a new CAV: the step
  /// after its occupant's terminal step (the slot contract); unused while slot_rec_ >= 0.
  std::vector<int> slot_free_from_;
  std::vector<int> slot_uid_;        ///< slot -> agent uid of its occupant, -1 = free
  std::vector<char> slot_left_;      ///< slot -> its occupant left in this decision step
  int vacated_slots_ = 0;            ///< used slots now free
  int next_uid_ = 0;                 ///< the next CAV under control gets this uid
  IdIndex index_;
  std::vector<std::string> departed_buf_, arrived_buf_;
  std::string str_buf_;
  std::string type_buf_;
  long arrived_total_ = 0;
  int arrived_step_ = 0;
  double arrived_travel_s_ = 0.0;  ///< travel times of arrived_step_'s vehicles
  int teleports_step_ = 0;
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
