// The only translation unit that includes the SUMO client headers. It is compiled twice: as
// LibsumoSession against libsumo (in-process), and with CAVG_SUMO_BACKEND_TRACI as TraciSession
// against libtraci (the same API over a TraCI socket; can drive sumo-gui).
#ifdef CAVG_SUMO_BACKEND_TRACI
#include "cavg/sim/traci_session.hpp"

#include <libsumo/libtraci.h>
namespace sumo_api = libtraci;
#define CAVG_SESSION TraciSession
#else
#include "cavg/sim/libsumo_session.hpp"

#include <libsumo/libsumo.h>
namespace sumo_api = libsumo;
#define CAVG_SESSION LibsumoSession
#endif

#include <atomic>
#include <chrono>

#include "cavg/common/error.hpp"

namespace cavg::sim {
namespace {

// The one process-wide fact libsumo forces on us: whether its singleton is claimed.
std::atomic<bool> g_session_alive{false};

double safe_time() {
  try {
    return sumo_api::Simulation::getTime();
  } catch (...) {
    return -1.0;
  }
}

// Adds the wall time of its scope to *sink (nullptr: timing off, no clock reads).
class CallTimer {
 public:
  explicit CallTimer(double* sink)
      : sink_(sink), t0_(sink ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point{}) {}
  ~CallTimer() {
    if (sink_) *sink_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }
  CallTimer(const CallTimer&) = delete;
  CallTimer& operator=(const CallTimer&) = delete;

 private:
  double* sink_;
  std::chrono::steady_clock::time_point t0_;
};

[[noreturn]] void rethrow(const libsumo::TraCIException& e, const std::string& vehicle_id) {
  throw SumoError(e.what(), safe_time(), vehicle_id);
}

}  // namespace

// Wraps one libsumo call: TraCIException -> SumoError(time, vehicle id); its wall time goes to
// busy_s_ while timing is on.
#define CAVG_SUMO_CALL(vehicle_id, ...)           \
  const CallTimer call_timer(timing_ ? &busy_s_ : nullptr); \
  try {                                           \
    __VA_ARGS__;                                  \
  } catch (const libsumo::TraCIException& e) {    \
    rethrow(e, vehicle_id);                       \
  }

#ifdef CAVG_SUMO_BACKEND_TRACI
namespace {
constexpr int kGuiRetries = 5;  // seconds libtraci waits for sumo-gui's TraCI port
}  // namespace
#endif

CAVG_SESSION::CAVG_SESSION() {
  bool expected = false;
  if (!g_session_alive.compare_exchange_strong(expected, true)) {
#ifdef CAVG_SUMO_BACKEND_TRACI
    throw RuntimeError("a TraCI session is already alive in this process (use separate processes)");
#else
    throw RuntimeError(
        "a libsumo session is already alive in this process (libsumo runs one simulation per "
        "process; use separate processes)");
#endif
  }
}

CAVG_SESSION::~CAVG_SESSION() {
  try {
    close();
  } catch (...) {
  }
  g_session_alive.store(false);
}

bool CAVG_SESSION::session_alive() { return g_session_alive.load(); }

void CAVG_SESSION::start(const std::vector<std::string>& args_in) {
  if (args_in.empty()) throw RuntimeError("SUMO session start: empty argument list");
#ifdef CAVG_SUMO_BACKEND_TRACI
  const std::vector<std::string> args = launch_args(args_in);
#else
  const std::vector<std::string>& args = args_in;
#endif
  static const std::string kNone;
  const CallTimer call_timer(timing_ ? &busy_s_ : nullptr);
  try {
    if (running_) {
      // Simulation::load restarts libsumo in-process with a new argument list.
      sumo_api::Simulation::load(std::vector<std::string>(args.begin() + 1, args.end()));
    } else {
#ifdef CAVG_SUMO_BACKEND_TRACI
      // A GUI that cannot start (no display) is given up after kGuiRetries seconds, not 60.
      sumo_api::Simulation::start(args, -1, kGuiRetries);
#else
      sumo_api::Simulation::start(args);
#endif
    }
    const std::pair<int, std::string> v = sumo_api::Simulation::getVersion();
    version_ = v.second;
#ifdef CAVG_SUMO_BACKEND_TRACI
    apply_type_colors();
#endif
  } catch (const libsumo::TraCIException& e) {
    running_ = false;
    rethrow(e, kNone);
  } catch (const std::exception& e) {
    // libsumo reports bad command lines and unreadable inputs with ProcessError (a std::exception).
    running_ = false;
    throw SumoError(e.what(), -1.0, kNone);
  }
  running_ = true;
  args_ = args;
}

void CAVG_SESSION::close() {
  if (!running_) return;
  running_ = false;
  static const std::string kNone;
  CAVG_SUMO_CALL(kNone, sumo_api::Simulation::close());
}

void CAVG_SESSION::step() {
  static const std::string kNone;
  const CallTimer call_timer(timing_ ? &busy_s_ : nullptr);
  try {
    sumo_api::Simulation::step();
  } catch (const libsumo::TraCIException& e) {
    rethrow(e, kNone);
  } catch (const std::exception& e) {
    throw SumoError(e.what(), safe_time(), kNone);
  }
}

double CAVG_SESSION::time_s() const {
  if (!running_) return 0.0;
  const CallTimer call_timer(timing_ ? &busy_s_ : nullptr);
  return safe_time();
}

void CAVG_SESSION::add_vehicle(const VehicleInsert& v) {
  CAVG_SUMO_CALL(v.id, sumo_api::Vehicle::add(v.id, v.route_id, v.type_id, "now", v.depart_lane,
                                             v.depart_pos, v.depart_speed));
}

double CAVG_SESSION::speed_mps(const std::string& id) {
  CAVG_SUMO_CALL(id, return sumo_api::Vehicle::getSpeed(id));
}

double CAVG_SESSION::lane_position_m(const std::string& id) {
  CAVG_SUMO_CALL(id, return sumo_api::Vehicle::getLanePosition(id));
}

void CAVG_SESSION::lane_id(const std::string& id, std::string& out) {
  CAVG_SUMO_CALL(id, out = sumo_api::Vehicle::getLaneID(id));
}

void CAVG_SESSION::position_xy(const std::string& id, double& x_m, double& y_m) {
  CAVG_SUMO_CALL(id, {
    const libsumo::TraCIPosition p = sumo_api::Vehicle::getPosition(id);
    x_m = p.x;
    y_m = p.y;
  });
}

double CAVG_SESSION::leader(const std::string& id, double range_m, std::string& leader_id) {
  CAVG_SUMO_CALL(id, {
    std::pair<std::string, double> r = sumo_api::Vehicle::getLeader(id, range_m);
    if (r.first.empty()) {
      leader_id.clear();
      return -1.0;
    }
    leader_id.swap(r.first);
    return r.second;
  });
}

void CAVG_SESSION::type_id(const std::string& id, std::string& out) {
  CAVG_SUMO_CALL(id, out = sumo_api::Vehicle::getTypeID(id));
}

double CAVG_SESSION::type_min_gap_m(const std::string& type_id) {
  CAVG_SUMO_CALL(type_id, return sumo_api::VehicleType::getMinGap(type_id));
}

void CAVG_SESSION::slow_down(const std::string& id, double speed_mps, double duration_s) {
  CAVG_SUMO_CALL(id, sumo_api::Vehicle::slowDown(id, speed_mps, duration_s));
}

void CAVG_SESSION::set_speed(const std::string& id, double speed_mps) {
  CAVG_SUMO_CALL(id, sumo_api::Vehicle::setSpeed(id, speed_mps));
}

void CAVG_SESSION::set_speed_mode(const std::string& id, int mode) {
  CAVG_SUMO_CALL(id, sumo_api::Vehicle::setSpeedMode(id, mode));
}

void CAVG_SESSION::set_lane_change_mode(const std::string& id, int mode) {
  CAVG_SUMO_CALL(id, sumo_api::Vehicle::setLaneChangeMode(id, mode));
}

void CAVG_SESSION::set_route_id(const std::string& id, const std::string& route_id) {
  CAVG_SUMO_CALL(id, sumo_api::Vehicle::setRouteID(id, route_id));
}

int CAVG_SESSION::colliding_number() {
  static const std::string kNone;
  CAVG_SUMO_CALL(kNone, return sumo_api::Simulation::getCollidingVehiclesNumber());
}

void CAVG_SESSION::departed_ids(std::vector<std::string>& out) {
  static const std::string kNone;
  CAVG_SUMO_CALL(kNone, out = sumo_api::Simulation::getDepartedIDList());
}

void CAVG_SESSION::arrived_ids(std::vector<std::string>& out) {
  static const std::string kNone;
  CAVG_SUMO_CALL(kNone, out = sumo_api::Simulation::getArrivedIDList());
}

int CAVG_SESSION::arrived_number() {
  static const std::string kNone;
  CAVG_SUMO_CALL(kNone, return sumo_api::Simulation::getArrivedNumber());
}

int CAVG_SESSION::pending_number() {
  static const std::string kNone;
  CAVG_SUMO_CALL(kNone,
                 return static_cast<int>(sumo_api::Simulation::getPendingVehicles().size()));
}

int CAVG_SESSION::starting_teleport_number() {
  static const std::string kNone;
  CAVG_SUMO_CALL(kNone, return sumo_api::Simulation::getStartingTeleportNumber());
}

void CAVG_SESSION::starting_teleport_ids(std::vector<std::string>& out) {
  static const std::string kNone;
  CAVG_SUMO_CALL(kNone, out = sumo_api::Simulation::getStartingTeleportIDList());
}

void CAVG_SESSION::ending_teleport_ids(std::vector<std::string>& out) {
  static const std::string kNone;
  CAVG_SUMO_CALL(kNone, out = sumo_api::Simulation::getEndingTeleportIDList());
}

double CAVG_SESSION::distance_m(const std::string& id) {
  CAVG_SUMO_CALL(id, return sumo_api::Vehicle::getDistance(id));
}

void CAVG_SESSION::route_edges(const std::string& id, std::vector<std::string>& out) {
  CAVG_SUMO_CALL(id, out = sumo_api::Vehicle::getRoute(id));
}

#ifdef CAVG_SUMO_BACKEND_TRACI
// --- sumo-gui extras ----------------------------------------------------------------------------

std::vector<std::string> CAVG_SESSION::launch_args(const std::vector<std::string>& args) const {
  std::vector<std::string> out = args;
  if (!gui_.binary.empty()) out[0] = gui_.binary;
  out.insert(out.end(), gui_.extra_args.begin(), gui_.extra_args.end());
  return out;
}

void CAVG_SESSION::apply_type_colors() {
  for (const TypeColor& c : gui_.type_colors)
    sumo_api::VehicleType::setColor(c.type_id, libsumo::TraCIColor(c.r, c.g, c.b, c.a));
}

void CAVG_SESSION::screenshot(const std::string& file, int width, int height) {
  static const std::string kNone;
  CAVG_SUMO_CALL(kNone, sumo_api::GUI::screenshot(gui_.view_id, file, width, height));
}
#endif

#undef CAVG_SUMO_CALL

}  // namespace cavg::sim
