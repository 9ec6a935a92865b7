// The compiled scenario: cfg's scenario turned into the files SUMO loads (write_scenario), the
// lane geometry read back from them (read_layout), the edge and lane tables the env indexes, and
// the per-scenario facts the env needs (speed limit, multi-lane, speed modes, vehicle-table
// capacity). Built once from the config and handed to the env by const reference: the model data
// of the simulation, as a MuJoCo model is to its data.
//
// A ring whose length is a range ([min, max]) has one network per integer length: the one of
// length max is compiled by the constructor (every fact of the scenario is known then), the
// others on the first episode that draws them (netconvert once per length), and then kept. That
// cache is the only state a const CompiledScenario changes; it is not thread-safe (one env per
// process owns a libsumo session anyway).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/scenario/scenario.hpp"

namespace cavg::scenario {

/// A lane of a compiled network.
struct LaneInfo {
  int edge = -1;  ///< index into CompiledNetwork::edges
  int lane = 0;   ///< lane number within its edge
  bool internal = false;  ///< a junction lane (id starting with ':')
  double length_m = 0.0;
};

/// An edge of a compiled network.
struct EdgeInfo {
  std::string id;
  double offset_m = 0.0;    ///< start offset along the route (NetworkLayout::edge_offset_m)
  int loop_route = -1;      ///< index into CompiledNetwork::loop_route_ids (closed), -1 = none
  int loop_last_edge = -1;  ///< last edge of that loop route
};

/// One network: its spec, files, layout and tables.
struct CompiledNetwork {
  ScenarioSpec spec;
  GeneratedFiles files;
  NetworkLayout layout;
  double ring_length_m = 0.0;  ///< the ring's L (m); 0 on the other scenarios
  std::vector<EdgeInfo> edges;
  std::vector<LaneInfo> lanes;
  std::unordered_map<std::string, int> lane_index;  ///< lane id -> lanes
  std::vector<std::string> loop_route_ids;          ///< closed networks
  std::unordered_map<std::string, double> type_length_m;  ///< vType id -> length
  bool single_lane_edges = false;  ///< every edge has exactly one lane
  /// The ring, single-lane, and its lanes laid end to end by their offsets tile [0, L) exactly
  /// once: the order of the vehicles along the lap is SUMO's lane continuation, so the leader
  /// search may go by position. Not the figure eight: at its crossing SUMO's getLeader also
  /// reports vehicles on the crossing lanes, which no order along the lap reproduces.
  bool ordered_loop = false;
  /// vTypes whose vehicles are CAVs ("cav" on the generated networks; a user's CAV vTypes).
  std::vector<std::string> cav_types = {"cav"};
  /// vTypes whose vehicles are CAVs by a per-vehicle draw with traffic.penetration.
  std::vector<std::string> drawn_cav_types;
  double max_lane_speed_mps = 0.0;  ///< a user's network: its highest lane speed
};

/// The facts of a scenario that do not depend on the drawn ring length.
struct ScenarioFacts {
  std::string name = "ring";      ///< its entry in the scenario registry
  bool closed = true;             ///< vehicles loop forever (ring, figure eight)
  bool open = false;              ///< vehicles enter and leave (the open-network metrics)
  bool merge_reward = false;      ///< the merge's reward form (headway term), else the ring's
  double speed_limit_mps = 30.0;  ///< scenario.<name>.speed_limit_mps: v_max of the observations
  /// The largest speed a vehicle may reach: the speed limit or a vType's maxSpeed.
  double max_speed_mps = 30.0;
  bool multi_lane = false;        ///< some edge of the scenario has more than one lane
  int human_speed_mode = 1;       ///< human.speed_mode: vehicles no policy drives
  int cav_speed_mode = 1;         ///< traffic.cav_speed_mode: CAVs while their policy drives them
  int capacity = 0;  ///< vehicle records: traffic.vehicles on closed networks, 1024 on the merge
  /// Leader and follower search along each vehicle's route up to this distance, with x / L the
  /// fraction of its route driven (a user's network); 0 = the benchmarks' search and x.
  double lookahead_m = 0.0;
  bool teleports = false;          ///< SUMO may teleport (a user's network); else disabled
  /// A collision ends the episode (the benchmarks, which check junctions and keep colliding
  /// vehicles in place); else SUMO resolves it by its own rules (a user's network: the colliding
  /// vehicles are teleported, a CAV among them leaves its slot) and it is only counted.
  bool collisions_end_episode = true;
  bool cavs_change_lanes = false;  ///< SUMO changes the CAVs' lanes (else they keep theirs)
  bool ring_length_range = false;  ///< a ring whose length is drawn per episode
  long ring_length_min_m = 0, ring_length_max_m = 0;  ///< the integer lengths it may draw
};

struct ScenarioEntry;  // cavg/scenario/registry.hpp

class CompiledScenario {
 public:
  /// Compiles cfg's scenario into `work_dir` (one sub-directory per network: <name>, or
  /// ring_L<length> on the ring). Errors of the builders, netconvert and the layout reader pass
  /// through; RuntimeError when a closed network has more initial vehicles than records.
  CompiledScenario(const Config& cfg, const std::string& work_dir);
  ~CompiledScenario();
  CompiledScenario(const CompiledScenario&) = delete;
  CompiledScenario& operator=(const CompiledScenario&) = delete;

  const ScenarioFacts& facts() const { return facts_; }
  /// The network compiled by the constructor (a length range: the ring of length max).
  const CompiledNetwork& network() const { return *first_; }
  /// The ring of integer length `length_m` (compiled on first use, a scenario whose facts have
  /// ring_length_range); on the other scenarios and a fixed ring, network().
  const CompiledNetwork& ring_network(long length_m) const;

 private:
  const CompiledNetwork& compile(long key) const;

  Config cfg_;
  std::string work_dir_;
  const ScenarioEntry* entry_ = nullptr;
  ScenarioFacts facts_;
  mutable std::map<long, CompiledNetwork> nets_;  ///< by ring length (m); fixed networks: key 0
  const CompiledNetwork* first_ = nullptr;
};

}  // namespace cavg::scenario
