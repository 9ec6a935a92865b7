// The TraCI session (libtraci): the same TrafficSim port as LibsumoSession, compiled from the same
// source against libtracicpp, so SUMO runs as a separate process (sumo or sumo-gui) driven over a
// socket. At most one TraciSession per process (libtraci's default connection). Used by
// `cavg replay` to show an episode in sumo-gui; the env is unchanged (it takes any TrafficSim).
#pragma once

#include <string>
#include <vector>

#include "cavg/sim/traffic_sim.hpp"

namespace cavg::sim {

/// Colour (0-255 per channel) given to every vehicle of a SUMO vehicle type.
struct TypeColor {
  std::string type_id;
  int r = 255, g = 255, b = 255, a = 255;
};

/// How TraciSession launches SUMO. The env's argument list (args[0] = "sumo") is kept, with
/// args[0] replaced by `binary` when set and `extra_args` appended.
struct GuiOptions {
  std::string binary = "sumo-gui";
  std::vector<std::string> extra_args = {"--start", "true", "--quit-on-end", "true"};
  /// Applied after every start/reload (VehicleType::setColor).
  std::vector<TypeColor> type_colors;
  std::string view_id = "View #0";
};

class TraciSession final : public TrafficSim {
 public:
  /// Claims the process-wide TraCI slot (RuntimeError if another TraciSession is alive).
  TraciSession();
  explicit TraciSession(GuiOptions gui) : TraciSession() { gui_ = std::move(gui); }
  ~TraciSession() override;
  TraciSession(const TraciSession&) = delete;
  TraciSession& operator=(const TraciSession&) = delete;

  /// First call launches SUMO (Simulation::start), later calls reload it (Simulation::load).
  void start(const std::vector<std::string>& args) override;
  void close() override;
  bool running() const override { return running_; }
  void step() override;
  double time_s() const override;
  const std::string& version() const override { return version_; }
  /// The argument list SUMO was launched with (binary and extra arguments included).
  const std::vector<std::string>& args() const override { return args_; }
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

  // --- sumo-gui ---------------------------------------------------------------------------
  /// Asks sumo-gui to save the view as `file` (PNG by extension); SUMO writes it during the next
  /// step(). width/height -1 = the window's size.
  void screenshot(const std::string& file, int width = -1, int height = -1);
  const GuiOptions& gui() const { return gui_; }

  static bool session_alive();

 private:
  std::vector<std::string> launch_args(const std::vector<std::string>& args) const;
  void apply_type_colors();

  GuiOptions gui_;
  bool running_ = false;
  bool timing_ = false;
  mutable double busy_s_ = 0.0;
  std::string version_;
  std::vector<std::string> args_;
};

}  // namespace cavg::sim
