// Scenarios as pure data (no SUMO calls): the ring, figure-eight and merge networks of
// scenarios.md, their vehicle types, routes, initial vehicles or inflows, and the writer that emits
// SUMO plain XML, runs netconvert and writes the route and .sumocfg files.
//
// Identifiers other layers rely on:
//   vehicle types  "human" (driven by the project's IDM) and "cav" (a CAV: an RL agent, or the IDM
//                  under the IDM baseline). A vehicle is a CAV exactly when its type id is "cav".
//   vehicles       closed networks: "human_<i>" and "cav_<k>", numbered separately in platoon order
//                  (i, k = 0, 1, ...); open networks: SUMO names flow vehicles "<flow id>.<n>" with
//                  the flows "flow_human", "flow_cav" (highway) and "flow_ramp" (on-ramp).
//   routes         closed networks: "loop_<edge>" for every edge, starting at that edge and going
//                  twice round the cycle (so a vehicle always sees at least one full lap ahead);
//                  merge: "highway" (inflow_highway, left, center) and "ramp" (inflow_merge,
//                  bottom, center).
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
  int priority = -1;         ///< < 0 = not written
  double length_m = -1.0;    ///< explicit length; < 0 = from geometry
  std::vector<Point> shape;  ///< empty = straight
};

struct ConnectionSpec {
  std::string from, to;
  int from_lane = 0, to_lane = 0;
};

struct VehicleTypeSpec {
  std::string id;  ///< "human" or "cav"
  double accel_mps2 = 1.0, decel_mps2 = 1.5, min_gap_m = 2.5, length_m = 5.0;
  double max_speed_mps = 30.0;
  double tau_s = 1.0;         ///< SUMO's headway time (IDM's T)
  double speed_factor = 1.0;  ///< multiplier on the lane speed limit
  double speed_dev = 0.0;     ///< SUMO's speedFactor deviation; 0 keeps every vehicle identical
  double sigma = 0.5;         ///< Krauss driver imperfection (written only for Krauss)
  std::string car_follow_model = "IDM";
  std::string lc_model = "LC2013";
  std::string color;  ///< "r,g,b" for the GUI
};

struct RouteSpec {
  std::string id;
  std::vector<std::string> edges;
};

/// A vehicle inserted at reset on a closed network.
struct InitialVehicle {
  std::string id;
  bool cav = false;
  std::string type_id;  ///< "human" or "cav"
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
  std::vector<InitialVehicle> vehicles;  ///< closed networks, in platoon order along route_edges
  std::vector<FlowSpec> flows;           ///< open networks
  std::vector<std::string> route_edges;
  bool closed = true;  ///< vehicles loop forever (continuous router)
  /// For each edge of a closed network, the id of the loop route that starts at it.
  std::map<std::string, std::string> loop_route_of_edge;
  double nominal_length_m = 0.0;             ///< sum of normal edge lengths along route_edges
  std::vector<std::string> netconvert_args;  ///< extra netconvert arguments
};

/// Number of CAVs among `vehicles`: std::lround(penetration * vehicles) (nearest, halves away from
/// zero), the same rounding load_config() uses for the default traffic.max_agents.
/// 0.18/0.55/0.77 of 22 -> 4/12/17; 0.5 of 14 -> 7.
int cav_count(int vehicles, double penetration);

/// Platoon indices of the CAVs: CAV k (k = 0..n_cav-1) at floor(k * vehicles / n_cav), ascending.
/// n_cav = 0 gives none; n_cav must be <= vehicles.
std::vector<int> cav_indices(int vehicles, int n_cav);

/// Builders; every parameter comes from the config:
///   scenario.<name>.* (geometry, lanes, speed limit, merge inflows), traffic.vehicles and
///   traffic.penetration (closed networks), traffic.penetration (merge CAV share of the highway
///   inflow), human.vtype.* (the humans' SUMO vType: accel, decel, minGap, tau, speedDev, sigma,
///   carFollowModel; scenario defaults in config.cpp, scenarios.md section 7).
/// vTypes: "human" and "cav" share those numbers, length 5 m, LC2013, except that the CAVs have
/// minGap >= traffic.cav_min_gap_m and speedDev 0. Invalid values throw ConfigError naming the
/// config key.
///
/// Ring: nodes bottom (0,-r), right (r,0), top (0,r), left (-r,0), r = L/(2 pi); edges bottom,
/// right, top, left (each named after its start node), quarter arcs with 40-point shapes and
/// explicit length L/4. Vehicles: uniform spacing L/N along the normal edges starting at bottom
/// pos 0, speed 0, vehicle k on lane k % lanes. `ring_length_m` selects L when the config gives a
/// range.
ScenarioSpec build_ring(const Config& cfg, double ring_length_m);
/// Figure eight of scenarios.md section 3 (connections at center: bottom->top and right->left per
/// lane). Vehicles as on the ring, spaced along the 402.74 m (r = 30) of normal edges in route
/// order bottom, top, upper_ring, right, left, lower_ring.
ScenarioSpec build_figure_eight(const Config& cfg);
/// Merge of scenarios.md section 4. Priority pinned with edge priorities: highway edges
/// (inflow_highway, left, center) 1, ramp edges (inflow_merge, bottom) 2, which reproduces
/// netconvert 1.15's default junction (ramp connection major "M", highway minor "m") byte for
/// byte apart from the priority attributes. Flows: flow_human = (1-PR) Q, flow_cav = PR Q (each
/// omitted when 0), flow_ramp = ramp_inflow_vph humans; all departLane "free".
ScenarioSpec build_merge(const Config& cfg);
/// The spec of cfg's generated scenario (its registry entry's network of key 0; the ring: the
/// lower bound of the length range). ConfigError naming scenario.name for a scenario that is
/// not generated (sumo: the user's files). entries.cpp.
ScenarioSpec build_scenario(const Config& cfg);

/// Paths of the files write_scenario() produced (con_xml empty when the spec has no connections).
struct GeneratedFiles {
  std::string nod_xml, edg_xml, con_xml, net_xml, rou_xml, sumocfg;
};

/// Where write_scenario() puts its files.
struct WriteOptions {
  std::string net_dir;  ///< .nod/.edg/.con/.net.xml (created if missing)
  std::string cfg_dir;  ///< .rou.xml and .sumocfg (created if missing); "" = net_dir
  std::string netconvert = "netconvert";  ///< executable: a name searched on PATH, or a path
  double sim_step_s = 0.1;                ///< step-length written into the .sumocfg
  double netconvert_timeout_s = 120.0;    ///< netconvert is killed after this long (RuntimeError)
  std::string config_source;              ///< the config file, named in netconvert's errors
};

/// Writes <net_dir>/<name>.nod.xml, .edg.xml, .con.xml (if any), runs netconvert in net_dir with
/// relative file names (-> <name>.net.xml), and writes <cfg_dir>/<name>.rou.xml (vtypes, routes,
/// flows; not the initial vehicles, which the simulator inserts at reset) and
/// <cfg_dir>/<name>.sumocfg.
///
/// The .sumocfg holds net-file (relative to cfg_dir), route-files, begin 0, step-length,
/// time-to-teleport -1 and collision.check-junctions true, so that `sumo -c` / `sumo-gui -c`
/// reproduces the project's semantics; the simulator adds --seed, collision.action and the like on
/// the command line.
///
/// netconvert options: --no-turnarounds true, --offset.disable-normalization true (network
/// coordinates = spec coordinates), --xml-validation never, plus spec.netconvert_args. Its header
/// comment's timestamp ("generated on <date> by") is removed afterwards; everything else in the
/// .net.xml is netconvert's own output. The same spec and netconvert version give byte-identical
/// files. Errors: InputError naming the executable if netconvert is not found; RuntimeError with
/// its output if it fails; RuntimeError if a file cannot be written.
GeneratedFiles write_scenario(const ScenarioSpec& spec, const WriteOptions& options);

/// write_scenario() with every file in `dir`.
GeneratedFiles write_scenario(const ScenarioSpec& spec, const std::string& dir,
                              const std::string& netconvert);

/// A name usable as one path component: letters, digits, '.', '_', '+', '-', not "." or "..".
bool is_plain_name(const std::string& name);

/// The committed layout of a paper variant: build_scenario(cfg) written with net_dir
/// <root>/networks/<variant>, cfg_dir <root>/sumo_cfg/<variant>, cfg.sumo.netconvert and
/// cfg.env.sim_step_s. Used by tools/regen_networks.sh and the regeneration test. InputError when
/// `variant` is not is_plain_name() (it would write outside root_dir).
GeneratedFiles write_variant(const Config& cfg, const std::string& variant,
                             const std::string& root_dir);

/// Lane geometry read back from a generated .net.xml.
struct NetworkLayout {
  /// Closed: one lap of lane 0 along route_edges, junction lanes included (ring: L + 0.4).
  /// Open: from the start of the first to the end of the last edge of route_edges.
  double total_length_m = 0.0;
  /// Start offset of each edge (normal and internal ':' edges) along the route. Edges of other
  /// routes (the merge's ramp) are measured backwards from where they join route_edges, so the end
  /// of the ramp's junction lane lands at the start of the edge it joins (merge: "center"); edges
  /// after a route leaves route_edges are measured forwards.
  std::map<std::string, double> edge_offset_m;
  std::map<std::string, double> edge_length_m;  ///< every edge id -> length of its lane 0
  std::map<std::string, double> lane_length_m;  ///< every lane id -> length
};

/// Parses `net_xml` and derives the offsets of scenarios.md section 5 along `spec.route_edges`
/// (lane 0 connections; junction lanes, including chained internal lanes, counted between edges).
/// InputError if the file is missing or lacks an edge or connection the spec needs.
NetworkLayout read_layout(const std::string& net_xml, const ScenarioSpec& spec);

}  // namespace cavg::scenario
