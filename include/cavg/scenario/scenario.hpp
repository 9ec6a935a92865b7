// Scenarios as pure data (no SUMO calls): the ring, figure-eight and merge networks of
// scenarios.md, their vehicle types, routes, initial vehicles or inflows, and the writer that emits
// SUMO plain XML, runs netconvert and writes the route and .sumocfg files.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"

namespace cavg::scenario {

struct Point {
  double x = 0.0, y = 0.0;
};

struct NodeSpec {
  std::string id;
  double x = 0.0, y = 0.0;
  std::string type = "priority";
  double radius_m = -1.0;  ///< junction radius; < 0 = netconvert default
};

struct EdgeSpec {
  std::string id, from, to;
  int lanes = 1;
  double speed_mps = 30.0;
  int priority = -1;        ///< < 0 = not written
  double length_m = -1.0;   ///< explicit length; < 0 = from geometry
  std::vector<Point> shape; ///< empty = straight
};

struct ConnectionSpec {
  std::string from, to;
  int from_lane = 0, to_lane = 0;
};

struct VehicleTypeSpec {
  std::string id;        ///< "human" or "cav"
  double accel_mps2 = 1.0, decel_mps2 = 1.5, min_gap_m = 2.5, length_m = 5.0;
  double max_speed_mps = 30.0;
  std::string car_follow_model = "IDM";
  std::string lc_model = "LC2013";
  std::string color;     ///< "r,g,b" for the GUI
};

struct RouteSpec {
  std::string id;
  std::vector<std::string> edges;
};

/// A vehicle inserted at reset on a closed network.
struct InitialVehicle {
  std::string id;
  bool cav = false;
  std::string route_id;
  std::string edge;
  int lane = 0;
  double pos_m = 0.0;  ///< front bumper position on `edge`
  double speed_mps = 0.0;
};

/// An inflow on an open network (written as a SUMO <flow>).
struct FlowSpec {
  std::string id, type_id, route_id;
  double vehs_per_hour = 0.0;
  std::string depart_lane = "free";
  double depart_speed_mps = 0.0;
  double begin_s = 0.0, end_s = 1e6;
};

/// The whole scenario. `route_edges` is the cyclic (closed) or linear (open) order of the normal
/// edges along which position_m is measured (scenarios.md section 5).
struct ScenarioSpec {
  std::string name;  ///< file prefix, e.g. "ring", "figure_eight", "merge"
  std::vector<NodeSpec> nodes;
  std::vector<EdgeSpec> edges;
  std::vector<ConnectionSpec> connections;  ///< empty = netconvert decides
  std::vector<VehicleTypeSpec> vtypes;
  std::vector<RouteSpec> routes;
  std::vector<InitialVehicle> vehicles;  ///< closed networks
  std::vector<FlowSpec> flows;           ///< open networks
  std::vector<std::string> route_edges;
  bool closed = true;  ///< vehicles loop forever (continuous router)
  /// For each edge of a closed network, the id of the loop route that starts at it.
  std::map<std::string, std::string> loop_route_of_edge;
  double nominal_length_m = 0.0;  ///< sum of normal edge lengths along route_edges
  std::vector<std::string> netconvert_args;  ///< extra netconvert arguments (e.g. priority pinning)
};

/// Builders; every parameter comes from the config (scenario.*, traffic.*, human.*).
/// `ring_length_m` selects the length when the config gives a range.
ScenarioSpec build_ring(const Config& cfg, double ring_length_m);
ScenarioSpec build_figure_eight(const Config& cfg);
ScenarioSpec build_merge(const Config& cfg);
/// Dispatches on cfg.scenario.name (ring: the lower bound of the length range).
ScenarioSpec build_scenario(const Config& cfg);

/// Paths of the files write_scenario() produced.
struct GeneratedFiles {
  std::string nod_xml, edg_xml, con_xml, net_xml, rou_xml, sumocfg;
};

/// Writes <dir>/<name>.nod.xml, .edg.xml, .con.xml (if any), .rou.xml (vtypes, routes, flows; not the
/// initial vehicles, which the simulator inserts at reset), runs `netconvert` (InputError if it is
/// missing, naming it; RuntimeError with its output if it fails) and writes <name>.sumocfg. Output is
/// deterministic: the same spec gives byte-identical files.
GeneratedFiles write_scenario(const ScenarioSpec& spec, const std::string& dir,
                              const std::string& netconvert);

/// Lane geometry read back from a generated .net.xml.
struct NetworkLayout {
  double total_length_m = 0.0;  ///< all lanes of lane 0 along the route, junction lanes included
  std::map<std::string, double> edge_offset_m;  ///< start offset of each edge along the route
                                                ///< (normal and internal ':' edges)
  std::map<std::string, double> lane_length_m;  ///< every lane id -> length
};

/// Parses `net_xml` and derives the offsets of scenarios.md section 5 along `spec.route_edges`.
NetworkLayout read_layout(const std::string& net_xml, const ScenarioSpec& spec);

}  // namespace cavg::scenario
