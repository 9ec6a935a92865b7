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

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/env/multi_agent_env.hpp"
#include "cavg/scenario/compiled.hpp"
#include "cavg/sim/traffic_sim.hpp"

namespace cavg::env {

/// What the env reads of a config: its sections, and the one fact of the method it needs. The
/// constructors below narrow the Config to these at once and keep nothing else of it.
struct EnvSettings {
  EnvConfig env;
  TrafficConfig traffic;
  GraphConfig graph;
  HumanConfig human;
  /// The CAVs follow the actions; false for method idm (the baseline), whose CAVs drive by the
  /// IDM like the humans.
  bool cav_control = true;
  std::string source;  ///< the config file, named in errors

  static EnvSettings from(const Config& cfg);
};

class SumoMultiAgentEnv final : public MultiAgentEnv {
 public:
  /// The env of `scenario` (compiled from the same `cfg`) on its own LibsumoSession (so at most
  /// one such env per process); `scenario` must outlive the env.
  SumoMultiAgentEnv(const Config& cfg, const scenario::CompiledScenario& scenario);
  /// Uses an external simulator port (tests wrap the session this way); `scenario` and `sim`
  /// must outlive the env.
  SumoMultiAgentEnv(const Config& cfg, const scenario::CompiledScenario& scenario,
                    sim::TrafficSim& sim);
  /// The same, compiling cfg's scenario into `work_dir` (scenario::CompiledScenario) and owning
  /// it.
  SumoMultiAgentEnv(const Config& cfg, const std::string& work_dir);
  SumoMultiAgentEnv(const Config& cfg, const std::string& work_dir, sim::TrafficSim& sim);
  ~SumoMultiAgentEnv() override;

  const EnvDims& dims() const override;
  const EnvOutput& reset(std::uint64_t seed) override;
  const EnvOutput& step(const Eigen::Ref<const Eigen::VectorXf>& actions) override;
  const EnvOutput& output() const override;
  const std::vector<VehicleRecord>& vehicles() const override;
  int vehicle_count() const override;
  /// Default: true unless method.name is idm.
  void set_cav_control(bool enabled) override;
  bool cav_control() const;
  void set_sim_timing(bool enabled) override;
  double sim_busy_s() const override;
  const std::string& sim_version() const override { return sumo_version(); }
  const std::vector<std::string>& sim_args() const override { return sumo_args(); }

  /// The network of the current episode.
  double network_length_m() const;
  double ring_length_m() const;
  /// SUMO --seed of the current episode and the full argument list / version (for sumo.txt).
  int sumo_seed() const;
  const std::vector<std::string>& sumo_args() const;
  const std::string& sumo_version() const;
  /// The terminal penalty added on a collision (config value, or the derived default).
  double collision_penalty() const;
  /// Speed limit v_max of the observations (m/s).
  double speed_limit_mps() const;
  /// Vehicles that left the network since reset (merge outflow).
  long arrived_total() const;

  struct Impl;  ///< the state and the helpers (src/env/sumo_env_impl.hpp)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace cavg::env
