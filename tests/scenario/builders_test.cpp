// Pure-data builder tests (no netconvert): CAV counts and placement, vehicle positions, routes,
// flows split by penetration.
#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "cavg/common/error.hpp"
#include "cavg/scenario/scenario.hpp"
#include "test_util.hpp"

namespace cavg::scenario {
namespace {

using testing::eight_config;
using testing::merge_config;
using testing::ring_config;

TEST(CavCount, PaperPenetrations) {
  EXPECT_EQ(cav_count(22, 0.18), 4);
  EXPECT_EQ(cav_count(22, 0.55), 12);
  EXPECT_EQ(cav_count(22, 0.77), 17);
  EXPECT_EQ(cav_count(14, 0.5), 7);
  EXPECT_EQ(cav_count(22, 0.0), 0);
  EXPECT_EQ(cav_count(22, 1.0), 22);
}

TEST(CavIndices, EvenlySpreadInPlatoon) {
  EXPECT_EQ(cav_indices(22, 4), (std::vector<int>{0, 5, 11, 16}));
  EXPECT_EQ(cav_indices(22, 12), (std::vector<int>{0, 1, 3, 5, 7, 9, 11, 12, 14, 16, 18, 20}));
  EXPECT_EQ(cav_indices(22, 17),
            (std::vector<int>{0, 1, 2, 3, 5, 6, 7, 9, 10, 11, 12, 14, 15, 16, 18, 19, 20}));
  EXPECT_EQ(cav_indices(14, 7), (std::vector<int>{0, 2, 4, 6, 8, 10, 12}));
  EXPECT_TRUE(cav_indices(22, 0).empty());
  EXPECT_THROW(cav_indices(5, 6), RuntimeError);
}

TEST(RingBuilder, GeometryAndLoopRoutes) {
  const ScenarioSpec s = build_ring(ring_config(), 230.0);
  EXPECT_EQ(s.name, "ring");
  EXPECT_TRUE(s.closed);
  ASSERT_EQ(s.nodes.size(), 4u);
  const double r = 230.0 / (2.0 * std::numbers::pi);
  EXPECT_EQ(s.nodes[0].id, "bottom");
  EXPECT_DOUBLE_EQ(s.nodes[0].y, -r);
  EXPECT_DOUBLE_EQ(s.nodes[1].x, r);
  ASSERT_EQ(s.edges.size(), 4u);
  for (const EdgeSpec& e : s.edges) {
    EXPECT_DOUBLE_EQ(e.length_m, 57.5);
    ASSERT_EQ(e.shape.size(), 40u);
    for (const Point& p : e.shape) EXPECT_NEAR(std::hypot(p.x, p.y), r, 1e-9);
    EXPECT_EQ(e.lanes, 1);
    EXPECT_DOUBLE_EQ(e.speed_mps, 30.0);
  }
  // Edge bottom runs from the bottom node to the right node.
  EXPECT_NEAR(s.edges[0].shape.front().y, -r, 1e-9);
  EXPECT_NEAR(s.edges[0].shape.back().x, r, 1e-9);
  EXPECT_EQ(s.route_edges, (std::vector<std::string>{"bottom", "right", "top", "left"}));
  EXPECT_DOUBLE_EQ(s.nominal_length_m, 230.0);
  EXPECT_EQ(s.loop_route_of_edge.at("top"), "loop_top");
  const RouteSpec* loop_top = nullptr;
  for (const RouteSpec& rt : s.routes)
    if (rt.id == "loop_top") loop_top = &rt;
  ASSERT_NE(loop_top, nullptr);
  EXPECT_EQ(loop_top->edges, (std::vector<std::string>{"top", "left", "bottom", "right", "top",
                                                       "left", "bottom", "right"}));
  // vTypes: minGap 0 for humans on the ring, CAVs keep traffic.cav_min_gap_m (1 m), IDM, 5 m.
  ASSERT_EQ(s.vtypes.size(), 2u);
  for (const VehicleTypeSpec& t : s.vtypes) {
    EXPECT_DOUBLE_EQ(t.min_gap_m, t.id == "cav" ? 1.0 : 0.0) << t.id;
    EXPECT_DOUBLE_EQ(t.accel_mps2, 1.0);
    EXPECT_DOUBLE_EQ(t.decel_mps2, 1.5);
    EXPECT_DOUBLE_EQ(t.length_m, 5.0);
    EXPECT_EQ(t.car_follow_model, "IDM");
  }
  EXPECT_TRUE(s.flows.empty());
}

TEST(RingBuilder, VehiclesUniformAndCavsPlaced) {
  const double pens[3] = {0.18, 0.55, 0.77};
  const int counts[3] = {4, 12, 17};
  for (int v = 0; v < 3; ++v) {
    const ScenarioSpec s = build_ring(ring_config(pens[v]), 230.0);
    ASSERT_EQ(s.vehicles.size(), 22u);
    const std::vector<int> idx = cav_indices(22, counts[v]);
    int n_cav = 0, n_human = 0;
    for (int k = 0; k < 22; ++k) {
      const InitialVehicle& veh = s.vehicles[k];
      const bool expect_cav = std::find(idx.begin(), idx.end(), k) != idx.end();
      EXPECT_EQ(veh.cav, expect_cav) << "vehicle " << k;
      EXPECT_EQ(veh.type_id, expect_cav ? "cav" : "human");
      EXPECT_EQ(veh.id, expect_cav ? "cav_" + std::to_string(n_cav++)
                                   : "human_" + std::to_string(n_human++));
      // Position along the normal edges: k * L/22.
      const double d = k * 230.0 / 22.0;
      const int edge = static_cast<int>(d / 57.5);
      EXPECT_EQ(veh.edge, s.route_edges[edge]);
      EXPECT_NEAR(veh.pos_m, d - edge * 57.5, 1e-9);
      EXPECT_EQ(veh.route_id, "loop_" + veh.edge);
      EXPECT_EQ(veh.lane, 0);
      EXPECT_DOUBLE_EQ(veh.speed_mps, 0.0);
    }
    EXPECT_EQ(n_cav, counts[v]);
  }
}

TEST(RingBuilder, RejectsRingTooShortForItsVehicles) {
  EXPECT_THROW(build_ring(ring_config(), 100.0), ConfigError);  // 100/22 < 5 m
}

TEST(FigureEightBuilder, GeometryConnectionsVehicles) {
  const ScenarioSpec s = build_figure_eight(eight_config());
  EXPECT_NEAR(s.nominal_length_m, 402.74, 0.005);
  ASSERT_EQ(s.nodes[0].id, "center");
  EXPECT_DOUBLE_EQ(s.nodes[0].radius_m, (2.9 + 3.3) / 2.0);
  std::map<std::string, const EdgeSpec*> by_id;
  for (const EdgeSpec& e : s.edges) by_id[e.id] = &e;
  EXPECT_EQ(by_id.at("bottom")->priority, 78);
  EXPECT_EQ(by_id.at("top")->priority, 78);
  EXPECT_EQ(by_id.at("right")->priority, 46);
  EXPECT_EQ(by_id.at("left")->priority, 46);
  EXPECT_NEAR(by_id.at("upper_ring")->length_m, 141.37, 0.005);
  // Ring shapes: endpoints at the nodes, every point on the circle about (+-r, +-r).
  const EdgeSpec& up = *by_id.at("upper_ring");
  EXPECT_NEAR(up.shape.front().x, 0.0, 1e-9);
  EXPECT_NEAR(up.shape.front().y, 30.0, 1e-9);
  EXPECT_NEAR(up.shape.back().x, 30.0, 1e-9);
  EXPECT_NEAR(up.shape.back().y, 0.0, 1e-9);
  const EdgeSpec& lo = *by_id.at("lower_ring");
  EXPECT_NEAR(lo.shape.front().x, -30.0, 1e-9);
  EXPECT_NEAR(lo.shape.back().y, -30.0, 1e-9);
  for (const Point& p : lo.shape) EXPECT_NEAR(std::hypot(p.x + 30.0, p.y + 30.0), 30.0, 1e-9);
  ASSERT_EQ(s.connections.size(), 2u);
  EXPECT_EQ(s.connections[0].from, "bottom");
  EXPECT_EQ(s.connections[0].to, "top");
  EXPECT_EQ(s.connections[1].from, "right");
  EXPECT_EQ(s.connections[1].to, "left");
  EXPECT_EQ(s.route_edges, (std::vector<std::string>{"bottom", "top", "upper_ring", "right", "left",
                                                     "lower_ring"}));
  ASSERT_EQ(s.vehicles.size(), 14u);
  for (int k = 0; k < 14; ++k) EXPECT_EQ(s.vehicles[k].cav, k % 2 == 0) << k;
  // Vehicle 2 at 2 * 402.74/14 = 57.53 m: past bottom (30) -> top at 27.53 m.
  EXPECT_EQ(s.vehicles[2].edge, "top");
  EXPECT_NEAR(s.vehicles[2].pos_m, 2.0 * s.nominal_length_m / 14.0 - 30.0, 1e-9);
  for (const VehicleTypeSpec& t : s.vtypes) EXPECT_DOUBLE_EQ(t.min_gap_m, 2.5);
}

TEST(FigureEightBuilder, TwoLanesConnectEveryLaneStraight) {
  const ScenarioSpec s = build_figure_eight(eight_config(2));
  ASSERT_EQ(s.connections.size(), 4u);
  for (const ConnectionSpec& c : s.connections) EXPECT_EQ(c.from_lane, c.to_lane);
  EXPECT_DOUBLE_EQ(s.nodes[0].radius_m, (2.9 + 6.6) / 2.0);
  EXPECT_EQ(s.vehicles[1].lane, 1);
  EXPECT_EQ(s.vehicles[2].lane, 0);
}

TEST(MergeBuilder, EdgesRoutesAndFlowsSplitByPenetration) {
  const ScenarioSpec s = build_merge(merge_config(2000.0, 0.25));
  EXPECT_FALSE(s.closed);
  EXPECT_TRUE(s.vehicles.empty());
  std::map<std::string, const EdgeSpec*> by_id;
  for (const EdgeSpec& e : s.edges) by_id[e.id] = &e;
  EXPECT_DOUBLE_EQ(by_id.at("inflow_highway")->length_m, 100.0);
  EXPECT_DOUBLE_EQ(by_id.at("left")->length_m, 500.0);
  EXPECT_DOUBLE_EQ(by_id.at("center")->length_m, 100.0);
  EXPECT_DOUBLE_EQ(by_id.at("inflow_merge")->length_m, 100.0);
  EXPECT_DOUBLE_EQ(by_id.at("bottom")->length_m, 100.0);
  // The ramp is the major road (higher edge priority).
  EXPECT_GT(by_id.at("bottom")->priority, by_id.at("left")->priority);
  EXPECT_GT(by_id.at("inflow_merge")->priority, by_id.at("inflow_highway")->priority);
  // Ramp nodes at 45 degrees below the merge point (500, 0).
  for (const NodeSpec& n : s.nodes) {
    if (n.id == "bottom") {
      EXPECT_NEAR(n.x, 500.0 - 100.0 / std::sqrt(2.0), 1e-9);
      EXPECT_NEAR(n.y, -100.0 / std::sqrt(2.0), 1e-9);
    }
    if (n.id == "center") {
      EXPECT_DOUBLE_EQ(n.radius_m, 10.0);
    }
  }
  ASSERT_EQ(s.flows.size(), 3u);
  EXPECT_EQ(s.flows[0].id, "flow_human");
  EXPECT_DOUBLE_EQ(s.flows[0].vehs_per_hour, 1500.0);
  EXPECT_EQ(s.flows[0].route_id, "highway");
  EXPECT_DOUBLE_EQ(s.flows[0].depart_speed_mps, 10.0);
  EXPECT_EQ(s.flows[1].id, "flow_cav");
  EXPECT_EQ(s.flows[1].type_id, "cav");
  EXPECT_DOUBLE_EQ(s.flows[1].vehs_per_hour, 500.0);
  EXPECT_EQ(s.flows[2].id, "flow_ramp");
  EXPECT_EQ(s.flows[2].type_id, "human");
  EXPECT_EQ(s.flows[2].route_id, "ramp");
  EXPECT_DOUBLE_EQ(s.flows[2].vehs_per_hour, 100.0);
  EXPECT_DOUBLE_EQ(s.flows[2].depart_speed_mps, 7.5);
  for (const FlowSpec& f : s.flows) EXPECT_EQ(f.depart_lane, "free");

  const ScenarioSpec h = build_merge(merge_config(1000.0, 0.0));
  ASSERT_EQ(h.flows.size(), 2u);  // no CAV flow at PR 0
  EXPECT_EQ(h.flows[0].id, "flow_human");
  EXPECT_DOUBLE_EQ(h.flows[0].vehs_per_hour, 1000.0);
  EXPECT_EQ(h.flows[1].id, "flow_ramp");
}

TEST(BuildScenario, DispatchesOnName) {
  EXPECT_EQ(build_scenario(ring_config()).name, "ring");
  EXPECT_EQ(build_scenario(eight_config()).name, "figure_eight");
  EXPECT_EQ(build_scenario(merge_config()).name, "merge");
  Config c = ring_config();
  c.scenario.ring.length_min_m = 240.0;
  c.scenario.ring.length_max_m = 260.0;
  EXPECT_DOUBLE_EQ(build_scenario(c).nominal_length_m, 240.0);
}

}  // namespace
}  // namespace cavg::scenario
