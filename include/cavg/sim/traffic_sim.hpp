// The traffic-simulator port: the small set of SUMO operations the env layer needs. Vehicles are
// addressed by their SUMO id (the env keeps each id as one cached std::string, so no id is built per
// call). Implemented in-process by LibsumoSession; tests may wrap it (decorators) to observe calls.
#pragma once

#include <string>
#include <vector>

namespace cavg::sim {

/// A vehicle to insert with add_vehicle(). Strings follow SUMO's depart* attribute syntax.
struct VehicleInsert {
  std::string id;
  std::string route_id;
  std::string type_id;
  std::string depart_lane = "0";
  std::string depart_pos = "0";
  std::string depart_speed = "0";
};

class TrafficSim {
 public:
  virtual ~TrafficSim() = default;

  /// Starts a simulation with `args` (args[0] is the program name, e.g. "sumo"); if one is already
  /// running in this object it is replaced (SUMO reload). Throws SumoError on failure.
  virtual void start(const std::vector<std::string>& args) = 0;
  /// Ends the running simulation (no-op if none).
  virtual void close() = 0;
  virtual bool running() const = 0;
  /// Advances one simulation step.
  virtual void step() = 0;
  /// Simulation time (s).
  virtual double time_s() const = 0;
  /// SUMO version string, e.g. "SUMO 1.15.0" (empty before the first start()).
  virtual const std::string& version() const = 0;
  /// The exact argument list of the last start().
  virtual const std::vector<std::string>& args() const = 0;

  // --- timing (benchmarks) ------------------------------------------------------------------
  /// Turns on or off the accumulation of busy_s() (off by default, so the calls cost no clock
  /// reads). Implementations that do not measure ignore it.
  virtual void set_timing(bool enabled) { (void)enabled; }
  /// Wall time (s) spent inside the simulator's calls (every call of this interface, step()
  /// included) while timing was on, since construction; 0 when not measured.
  virtual double busy_s() const { return 0.0; }

  // --- vehicles -----------------------------------------------------------------------------
  virtual void add_vehicle(const VehicleInsert& v) = 0;
  virtual double speed_mps(const std::string& id) = 0;
  /// Front-bumper position on the current lane (m).
  virtual double lane_position_m(const std::string& id) = 0;
  /// Current lane id ("edge_index"; internal lanes start with ':'), written into `out`.
  virtual void lane_id(const std::string& id, std::string& out) = 0;
  virtual void position_xy(const std::string& id, double& x_m, double& y_m) = 0;
  /// Leader within `range_m`: writes its id into `leader_id` and returns SUMO's leader distance
  /// (front of ego minus minGap to back of leader, m; negative when closer than minGap). No
  /// leader: clears the id and returns -1 (so test the id, not the sign).
  virtual double leader(const std::string& id, double range_m, std::string& leader_id) = 0;
  /// SUMO vehicle type of a vehicle (written into `out`).
  virtual void type_id(const std::string& id, std::string& out) = 0;
  /// minGap of a vehicle type (m).
  virtual double type_min_gap_m(const std::string& type_id) = 0;
  /// Next-step speed command (Vehicle::slowDown with `duration_s`).
  virtual void slow_down(const std::string& id, double speed_mps, double duration_s) = 0;
  /// Persistent speed command (Vehicle::setSpeed); speed < 0 hands control back to SUMO.
  virtual void set_speed(const std::string& id, double speed_mps) = 0;
  virtual void set_speed_mode(const std::string& id, int mode) = 0;
  virtual void set_lane_change_mode(const std::string& id, int mode) = 0;
  virtual void set_route_id(const std::string& id, const std::string& route_id) = 0;

  // --- per-step events ----------------------------------------------------------------------
  /// Number of vehicles involved in collisions during the last step.
  virtual int colliding_number() = 0;
  /// Ids of vehicles that entered / left the network during the last step (written into `out`).
  virtual void departed_ids(std::vector<std::string>& out) = 0;
  virtual void arrived_ids(std::vector<std::string>& out) = 0;
  virtual int arrived_number() = 0;
  /// Vehicles whose departure time has come but that SUMO could not insert yet (its insertion
  /// backlog: on an open network, the queue outside the network's entrance).
  virtual int pending_number() = 0;
  // --- a user's network (simulators that model none of it keep these defaults) -----------------
  /// Vehicles that SUMO started to teleport during the last step (they leave their lane), and
  /// those that ended a teleport (back on a lane). Default: none.
  virtual int starting_teleport_number() { return 0; }
  virtual void starting_teleport_ids(std::vector<std::string>& out) { out.clear(); }
  virtual void ending_teleport_ids(std::vector<std::string>& out) { out.clear(); }
  /// Distance the vehicle has driven since it entered (m). Default: 0.
  virtual double distance_m(const std::string& id) {
    (void)id;
    return 0.0;
  }
  /// The edges of the vehicle's current route (written into `out`). Default: none.
  virtual void route_edges(const std::string& id, std::vector<std::string>& out) {
    (void)id;
    out.clear();
  }
};

}  // namespace cavg::sim
