// The only translation unit that includes libsumo.
#include "cavg/sim/libsumo_session.hpp"

#include <libsumo/libsumo.h>

#include <atomic>
#include <chrono>

#include "cavg/common/error.hpp"

namespace cavg::sim {
namespace {

// The one process-wide fact libsumo forces on us: whether its singleton is claimed.
std::atomic<bool> g_session_alive{false};

double safe_time() {
  try {
    return libsumo::Simulation::getTime();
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

LibsumoSession::LibsumoSession() {
  bool expected = false;
  if (!g_session_alive.compare_exchange_strong(expected, true)) {
    throw RuntimeError(
        "a libsumo session is already alive in this process (libsumo runs one simulation per "
        "process; use separate processes)");
  }
}

LibsumoSession::~LibsumoSession() {
  try {
    close();
  } catch (...) {
  }
  g_session_alive.store(false);
}

bool LibsumoSession::session_alive() { return g_session_alive.load(); }

void LibsumoSession::start(const std::vector<std::string>& args) {
  if (args.empty()) throw RuntimeError("LibsumoSession::start: empty argument list");
  static const std::string kNone;
  const CallTimer call_timer(timing_ ? &busy_s_ : nullptr);
  try {
    if (running_) {
      // Simulation::load restarts libsumo in-process with a new argument list.
      libsumo::Simulation::load(std::vector<std::string>(args.begin() + 1, args.end()));
    } else {
      libsumo::Simulation::start(args);
    }
    const std::pair<int, std::string> v = libsumo::Simulation::getVersion();
    version_ = v.second;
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

void LibsumoSession::close() {
  if (!running_) return;
  running_ = false;
  static const std::string kNone;
  CAVG_SUMO_CALL(kNone, libsumo::Simulation::close());
}

void LibsumoSession::step() {
  static const std::string kNone;
  const CallTimer call_timer(timing_ ? &busy_s_ : nullptr);
  try {
    libsumo::Simulation::step();
  } catch (const libsumo::TraCIException& e) {
    rethrow(e, kNone);
  } catch (const std::exception& e) {
    throw SumoError(e.what(), safe_time(), kNone);
  }
}

double LibsumoSession::time_s() const {
  if (!running_) return 0.0;
  const CallTimer call_timer(timing_ ? &busy_s_ : nullptr);
  return safe_time();
}

void LibsumoSession::add_vehicle(const VehicleInsert& v) {
  CAVG_SUMO_CALL(v.id, libsumo::Vehicle::add(v.id, v.route_id, v.type_id, "now", v.depart_lane,
                                             v.depart_pos, v.depart_speed));
}

double LibsumoSession::speed_mps(const std::string& id) {
  CAVG_SUMO_CALL(id, return libsumo::Vehicle::getSpeed(id));
}

double LibsumoSession::lane_position_m(const std::string& id) {
  CAVG_SUMO_CALL(id, return libsumo::Vehicle::getLanePosition(id));
}

void LibsumoSession::lane_id(const std::string& id, std::string& out) {
  CAVG_SUMO_CALL(id, out = libsumo::Vehicle::getLaneID(id));
}

void LibsumoSession::position_xy(const std::string& id, double& x_m, double& y_m) {
  CAVG_SUMO_CALL(id, {
    const libsumo::TraCIPosition p = libsumo::Vehicle::getPosition(id);
    x_m = p.x;
    y_m = p.y;
  });
}

double LibsumoSession::leader(const std::string& id, double range_m, std::string& leader_id) {
  CAVG_SUMO_CALL(id, {
    std::pair<std::string, double> r = libsumo::Vehicle::getLeader(id, range_m);
    if (r.first.empty()) {
      leader_id.clear();
      return -1.0;
    }
    leader_id.swap(r.first);
    return r.second;
  });
}

void LibsumoSession::type_id(const std::string& id, std::string& out) {
  CAVG_SUMO_CALL(id, out = libsumo::Vehicle::getTypeID(id));
}

double LibsumoSession::type_min_gap_m(const std::string& type_id) {
  CAVG_SUMO_CALL(type_id, return libsumo::VehicleType::getMinGap(type_id));
}

void LibsumoSession::slow_down(const std::string& id, double speed_mps, double duration_s) {
  CAVG_SUMO_CALL(id, libsumo::Vehicle::slowDown(id, speed_mps, duration_s));
}

void LibsumoSession::set_speed(const std::string& id, double speed_mps) {
  CAVG_SUMO_CALL(id, libsumo::Vehicle::setSpeed(id, speed_mps));
}

void LibsumoSession::set_speed_mode(const std::string& id, int mode) {
  CAVG_SUMO_CALL(id, libsumo::Vehicle::setSpeedMode(id, mode));
}

void LibsumoSession::set_lane_change_mode(const std::string& id, int mode) {
  CAVG_SUMO_CALL(id, libsumo::Vehicle::setLaneChangeMode(id, mode));
}

void LibsumoSession::set_route_id(const std::string& id, const std::string& route_id) {
  CAVG_SUMO_CALL(id, libsumo::Vehicle::setRouteID(id, route_id));
}

int LibsumoSession::colliding_number() {
  static const std::string kNone;
  CAVG_SUMO_CALL(kNone, return libsumo::Simulation::getCollidingVehiclesNumber());
}

void LibsumoSession::departed_ids(std::vector<std::string>& out) {
  static const std::string kNone;
  CAVG_SUMO_CALL(kNone, out = libsumo::Simulation::getDepartedIDList());
}

void LibsumoSession::arrived_ids(std::vector<std::string>& out) {
  static const std::string kNone;
  CAVG_SUMO_CALL(kNone, out = libsumo::Simulation::getArrivedIDList());
}

int LibsumoSession::arrived_number() {
  static const std::string kNone;
  CAVG_SUMO_CALL(kNone, return libsumo::Simulation::getArrivedNumber());
}

#undef CAVG_SUMO_CALL

}  // namespace cavg::sim
