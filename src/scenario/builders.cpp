// Builders of the ring, figure-eight and merge scenarios (scenarios.md sections 2-4) as pure data.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "cavg/common/error.hpp"
#include "cavg/scenario/scenario.hpp"

namespace cavg::scenario {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kArcPoints = 40;  // points of every curved edge shape, endpoints included
constexpr double kVehicleLength_m = 5.0;

void require(bool ok, const Config& cfg, const std::string& key, const std::string& msg) {
  if (!ok) throw ConfigError(cfg.source.empty() ? "config" : cfg.source, key, msg);
}

/// `kArcPoints` points on the circle (cx, cy, radius) from angle t0 to t1 (radians, linear).
std::vector<Point> arc(double cx, double cy, double radius, double t0, double t1) {
  std::vector<Point> pts;
  pts.reserve(kArcPoints);
  for (int i = 0; i < kArcPoints; ++i) {
    const double t = t0 + (t1 - t0) * static_cast<double>(i) / (kArcPoints - 1);
    pts.push_back({cx + radius * std::cos(t), cy + radius * std::sin(t)});
  }
  return pts;
}

std::vector<VehicleTypeSpec> make_vtypes(const Config& cfg, double max_speed_mps) {
  const HumanVTypeConfig& vt = cfg.human.vtype;
  VehicleTypeSpec human;
  human.id = "human";
  human.accel_mps2 = vt.accel_mps2;
  human.decel_mps2 = vt.decel_mps2;
  human.tau_s = vt.tau_s;
  human.min_gap_m = vt.min_gap_m;
  human.speed_dev = vt.speed_dev;
  human.sigma = vt.sigma;
  human.car_follow_model = to_string(vt.car_follow_model);
  human.length_m = kVehicleLength_m;
  human.max_speed_mps = max_speed_mps;
  human.color = "1,1,1";
  VehicleTypeSpec cav = human;
  cav.id = "cav";
  // SUMO's safe-speed filter keeps a CAV at least minGap behind its leader. With the ring's
  // minGap 0 a policy pressing forward ends up touching the leader within floating-point error
  // (a collision at gap -0.001 m), so CAVs keep a physical buffer of traffic.cav_min_gap_m.
  cav.min_gap_m = std::max(vt.min_gap_m, cfg.traffic.cav_min_gap_m);
  cav.speed_dev = 0.0;  // every CAV drives to the same speed limit
  cav.color = "1,0,0";
  return {human, cav};
}

/// Loop routes "loop_<edge>": from each edge twice round the cycle `cycle`.
void add_loop_routes(ScenarioSpec& spec, const std::vector<std::string>& cycle) {
  const size_t n = cycle.size();
  for (size_t s = 0; s < n; ++s) {
    RouteSpec r;
    r.id = "loop_" + cycle[s];
    for (size_t i = 0; i < 2 * n; ++i) r.edges.push_back(cycle[(s + i) % n]);
    spec.loop_route_of_edge[cycle[s]] = r.id;
    spec.routes.push_back(std::move(r));
  }
}

/// Places cfg.traffic.vehicles vehicles uniformly along spec.route_edges (closed network), starting
/// at position 0 of the first edge, with the CAVs at cav_indices().
void place_vehicles(ScenarioSpec& spec, const Config& cfg, int lanes, const std::string& len_key) {
  const int n = cfg.traffic.vehicles;
  require(n >= 1, cfg, "traffic.vehicles", "must be at least 1 on a closed network");
  require(cfg.traffic.penetration >= 0.0 && cfg.traffic.penetration <= 1.0, cfg,
          "traffic.penetration", "must be in [0, 1]");
  const double spacing_m = spec.nominal_length_m / n;
  // Vehicles on the same lane are `lanes` slots apart.
  require(spacing_m * lanes > kVehicleLength_m, cfg, len_key,
          "network too short for traffic.vehicles vehicles of 5 m");
  const int n_cav = cav_count(n, cfg.traffic.penetration);
  const std::vector<int> cav_idx = cav_indices(n, n_cav);
  std::vector<bool> is_cav(n, false);
  for (int k : cav_idx) is_cav[k] = true;

  std::vector<double> edge_len;
  for (const std::string& e : spec.route_edges)
    for (const EdgeSpec& es : spec.edges)
      if (es.id == e) edge_len.push_back(es.length_m);

  int n_human = 0, n_cav_seen = 0;
  for (int k = 0; k < n; ++k) {
    double d = spacing_m * k;
    size_t ei = 0;
    while (ei + 1 < edge_len.size() && d >= edge_len[ei] - 1e-9) {
      d -= edge_len[ei];
      ++ei;
    }
    InitialVehicle v;
    v.cav = is_cav[k];
    v.type_id = v.cav ? "cav" : "human";
    v.id = v.cav ? "cav_" + std::to_string(n_cav_seen++) : "human_" + std::to_string(n_human++);
    v.edge = spec.route_edges[ei];
    v.route_id = spec.loop_route_of_edge.at(v.edge);
    v.lane = k % lanes;
    v.pos_m = std::max(d, 0.0);
    v.speed_mps = 0.0;
    spec.vehicles.push_back(std::move(v));
  }
}

}  // namespace

int cav_count(int vehicles, double penetration) {
  return static_cast<int>(std::lround(penetration * vehicles));
}

std::vector<int> cav_indices(int vehicles, int n_cav) {
  if (n_cav < 0 || n_cav > vehicles)
    throw RuntimeError("cav_indices: n_cav " + std::to_string(n_cav) + " not in [0, " +
                       std::to_string(vehicles) + "]");
  std::vector<int> idx;
  idx.reserve(n_cav);
  for (int k = 0; k < n_cav; ++k)
    idx.push_back(static_cast<int>(static_cast<long long>(k) * vehicles / n_cav));
  return idx;
}

ScenarioSpec build_ring(const Config& cfg, double ring_length_m) {
  const RingConfig& rc = cfg.scenario.ring;
  require(ring_length_m > 0.0 && std::isfinite(ring_length_m), cfg, "scenario.ring.length_m",
          "must be positive");
  require(rc.lanes >= 1, cfg, "scenario.ring.lanes", "must be at least 1");
  require(rc.speed_limit_mps > 0.0, cfg, "scenario.ring.speed_limit_mps", "must be positive");

  ScenarioSpec spec;
  spec.name = "ring";
  spec.closed = true;
  const double r = ring_length_m / (2.0 * kPi);
  spec.nodes = {{"bottom", 0.0, -r}, {"right", r, 0.0}, {"top", 0.0, r}, {"left", -r, 0.0}};
  // Edge i runs counter-clockwise from node i to node i+1, the arc from angle -pi/2 + i*pi/2.
  const char* ids[4] = {"bottom", "right", "top", "left"};
  for (int i = 0; i < 4; ++i) {
    EdgeSpec e;
    e.id = ids[i];
    e.from = ids[i];
    e.to = ids[(i + 1) % 4];
    e.lanes = rc.lanes;
    e.speed_mps = rc.speed_limit_mps;
    e.length_m = ring_length_m / 4.0;
    const double t0 = -kPi / 2.0 + i * kPi / 2.0;
    e.shape = arc(0.0, 0.0, r, t0, t0 + kPi / 2.0);
    spec.edges.push_back(std::move(e));
    spec.route_edges.push_back(ids[i]);
  }
  spec.nominal_length_m = ring_length_m;
  spec.vtypes = make_vtypes(cfg, rc.speed_limit_mps);
  add_loop_routes(spec, spec.route_edges);
  place_vehicles(spec, cfg, rc.lanes, "scenario.ring.length_m");
  return spec;
}

ScenarioSpec build_figure_eight(const Config& cfg) {
  const FigureEightConfig& fc = cfg.scenario.figure_eight;
  require(fc.radius_m > 0.0, cfg, "scenario.figure_eight.radius_m", "must be positive");
  require(fc.lanes >= 1, cfg, "scenario.figure_eight.lanes", "must be at least 1");
  require(fc.speed_limit_mps > 0.0, cfg, "scenario.figure_eight.speed_limit_mps",
          "must be positive");
  const double r = fc.radius_m;
  const int lanes = fc.lanes;

  ScenarioSpec spec;
  spec.name = "figure_eight";
  spec.closed = true;
  NodeSpec center{"center", 0.0, 0.0, "priority", (2.9 + 3.3 * lanes) / 2.0};
  spec.nodes = {center, {"right", r, 0.0}, {"top", 0.0, r}, {"left", -r, 0.0}, {"bottom", 0.0, -r}};
  auto straight = [&](const char* id, const char* from, const char* to, int priority) {
    return EdgeSpec{.id = id, .from = from, .to = to, .lanes = lanes,
                    .speed_mps = fc.speed_limit_mps, .priority = priority, .length_m = r, .shape = {}};
  };
  const double ring_len_m = 3.0 * kPi * r / 2.0;
  // upper_ring: circle about (r, r), clockwise from top (angle pi) to right (angle -pi/2);
  // lower_ring: circle about (-r, -r), counter-clockwise from left (pi/2) to bottom (2 pi).
  EdgeSpec upper;
  upper.id = "upper_ring";
  upper.from = "top";
  upper.to = "right";
  upper.lanes = lanes;
  upper.speed_mps = fc.speed_limit_mps;
  upper.length_m = ring_len_m;
  upper.shape = arc(r, r, r, kPi, -kPi / 2.0);
  EdgeSpec lower = upper;
  lower.id = "lower_ring";
  lower.from = "left";
  lower.to = "bottom";
  lower.shape = arc(-r, -r, r, kPi / 2.0, 2.0 * kPi);
  spec.edges = {
      straight("bottom", "bottom", "center", 78), straight("top", "center", "top", 78),   upper,
      straight("right", "right", "center", 46),   straight("left", "center", "left", 46), lower};
  for (int i = 0; i < lanes; ++i) {
    spec.connections.push_back({"bottom", "top", i, i});
    spec.connections.push_back({"right", "left", i, i});
  }
  spec.route_edges = {"bottom", "top", "upper_ring", "right", "left", "lower_ring"};
  spec.nominal_length_m = 4.0 * r + 2.0 * ring_len_m;
  spec.vtypes = make_vtypes(cfg, fc.speed_limit_mps);
  add_loop_routes(spec, spec.route_edges);
  place_vehicles(spec, cfg, lanes, "scenario.figure_eight.radius_m");
  return spec;
}

namespace {

// The merge's inflows: humans and CAVs on the highway (traffic.penetration of them CAVs) and
// humans on the ramp, each a flow of its own when its rate is positive.
void add_merge_flows(ScenarioSpec& spec, const Config& cfg) {
  const MergeConfig& m = cfg.scenario.merge;
  const double pr = cfg.traffic.penetration;
  auto flow = [](const char* id, const char* type, const char* route, double vph, double v0) {
    FlowSpec f;
    f.id = id;
    f.type_id = type;
    f.route_id = route;
    f.vehs_per_hour = vph;
    f.depart_lane = "free";
    f.depart_speed_mps = v0;
    return f;
  };
  const double human_vph = (1.0 - pr) * m.inflow_vph, cav_vph = pr * m.inflow_vph;
  if (human_vph > 0.0)
    spec.flows.push_back(
        flow("flow_human", "human", "highway", human_vph, m.highway_depart_speed_mps));
  if (cav_vph > 0.0)
    spec.flows.push_back(flow("flow_cav", "cav", "highway", cav_vph, m.highway_depart_speed_mps));
  if (m.ramp_inflow_vph > 0.0)
    spec.flows.push_back(
        flow("flow_ramp", "human", "ramp", m.ramp_inflow_vph, m.ramp_depart_speed_mps));
}

}  // namespace

ScenarioSpec build_merge(const Config& cfg) {
  const MergeConfig& m = cfg.scenario.merge;
  require(m.inflow_vph >= 0.0, cfg, "scenario.merge.inflow_vph", "must be >= 0");
  require(m.ramp_inflow_vph >= 0.0, cfg, "scenario.merge.ramp_inflow_vph", "must be >= 0");
  require(m.highway_lanes >= 1, cfg, "scenario.merge.highway_lanes", "must be at least 1");
  require(m.merge_lanes >= 1, cfg, "scenario.merge.merge_lanes", "must be at least 1");
  require(m.speed_limit_mps > 0.0, cfg, "scenario.merge.speed_limit_mps", "must be positive");
  require(cfg.traffic.penetration >= 0.0 && cfg.traffic.penetration <= 1.0, cfg,
          "traffic.penetration", "must be in [0, 1]");
  const double angle = kPi / 4.0;  // the ramp joins at 45 degrees

  ScenarioSpec spec;
  spec.name = "merge";
  spec.closed = false;
  const double pre = m.premerge_length_m;
  const double ramp_far = m.merge_length_m + m.ramp_inflow_length_m;
  spec.nodes = {
      {"inflow_highway", -m.inflow_length_m, 0.0},
      {"left", 0.0, 0.0},
      {"center", pre, 0.0, "priority", 10.0},
      {"right", pre + m.postmerge_length_m, 0.0},
      {"inflow_merge", pre - ramp_far * std::cos(angle), -ramp_far * std::sin(angle)},
      {"bottom", pre - m.merge_length_m * std::cos(angle), -m.merge_length_m * std::sin(angle)}};
  // Highway edges priority 1, ramp edges 2: the ramp connection is major (see the header).
  auto edge = [&](const char* id, const char* from, const char* to, double len_m, int lanes,
                  int priority) {
    return EdgeSpec{.id = id, .from = from, .to = to, .lanes = lanes,
                    .speed_mps = m.speed_limit_mps, .priority = priority, .length_m = len_m,
                    .shape = {}};
  };
  spec.edges = {
      edge("inflow_highway", "inflow_highway", "left", m.inflow_length_m, m.highway_lanes, 1),
      edge("left", "left", "center", pre, m.highway_lanes, 1),
      edge("inflow_merge", "inflow_merge", "bottom", m.ramp_inflow_length_m, m.merge_lanes, 2),
      edge("bottom", "bottom", "center", m.merge_length_m, m.merge_lanes, 2),
      edge("center", "center", "right", m.postmerge_length_m, m.highway_lanes, 1)};
  spec.route_edges = {"inflow_highway", "left", "center"};
  spec.routes = {{"highway", {"inflow_highway", "left", "center"}},
                 {"ramp", {"inflow_merge", "bottom", "center"}}};
  spec.nominal_length_m = m.inflow_length_m + pre + m.postmerge_length_m;
  spec.vtypes = make_vtypes(cfg, m.speed_limit_mps);
  add_merge_flows(spec, cfg);
  return spec;
}

}  // namespace cavg::scenario
