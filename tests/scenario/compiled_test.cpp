// The compiled scenario (runs netconvert): the facts of each scenario, the tables of its network,
// and the ring length range compiled per length on first use.
#include "cavg/scenario/compiled.hpp"

#include <filesystem>

#include "test_util.hpp"

namespace cavg::scenario {
namespace {

using testing::eight_config;
using testing::merge_config;
using testing::ring_config;
using testing::TempDir;

TEST(CompiledScenario, RingFactsAndTables) {
  TempDir dir;
  Config cfg = ring_config();
  cfg.scenario.ring.length_min_m = cfg.scenario.ring.length_max_m = 230.0;
  const CompiledScenario c(cfg, dir.str());
  const ScenarioFacts& f = c.facts();
  EXPECT_TRUE(f.closed);
  EXPECT_FALSE(f.multi_lane);
  EXPECT_FALSE(f.ring_length_range);
  EXPECT_EQ(f.capacity, 22);
  EXPECT_EQ(f.speed_limit_mps, cfg.scenario.ring.speed_limit_mps);
  EXPECT_GE(f.max_speed_mps, f.speed_limit_mps);
  const CompiledNetwork& n = c.network();
  EXPECT_EQ(n.ring_length_m, 230.0);
  EXPECT_NEAR(n.layout.total_length_m, 230.4, 1e-9);
  EXPECT_TRUE(n.single_lane_edges);
  EXPECT_TRUE(n.ordered_loop);
  EXPECT_TRUE(std::filesystem::exists(n.files.sumocfg));
  // Four normal and four junction lanes; every normal edge has its loop route.
  ASSERT_EQ(n.lanes.size(), 8u);
  EXPECT_EQ(n.lane_index.size(), 8u);
  int internal = 0;
  for (const LaneInfo& li : n.lanes) internal += li.internal;
  EXPECT_EQ(internal, 4);
  EXPECT_EQ(n.loop_route_ids.size(), 4u);
  const EdgeInfo& bottom = n.edges[n.lanes[n.lane_index.at("bottom_0")].edge];
  EXPECT_EQ(bottom.id, "bottom");
  EXPECT_EQ(n.loop_route_ids[bottom.loop_route], "loop_bottom");
  EXPECT_EQ(n.edges[bottom.loop_last_edge].id, "left");
  EXPECT_EQ(n.type_length_m.at("cav"), 5.0);
  EXPECT_EQ(&c.ring_network(230), &n) << "a fixed ring is its one network";
}

TEST(CompiledScenario, RingLengthRangeCompilesEachLengthOnce) {
  TempDir dir;
  Config cfg = ring_config();
  cfg.scenario.ring.length_min_m = 220.5;
  cfg.scenario.ring.length_max_m = 260.0;
  const CompiledScenario c(cfg, dir.str());
  EXPECT_TRUE(c.facts().ring_length_range);
  EXPECT_EQ(c.facts().ring_length_min_m, 221);
  EXPECT_EQ(c.facts().ring_length_max_m, 260);
  EXPECT_EQ(c.network().ring_length_m, 260.0);
  EXPECT_FALSE(std::filesystem::exists(dir.str("ring_L240")));
  const CompiledNetwork& n = c.ring_network(240);
  EXPECT_EQ(n.ring_length_m, 240.0);
  EXPECT_NEAR(n.layout.total_length_m, 240.4, 1e-9);
  EXPECT_TRUE(std::filesystem::exists(dir.str("ring_L240")));
  EXPECT_EQ(&c.ring_network(240), &n);
}

TEST(CompiledScenario, FigureEightIsNotAnOrderedLoop) {
  TempDir dir;
  const CompiledScenario c(eight_config(), dir.str());
  EXPECT_TRUE(c.facts().closed);
  EXPECT_FALSE(c.network().ordered_loop);
  EXPECT_EQ(c.network().ring_length_m, 0.0);
  EXPECT_EQ(c.facts().speed_limit_mps, eight_config().scenario.figure_eight.speed_limit_mps);
}

TEST(CompiledScenario, MergeIsOpenWithAFixedCapacity) {
  TempDir dir;
  const CompiledScenario c(merge_config(), dir.str());
  EXPECT_FALSE(c.facts().closed);
  EXPECT_EQ(c.facts().capacity, 1024);
  EXPECT_FALSE(c.network().ordered_loop);
  EXPECT_TRUE(c.network().loop_route_ids.empty());
  EXPECT_EQ(&c.ring_network(230), &c.network());
}

}  // namespace
}  // namespace cavg::scenario
