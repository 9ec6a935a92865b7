// The in-process SUMO session (libsumo). libsumo is a process-wide singleton, so at most one
// LibsumoSession may be alive per process: constructing a second one while another exists throws
// cavg::RuntimeError. Every libsumo::TraCIException is converted into cavg::SumoError carrying the
// simulation time and the vehicle id involved. Several simulations at once means several processes.
#pragma once

#include <string>
#include <vector>

#include "cavg/sim/traffic_sim.hpp"

namespace cavg::sim {

class LibsumoSession final : public TrafficSim {
 public:
  /// Claims the process-wide libsumo slot (RuntimeError if another session is alive).
  LibsumoSession();
  /// Closes the simulation (if running) and releases the slot.
  ~LibsumoSession() override;
  LibsumoSession(const LibsumoSession&) = delete;
  LibsumoSession& operator=(const LibsumoSession&) = delete;

  /// First call: Simulation::start(args); later calls: Simulation::load(args without args[0]),
  /// which is how libsumo restarts in-process. Records version and args.
  void start(const std::vector<std::string>& args) override;
  void close() override;
  bool running() const override { return running_; }
  void step() override;
  double time_s() const override;
  const std::string& version() const override { return version_; }
  const std::vector<std::string>& args() const override { return args_; }
  /// Timing brackets every libsumo call with two steady_clock reads (about 20-40 ns each).
  void set_timing(bool enabled) override { timing_ = enabled; }
  double busy_s() const override { return busy_s_; }

  void add_vehicle(const VehicleInsert& v) override;
  double speed_mps(const std::string& id) override;
  double lane_position_m(const std::string& id) override;
  void lane_id(const std::string& id, std::string& out) override;
  void position_xy(const std::string& id, double& x_m, double& y_m) override;
  double leader(const std::string& id, double range_m, std::string& leader_id) override;
  void type_id(const std::string& id, std::string& out) override;
  double type_min_gap_m(const std::string& type_id) override;
  void slow_down(const std::string& id, double speed_mps, double duration_s) override;
  void set_speed(const std::string& id, double speed_mps) override;
  void set_speed_mode(const std::string& id, int mode) override;
  void set_lane_change_mode(const std::string& id, int mode) override;
  void set_route_id(const std::string& id, const std::string& route_id) override;

  int colliding_number() override;
  void departed_ids(std::vector<std::string>& out) override;
  void arrived_ids(std::vector<std::string>& out) override;
  int arrived_number() override;
  int pending_number() override;
  int starting_teleport_number() override;
  void starting_teleport_ids(std::vector<std::string>& out) override;
  void ending_teleport_ids(std::vector<std::string>& out) override;
  double distance_m(const std::string& id) override;
  void route_edges(const std::string& id, std::vector<std::string>& out) override;

  /// Whether a LibsumoSession object is alive in this process.
  static bool session_alive();

 private:
  bool running_ = false;
  bool timing_ = false;
  mutable double busy_s_ = 0.0;  ///< also accumulated by the const time_s()
  std::string version_;
  std::vector<std::string> args_;
};

}  // namespace cavg::sim
