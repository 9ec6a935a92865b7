// The initial vehicles of a closed scenario, put into SUMO the one way: by the env at every reset
// and by the bare-SUMO block of the env benchmark (env/bench.cpp), so both start alike.
#pragma once

#include <string>

#include "cavg/scenario/scenario.hpp"
#include "cavg/sim/traffic_sim.hpp"

namespace cavg::env {

/// A number as SUMO's inputs take it from the env: "%.6f".
std::string sumo_number(double v);

/// Adds every vehicle of spec.vehicles to `sim` (id, route, type "cav"/"human", lane, position and
/// speed, the numbers as "%.6f"); they enter at the end of the next step.
void insert_initial_vehicles(sim::TrafficSim& sim, const scenario::ScenarioSpec& spec);

}  // namespace cavg::env
