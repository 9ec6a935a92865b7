// The compiled scenario: the networks of cfg's scenario (files, layout, tables) and its facts.
#include "cavg/scenario/compiled.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "cavg/common/error.hpp"
#include "cavg/scenario/registry.hpp"

namespace cavg::scenario {

namespace {

// The lanes, laid end to end by their edges' offsets, cover [0, total_length_m) exactly once.
bool tiles_the_lap(const CompiledNetwork& net) {
  if (!(net.spec.closed && net.single_lane_edges && net.layout.total_length_m > 0.0)) return false;
  std::vector<std::pair<double, double>> spans;  // (offset, length)
  for (const LaneInfo& li : net.lanes) spans.emplace_back(net.edges[li.edge].offset_m, li.length_m);
  std::sort(spans.begin(), spans.end());
  constexpr double kTolM = 1e-6;
  bool tiles = std::abs(spans.front().first) <= kTolM;
  for (size_t k = 1; k < spans.size() && tiles; ++k)
    tiles = std::abs(spans[k - 1].first + spans[k - 1].second - spans[k].first) <= kTolM;
  return tiles &&
         std::abs(spans.back().first + spans.back().second - net.layout.total_length_m) <= kTolM;
}

}  // namespace

// The tables of `net` (edges, lanes, loop routes, type lengths, single_lane_edges,
// ordered_loop) from its spec and layout; `ring` says whether the network is the ring.
void build_network_tables(CompiledNetwork& net, bool ring) {
  const ScenarioSpec& spec = net.spec;
  net.edges.clear();
  net.lanes.clear();
  net.lane_index.clear();
  net.loop_route_ids.clear();
  std::unordered_map<std::string, int> edge_of;
  auto edge_idx = [&](const std::string& eid) {
    auto e = edge_of.find(eid);
    if (e != edge_of.end()) return e->second;
    EdgeInfo info;
    info.id = eid;
    auto off = net.layout.edge_offset_m.find(eid);
    info.offset_m = off != net.layout.edge_offset_m.end() ? off->second : 0.0;
    net.edges.push_back(info);
    edge_of.emplace(eid, static_cast<int>(net.edges.size()) - 1);
    return static_cast<int>(net.edges.size()) - 1;
  };
  for (const auto& [lane_id, len] : net.layout.lane_length_m) {
    const size_t us = lane_id.rfind('_');
    const std::string eid = us == std::string::npos ? lane_id : lane_id.substr(0, us);
    LaneInfo li;
    li.edge = edge_idx(eid);
    li.lane = us == std::string::npos ? 0 : std::atoi(lane_id.c_str() + us + 1);
    li.internal = !lane_id.empty() && lane_id[0] == ':';
    li.length_m = len;
    net.lanes.push_back(li);
    net.lane_index.emplace(lane_id, static_cast<int>(net.lanes.size()) - 1);
  }
  if (spec.closed) {
    std::unordered_map<std::string, const RouteSpec*> route_of;
    for (const auto& r : spec.routes) route_of.emplace(r.id, &r);
    for (const auto& [eid, rid] : spec.loop_route_of_edge) {
      const int e = edge_idx(eid);
      auto r = route_of.find(rid);
      if (r == route_of.end() || r->second->edges.empty())
        throw RuntimeError("scenario '" + spec.name + "': loop route '" + rid + "' of edge '" +
                           eid + "' is missing");
      net.loop_route_ids.push_back(rid);
      net.edges[e].loop_route = static_cast<int>(net.loop_route_ids.size()) - 1;
      net.edges[e].loop_last_edge = edge_idx(r->second->edges.back());
    }
  }
  // Single-lane edges: a vehicle leaves its lane only by driving off its end.
  std::vector<int> lanes_per_edge(net.edges.size(), 0);
  for (const LaneInfo& li : net.lanes) ++lanes_per_edge[li.edge];
  net.single_lane_edges =
      !net.lanes.empty() && std::all_of(lanes_per_edge.begin(), lanes_per_edge.end(),
                                        [](int n) { return n <= 1; });
  net.ordered_loop = ring && tiles_the_lap(net);
  net.type_length_m.clear();
  for (const auto& t : spec.vtypes) net.type_length_m[t.id] = t.length_m;
}

CompiledNetwork compile_generated(const Config& cfg, ScenarioSpec spec, const std::string& work_dir,
                                  const std::string& dir_name, bool ordered_ring) {
  CompiledNetwork net;
  net.spec = std::move(spec);
  const std::string dir = (std::filesystem::path(work_dir) / dir_name).string();
  std::filesystem::create_directories(dir);
  WriteOptions wo;
  wo.net_dir = dir;
  wo.netconvert = cfg.sumo.netconvert;
  wo.netconvert_timeout_s = cfg.sumo.netconvert_timeout_s;
  wo.config_source = cfg.source;
  net.files = write_scenario(net.spec, wo);
  net.layout = read_layout(net.files.net_xml, net.spec);
  build_network_tables(net, ordered_ring);
  return net;
}

CompiledScenario::CompiledScenario(const Config& cfg, const std::string& work_dir)
    : cfg_(cfg), work_dir_(work_dir), entry_(&scenario_entry(cfg)) {
  facts_.name = cfg.scenario.name;
  facts_.open = entry_->config.open;
  facts_.human_speed_mode = cfg.human.speed_mode;
  facts_.cav_speed_mode = cfg.traffic.cav_speed_mode;
  facts_.capacity = std::max(cfg.traffic.vehicles, 1);
  entry_->facts(cfg, facts_);
  first_ = &compile(entry_->first_key(cfg));
  facts_.closed = first_->spec.closed;
  if (!(facts_.speed_limit_mps > 0.0)) facts_.speed_limit_mps = first_->max_lane_speed_mps;
  if (!(facts_.speed_limit_mps > 0.0))
    throw InputError(first_->files.net_xml + ": no lane with a speed limit > 0");
  facts_.max_speed_mps = std::max(facts_.max_speed_mps, facts_.speed_limit_mps);
  for (const auto& t : first_->spec.vtypes)
    facts_.max_speed_mps = std::max(facts_.max_speed_mps, t.max_speed_mps);
}

CompiledScenario::~CompiledScenario() = default;

const CompiledNetwork& CompiledScenario::ring_network(long length_m) const {
  if (!facts_.ring_length_range) return *first_;
  return compile(length_m);
}

const CompiledNetwork& CompiledScenario::compile(long key) const {
  auto it = nets_.find(key);
  if (it != nets_.end()) return it->second;
  CompiledNetwork net = entry_->compile(cfg_, key, work_dir_);
  if (net.spec.closed && static_cast<int>(net.spec.vehicles.size()) > facts_.capacity)
    throw RuntimeError("scenario has more initial vehicles than traffic.vehicles");
  return nets_.emplace(key, std::move(net)).first->second;
}

}  // namespace cavg::scenario
