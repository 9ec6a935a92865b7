// The multi-agent environment contract shared by the simulator side (env layer) and the learners
// (rl layer). Agents are CAV slots 0..max_agents-1; a CAV keeps its slot while present. When it
// leaves (arrival, teleport, collision) the output of that step is its terminal step (alive 0,
// terminated 1, the step's reward its last); a slot vacated in step t takes a new CAV at the
// earliest in step t + 1, so between two occupants of a slot at least one output shows it dead.
// Closed networks never vacate a slot. Every buffer is allocated once at construction; reset()
// and step() only write into them.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace cavg::env {

using RowMatXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowMatXi = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Fixed sizes of an environment, known after construction.
struct EnvDims {
  int max_agents = 0;     ///< agent slots
  int obs_dim = 0;        ///< local observation width (6, or 10 with CAV relative features)
  int max_neighbors = 0;  ///< m; neighbour slots per agent = max_neighbors + 1 (self in column 0)
  float action_min = -1.0f;  ///< m/s^2
  float action_max = 1.0f;   ///< m/s^2
  int horizon = 0;           ///< decision steps per episode
  /// Width of the centralised (single-agent) observation: max_agents * obs_dim + max_agents (mask).
  int central_obs_dim() const { return max_agents * obs_dim + max_agents; }
  int neighbor_slots() const { return max_neighbors + 1; }
};

/// Per-step information (method.md section 5 metrics are accumulated from it).
struct StepInfo {
  double mean_speed_mps = 0.0;       ///< all vehicles in the network
  double cav_accel_abs_mps2 = 0.0;   ///< mean |commanded acceleration| of the controlled CAVs
  int collisions = 0;                ///< collisions detected in this step
  int arrived = 0;                   ///< vehicles that left the network in this step (merge outflow)
  double arrived_travel_s = 0.0;     ///< sum of the travel times (arrival - departure) of those
  int teleports = 0;                 ///< vehicles SUMO teleported in this step
  int waiting = 0;                   ///< vehicles waiting to enter (SUMO's insertion backlog after
                                     ///< the step; open networks only, 0 on closed ones)
  double mean_time_headway_s = 0.0;  ///< mean gap/speed of CAVs with a leader that move
  double min_time_headway_s = 0.0;   ///< minimum of the same (0 if none)
  int vehicles = 0;                  ///< vehicles in the network
  int cavs = 0;                      ///< CAVs in the network (controlled or not)
  double time_s = 0.0;               ///< simulation time after the step
};

/// The mean speed with the vehicles waiting to enter counted at 0 m/s: mean_speed_mps * vehicles
/// / (vehicles + waiting), and mean_speed_mps itself when none wait. Holding traffic outside an
/// open network raises mean_speed_mps but not this.
inline double speed_with_waiting_mps(const StepInfo& info) {
  const int counted = info.vehicles + info.waiting;
  return info.waiting > 0 && counted > 0 ? info.mean_speed_mps * info.vehicles / counted
                                         : info.mean_speed_mps;
}

/// Everything the env publishes after reset() or step(). Shapes are fixed by EnvDims.
struct EnvOutput {
  RowMatXf obs;           ///< (max_agents x obs_dim) local observations; zeros for dead slots
  RowMatXf central_obs;   ///< (1 x central_obs_dim) all observations flattened + alive mask
  Eigen::VectorXf alive;  ///< (max_agents) 1 = slot holds a CAV present this step, else 0
  /// (max_agents) 1 = the slot's CAV left the network in this step (its terminal step; alive is
  /// 0), else 0. At the horizon the alive agents are truncated, not terminated.
  Eigen::VectorXf terminated;
  /// (max_agents) per-episode id of the slot's occupant: 0, 1, 2, ... in the order the CAVs
  /// came under control; -1 for a free slot.
  Eigen::VectorXi agent_uid;
  RowMatXi nbr_idx;       ///< (max_agents x K) agent slots of N_i, col 0 = i, -1 = empty
  RowMatXf nbr_w;         ///< (max_agents x K) adjacency weights M(i,j), 0 for empty slots
  float reward = 0.0f;    ///< shared reward of the last step (collision penalty included)
  bool done = false;      ///< horizon reached or collision
  bool collided = false;  ///< the episode ended with a collision
  int step = 0;           ///< decision steps taken in this episode
  StepInfo info;
};

/// One vehicle's state after a step, for the space-time recorder (interface.md spacetime.csv).
struct VehicleRecord {
  std::string id;
  bool cav = false;      ///< vehicle type "cav" (whether or not it is controlled)
  std::string edge;      ///< current edge (internal edges start with ':')
  int lane = 0;
  double position_m = 0.0;  ///< position along the network (scenarios.md section 5)
  double x_m = 0.0, y_m = 0.0;
  double speed_mps = 0.0;
  double accel_mps2 = 0.0;  ///< acceleration applied in the last step
};

/// Abstract environment: the contract only. An implementation does all of the work of every
/// method itself (there are no hooks for subclasses): SumoMultiAgentEnv, made by make_sumo_env()
/// (cavg/env/make_env.hpp), and the tests' fake env.
class MultiAgentEnv {
 public:
  virtual ~MultiAgentEnv() = default;
  virtual const EnvDims& dims() const = 0;
  /// Starts an episode from `seed` (SUMO seed and noise RNG derive from it), runs the warm-up and
  /// returns the first observation.
  virtual const EnvOutput& reset(std::uint64_t seed) = 0;
  /// Applies `actions` (max_agents, m/s^2; entries of dead slots are ignored, values are clipped to
  /// the bounds) and advances one decision step. Allocates nothing.
  virtual const EnvOutput& step(const Eigen::Ref<const Eigen::VectorXf>& actions) = 0;
  virtual const EnvOutput& output() const = 0;
  /// Every vehicle in the network after the last reset()/step(); entries [0, vehicle_count()) are
  /// valid (the vector keeps its capacity between steps).
  virtual const std::vector<VehicleRecord>& vehicles() const = 0;
  virtual int vehicle_count() const = 0;
  /// false: CAVs drive with the human model (IDM baseline, before eval.automation_on_s) and the
  /// actions are ignored; true: CAVs obey the actions. Default true.
  virtual void set_cav_control(bool enabled) = 0;
  /// Benchmarks: turns on (off by default) the measurement of sim_busy_s(). Envs without a
  /// traffic simulator ignore it.
  virtual void set_sim_timing(bool enabled) { (void)enabled; }
  /// Wall time (s) spent inside the traffic simulator's calls (SUMO's step and its getters and
  /// setters) while timing was on, since construction; the rest of reset()/step() is the env's
  /// own code. 0 when not measured.
  virtual double sim_busy_s() const { return 0.0; }
  /// The traffic simulator's version and the exact argument list of its last start (sumo.txt);
  /// empty for envs without a traffic simulator.
  virtual const std::string& sim_version() const;
  virtual const std::vector<std::string>& sim_args() const;
};

}  // namespace cavg::env
