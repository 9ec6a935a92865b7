#include "env/initial_vehicles.hpp"

#include <cstdio>
#include <string>

namespace cavg::env {

std::string sumo_number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6f", v);
  return buf;
}

void insert_initial_vehicles(sim::TrafficSim& sim, const scenario::ScenarioSpec& spec) {
  for (const auto& v : spec.vehicles) {
    sim::VehicleInsert ins;
    ins.id = v.id;
    ins.route_id = v.route_id;
    ins.type_id = v.cav ? "cav" : "human";
    ins.depart_lane = std::to_string(v.lane);
    ins.depart_pos = sumo_number(v.pos_m);
    ins.depart_speed = sumo_number(v.speed_mps);
    sim.add_vehicle(ins);
  }
}

}  // namespace cavg::env
