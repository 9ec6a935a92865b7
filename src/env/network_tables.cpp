// The tables SumoMultiAgentEnv keeps of the current network: edges, lanes, loop routes, and
// whether the ring's lanes tile the lap (which lets the leader search go by position).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <unordered_map>

#include "cavg/common/error.hpp"
#include "cavg/env/sumo_env.hpp"

namespace cavg::env {

// Edge and lane tables of the current network, its loop routes, and whether every edge has one
// lane.
void SumoMultiAgentEnv::build_tables() {
  edges_.clear();
  lanes_.clear();
  lane_index_.clear();
  loop_route_ids_.clear();
  std::unordered_map<std::string, int> edge_of;
  auto edge_idx = [&](const std::string& eid) {
    auto e = edge_of.find(eid);
    if (e != edge_of.end()) return e->second;
    EdgeInfo info;
    info.id = eid;
    auto off = layout_.edge_offset_m.find(eid);
    info.offset_m = off != layout_.edge_offset_m.end() ? off->second : 0.0;
    edges_.push_back(info);
    edge_of.emplace(eid, static_cast<int>(edges_.size()) - 1);
    return static_cast<int>(edges_.size()) - 1;
  };
  for (const auto& [lane_id, len] : layout_.lane_length_m) {
    const size_t us = lane_id.rfind('_');
    const std::string eid = us == std::string::npos ? lane_id : lane_id.substr(0, us);
    LaneInfo li;
    li.edge = edge_idx(eid);
    li.lane = us == std::string::npos ? 0 : std::atoi(lane_id.c_str() + us + 1);
    li.internal = !lane_id.empty() && lane_id[0] == ':';
    li.length_m = len;
    lanes_.push_back(li);
    lane_index_.emplace(lane_id, static_cast<int>(lanes_.size()) - 1);
  }
  if (spec_.closed) {
    std::unordered_map<std::string, const scenario::RouteSpec*> route_of;
    for (const auto& r : spec_.routes) route_of.emplace(r.id, &r);
    for (const auto& [eid, rid] : spec_.loop_route_of_edge) {
      const int e = edge_idx(eid);
      auto r = route_of.find(rid);
      if (r == route_of.end() || r->second->edges.empty())
        throw RuntimeError("scenario '" + spec_.name + "': loop route '" + rid + "' of edge '" +
                           eid + "' is missing");
      loop_route_ids_.push_back(rid);
      edges_[e].loop_route = static_cast<int>(loop_route_ids_.size()) - 1;
      edges_[e].loop_last_edge = edge_idx(r->second->edges.back());
    }
  }
  // Single-lane edges: a vehicle leaves its lane only by driving off its end.
  std::vector<int> lanes_per_edge(edges_.size(), 0);
  for (const LaneInfo& li : lanes_) ++lanes_per_edge[li.edge];
  single_lane_edges_ = !lanes_.empty() && std::all_of(lanes_per_edge.begin(), lanes_per_edge.end(),
                                                      [](int n) { return n <= 1; });
}

// Ordered loop (the ring): the lanes, laid end to end by their offsets, cover
// [0, total_length_m) exactly once, so the order of the vehicles along the lap is the order of
// SUMO's lane continuation. Not the figure eight: at its crossing SUMO's getLeader also reports
// vehicles on the crossing lanes, which no order along the lap reproduces.
bool SumoMultiAgentEnv::tiles_the_lap() const {
  if (!(cfg_.scenario.name == ScenarioName::kRing && spec_.closed && single_lane_edges_ &&
        layout_.total_length_m > 0.0))
    return false;
  std::vector<std::pair<double, double>> spans;  // (offset, length)
  for (const LaneInfo& li : lanes_) spans.emplace_back(edges_[li.edge].offset_m, li.length_m);
  std::sort(spans.begin(), spans.end());
  constexpr double kTolM = 1e-6;
  bool tiles = std::abs(spans.front().first) <= kTolM;
  for (size_t k = 1; k < spans.size() && tiles; ++k)
    tiles = std::abs(spans[k - 1].first + spans[k - 1].second - spans[k].first) <= kTolM;
  return tiles &&
         std::abs(spans.back().first + spans.back().second - layout_.total_length_m) <= kTolM;
}

}  // namespace cavg::env
