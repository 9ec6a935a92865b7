// `cavg import`: a user scenario from an OpenStreetMap extract or a ready SUMO network, with random
// demand written by SUMO's own tools (randomTrips.py, which routes the trips with duarouter). The
// result is a self-contained directory that `cavg train --config DIR/train.yaml` trains as it is
// (scenarios.md section 9):
//   net.net.xml      the network (netconvert's output for --osm, a copy of --net)
//   vtypes.add.xml   the vehicle type "car" every generated vehicle has (the CAV candidates); the
//                    router copies it into the routes
//   routes.rou.xml   the routed random trips, with the vType
//   scenario.sumocfg the network and the routes, paths relative to it
//   train.yaml       scenario.name: sumo with the .sumocfg, traffic.cav_vtypes [car] and the share
//   import.log       every command run, with its arguments, and what it printed
#pragma once

#include <cstdint>
#include <string>

namespace cavg::scenario {

struct ImportOptions {
  std::string osm_file;       ///< an .osm extract (exactly one of osm_file, net_file)
  std::string net_file;       ///< a SUMO .net.xml (e.g. from netgenerate)
  std::string out_dir;        ///< created; new, empty, or holding only a failed import's log
  std::string routes = "random";  ///< the demand: "random" (randomTrips.py + duarouter)
  double period_s = 2.0;      ///< mean time between two departures, s (randomTrips --period)
  double end_s = 3600.0;      ///< last departure time, s
  std::uint64_t seed = 1;     ///< randomTrips' seed: the same seed gives the same trips
  double penetration = 0.25;  ///< share of the "car" vehicles that become CAVs (train.yaml)
  std::string netconvert = "netconvert";
  double timeout_s = 300.0;   ///< per tool run; a tool still running then is killed
};

struct ImportedScenario {
  std::string net, vtypes, routes, sumocfg, config, log;  ///< the files written (paths)
  int vehicles = 0;       ///< routed vehicles in routes.rou.xml
  int traffic_lights = 0; ///< <tlLogic> programs in the network
};

/// Writes the scenario. UsageError for bad options, InputError naming the file for a missing or
/// unreadable input, a non-empty --out, a network netconvert rejects (its message passed on) or
/// demand with no routable trip; RuntimeError when a tool is missing or fails otherwise.
ImportedScenario import_scenario(const ImportOptions& options);

}  // namespace cavg::scenario
