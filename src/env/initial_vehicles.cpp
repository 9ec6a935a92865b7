#include "env/initial_vehicles.hpp"

#include <cstdio>
#include <string>

namespace cavg::env {

namespace {

std::string fixed6(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6f", v);
  return buf;
}

}  // namespace

void insert_initial_vehicles(sim::TrafficSim& sim, const scenario::ScenarioSpec& spec) {
  for (const auto& v : spec.vehicles) {
    sim::VehicleInsert ins;
    ins.id = v.id;
    ins.route_id = v.route_id;
    ins.type_id = v.cav ? "cav" : "human";
    ins.depart_lane = std::to_string(v.lane);
    ins.depart_pos = fixed6(v.pos_m);
    ins.depart_speed = fixed6(v.speed_mps);
    sim.add_vehicle(ins);
  }
}

}  // namespace cavg::env
