// A user's own SUMO scenario (scenarios.md section 9): the files a `scenario.name: sumo` config
// names, read and checked (user_files.cpp), and the registry entry that compiles them
// (user_scenario.cpp).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"

namespace cavg::scenario {

/// A vType the route files define.
struct UserVType {
  std::string id;
  double length_m = 5.0;
  double max_speed_mps = 55.56;  ///< SUMO's default maxSpeed for a passenger car
  bool cav = false;  ///< named a CAV type in the routes: <param key="cav" value="true"/>
};

/// The checked inputs of a sumo scenario.
struct UserFiles {
  std::string sumocfg;  ///< the user's .sumocfg ("" when net and routes are named directly)
  std::string net;
  std::vector<std::string> routes, additional;
  /// Options of the user's .sumocfg the simulation keeps (begin, end, time-to-teleport, ...),
  /// as command-line pairs.
  std::vector<std::string> options;
  std::vector<UserVType> vtypes;  ///< every vType of the route and additional files
  /// Each vType distribution's member vTypes.
  std::map<std::string, std::vector<std::string>> distributions;
  /// The vTypes (or distributions) the vehicles, flows and trips of the routes use.
  std::vector<std::string> used_types;
};

/// Reads and checks cfg's sumo scenario: the .sumocfg (paths inside it relative to it), or
/// scenario.sumo.net and scenario.sumo.routes; then the vTypes of the routes. A missing,
/// unreadable or malformed file is an InputError naming the file and the key (or the .sumocfg
/// entry) that named it; a vType of traffic.cav_vtypes the files never define is a ConfigError
/// naming traffic.cav_vtypes.
UserFiles read_user_files(const Config& cfg);

/// Whether some vehicle of the demand can become a CAV: its type (or a member of its
/// distribution) is a CAV type of the routes, or is among traffic.cav_vtypes with penetration > 0.
bool demand_has_possible_cav(const Config& cfg, const UserFiles& files);

/// The checks `cavg train` makes before it claims a run directory: read_user_files(), then a
/// ConfigError naming traffic.cav_vtypes when no vehicle could become a CAV.
void check_user_scenario_for_training(const Config& cfg);

}  // namespace cavg::scenario

namespace cavg::scenario {

struct GeneratedFiles;
struct NetworkLayout;

/// Copies the checked files into `dir` (each under its own name; a clash gets a numeric prefix)
/// and writes <dir>/sumo.sumocfg naming them with the kept options of the user's .sumocfg, so
/// that `sumo -c` / `sumo-gui -c` runs the user's scenario as the env does.
GeneratedFiles copy_user_scenario(const Config& cfg, const UserFiles& files,
                                  const std::string& dir);

/// Every lane of a .net.xml (internal ones included) and the highest lane speed. InputError
/// naming the file when it is malformed or has no lane.
NetworkLayout read_user_network(const std::string& net_xml, double& max_lane_speed_mps);

/// A small user scenario for the tests and the conformance example: a 3x3 netgenerate grid with
/// traffic lights (<dir>/grid.net.xml), flows of vType "car" across it (<dir>/grid.rou.xml),
/// and <dir>/grid.yaml naming them with traffic.cav_vtypes [car]. Returns the config's path.
/// RuntimeError when netgenerate fails.
std::string write_grid_example(const std::string& dir);

}  // namespace cavg::scenario
