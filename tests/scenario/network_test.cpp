// Tests that run netconvert: lane lengths and offsets read back from the .net.xml, right of way at
// the figure-eight crossing and the merge, determinism, the .rou.xml/.sumocfg contents, errors.
#include <filesystem>

#include "cavg/common/error.hpp"
#include "cavg/scenario/scenario.hpp"
#include "test_util.hpp"

namespace cavg::scenario {
namespace {

using testing::attr_of;
using testing::eight_config;
using testing::line_with;
using testing::merge_config;
using testing::ring_config;
using testing::slurp;
using testing::TempDir;

/// Connection state ("M" major, "m" must yield) of the normal-edge connection from -> to, lane 0.
std::string state_of(const std::string& net, const std::string& from, const std::string& to) {
  const std::string line =
      line_with(net, "<connection from=\"" + from + "\" to=\"" + to + "\" fromLane=\"0\"");
  EXPECT_FALSE(line.empty()) << from << " -> " << to;
  return attr_of(line, "state");
}

TEST(RingNetwork, JunctionLanesAndOffsets) {
  for (double L : {230.0, 260.0}) {
    TempDir dir;
    const ScenarioSpec s = build_ring(ring_config(), L);
    const GeneratedFiles f = write_scenario(s, dir.str(), "netconvert");
    const NetworkLayout lay = read_layout(f.net_xml, s);
    double lanes_total = 0.0;
    for (const auto& [id, len] : lay.lane_length_m) lanes_total += len;
    EXPECT_NEAR(lanes_total, L + 0.4, 1e-9) << "L=" << L;
    EXPECT_EQ(lay.lane_length_m.size(), 8u);
    EXPECT_NEAR(lay.total_length_m, L + 0.4, 1e-9);
    EXPECT_NEAR(lay.edge_offset_m.at("bottom"), 0.0, 1e-9);
    EXPECT_NEAR(lay.edge_offset_m.at("right"), L / 4 + 0.1, 1e-9);
    EXPECT_NEAR(lay.edge_offset_m.at("top"), L / 2 + 0.2, 1e-9);
    EXPECT_NEAR(lay.edge_offset_m.at("left"), 3 * L / 4 + 0.3, 1e-9);
    // The junction lane between bottom and right sits at node "right".
    EXPECT_NEAR(lay.edge_offset_m.at(":right_0"), L / 4, 1e-9);
    EXPECT_NEAR(lay.edge_offset_m.at(":bottom_0"), L + 0.3, 1e-9);
    EXPECT_TRUE(f.con_xml.empty());
  }
}

TEST(FigureEightNetwork, LengthsCrossingAndPriority) {
  TempDir dir;
  const ScenarioSpec s = build_figure_eight(eight_config());
  const GeneratedFiles f = write_scenario(s, dir.str(), "netconvert");
  const NetworkLayout lay = read_layout(f.net_xml, s);
  double normal_m = 0.0;
  int crossings = 0, short_lanes = 0;
  for (const auto& [id, len] : lay.lane_length_m) {
    if (id[0] != ':') {
      normal_m += len;
    } else if (id.rfind(":center_", 0) == 0) {
      ++crossings;
      EXPECT_NEAR(len, 9.40, 0.005) << id;
    } else {
      ++short_lanes;
      EXPECT_NEAR(len, 0.10, 1e-9) << id;
    }
  }
  EXPECT_NEAR(normal_m, 402.74, 1e-9);
  EXPECT_EQ(crossings, 2);
  EXPECT_EQ(short_lanes, 4);
  EXPECT_NEAR(lay.total_length_m, 402.74 + 2 * 9.40 + 0.4, 1e-9);
  // Offsets along bottom, top, upper_ring, right, left, lower_ring.
  EXPECT_NEAR(lay.edge_offset_m.at("top"), 30.0 + 9.40, 1e-9);
  EXPECT_NEAR(lay.edge_offset_m.at("upper_ring"), 30.0 + 9.40 + 30.0 + 0.1, 1e-9);
  EXPECT_NEAR(lay.edge_offset_m.at("right"), 69.5 + 141.37 + 0.1, 1e-9);
  EXPECT_NEAR(lay.edge_offset_m.at("left"), 210.97 + 30.0 + 9.40, 1e-9);
  EXPECT_NEAR(lay.edge_offset_m.at("lower_ring"), 250.37 + 30.0 + 0.1, 1e-9);

  const std::string net = slurp(f.net_xml);
  // Only the two straight movements exist at the center, and bottom->top is the major road.
  EXPECT_EQ(state_of(net, "bottom", "top"), "M");
  EXPECT_EQ(state_of(net, "right", "left"), "m");
  EXPECT_TRUE(line_with(net, "<connection from=\"bottom\" to=\"left\"").empty());
  EXPECT_TRUE(line_with(net, "<connection from=\"right\" to=\"top\"").empty());
  // Junction logic: the right->left request (via :center_0_0, index 0) yields to link 1.
  const std::string via_rl =
      attr_of(line_with(net, "<connection from=\"right\" to=\"left\""), "via");
  const std::string via_bt =
      attr_of(line_with(net, "<connection from=\"bottom\" to=\"top\""), "via");
  const std::string center = line_with(net, "<junction id=\"center\"");
  ASSERT_FALSE(center.empty());
  const std::string int_lanes = attr_of(center, "intLanes");
  const size_t rl_idx = int_lanes.find(via_rl) == 0 ? 0 : 1;
  const size_t bt_idx = 1 - rl_idx;
  const size_t jpos = net.find("<junction id=\"center\"");
  const std::string rl_req =
      line_with(net.substr(jpos), "<request index=\"" + std::to_string(rl_idx));
  const std::string bt_req =
      line_with(net.substr(jpos), "<request index=\"" + std::to_string(bt_idx));
  // response bit string is read right to left: bit j = this link yields to link j.
  const std::string rl_resp = attr_of(rl_req, "response"), bt_resp = attr_of(bt_req, "response");
  ASSERT_EQ(rl_resp.size(), 2u);
  EXPECT_EQ(rl_resp[1 - bt_idx], '1') << "right->left must yield to bottom->top";
  EXPECT_EQ(bt_resp, "00") << "bottom->top yields to nobody (" << via_bt << ")";
}

TEST(FigureEightNetwork, TwoLanes) {
  TempDir dir;
  const ScenarioSpec s = build_figure_eight(eight_config(2));
  const GeneratedFiles f = write_scenario(s, dir.str(), "netconvert");
  const std::string net = slurp(f.net_xml);
  for (int i = 0; i < 2; ++i) {
    const std::string l = std::to_string(i);
    EXPECT_FALSE(line_with(net, "<connection from=\"bottom\" to=\"top\" fromLane=\"" + l +
                                    "\" toLane=\"" + l + "\"")
                     .empty());
    EXPECT_FALSE(line_with(net, "<connection from=\"right\" to=\"left\" fromLane=\"" + l +
                                    "\" toLane=\"" + l + "\"")
                     .empty());
  }
  EXPECT_EQ(state_of(net, "bottom", "top"), "M");
  EXPECT_EQ(state_of(net, "right", "left"), "m");
  const NetworkLayout lay = read_layout(f.net_xml, s);
  double normal_lane0_m = 0.0;
  for (const std::string& e : s.route_edges) normal_lane0_m += lay.edge_length_m.at(e);
  EXPECT_NEAR(normal_lane0_m, 402.74, 1e-9);
  // Every internal edge on the route has an offset (both lanes' junction lanes).
  for (const auto& [lane, len] : lay.lane_length_m)
    if (lane[0] == ':') {
      const std::string edge = lane.substr(0, lane.rfind('_'));
      EXPECT_TRUE(lay.edge_offset_m.count(edge)) << edge;
    }
}

TEST(MergeNetwork, LengthsPinnedPriorityAndRampOffsets) {
  TempDir dir;
  const ScenarioSpec s = build_merge(merge_config());
  const GeneratedFiles f = write_scenario(s, dir.str(), "netconvert");
  const NetworkLayout lay = read_layout(f.net_xml, s);
  EXPECT_DOUBLE_EQ(lay.edge_length_m.at("inflow_highway"), 100.0);
  EXPECT_DOUBLE_EQ(lay.edge_length_m.at("left"), 500.0);
  EXPECT_DOUBLE_EQ(lay.edge_length_m.at("center"), 100.0);
  EXPECT_DOUBLE_EQ(lay.edge_length_m.at("inflow_merge"), 100.0);
  EXPECT_DOUBLE_EQ(lay.edge_length_m.at("bottom"), 100.0);
  const std::string net = slurp(f.net_xml);
  EXPECT_EQ(state_of(net, "bottom", "center"), "M") << "ramp must be major";
  EXPECT_EQ(state_of(net, "left", "center"), "m") << "highway must yield";

  // Highway offsets: inflow_highway 0, left 100 + 0.1, center after the junction lane.
  const std::string via_hw =
      attr_of(line_with(net, "<connection from=\"left\" to=\"center\""), "via");
  const std::string via_ramp =
      attr_of(line_with(net, "<connection from=\"bottom\" to=\"center\""), "via");
  const double hw_junction_m = lay.lane_length_m.at(via_hw);
  const double ramp_junction_m = lay.lane_length_m.at(via_ramp);
  EXPECT_GT(hw_junction_m, 20.0);  // radius-10 junction
  EXPECT_NEAR(lay.edge_offset_m.at("inflow_highway"), 0.0, 1e-9);
  EXPECT_NEAR(lay.edge_offset_m.at("left"), 100.1, 1e-9);
  EXPECT_NEAR(lay.edge_offset_m.at("center"), 600.1 + hw_junction_m, 1e-9);
  EXPECT_NEAR(lay.total_length_m, 700.1 + hw_junction_m, 1e-9);
  // Ramp measured backwards from the start of center.
  const double center_m = lay.edge_offset_m.at("center");
  EXPECT_NEAR(lay.edge_offset_m.at(via_hw.substr(0, via_hw.rfind('_'))), 600.1, 1e-9);
  EXPECT_NEAR(lay.edge_offset_m.at(via_ramp.substr(0, via_ramp.rfind('_'))),
              center_m - ramp_junction_m, 1e-9);
  EXPECT_NEAR(lay.edge_offset_m.at("bottom"), center_m - ramp_junction_m - 100.0, 1e-9);
  EXPECT_NEAR(lay.edge_offset_m.at("inflow_merge"), center_m - ramp_junction_m - 200.1, 1e-9);
}

TEST(MergeNetwork, PinnedPriorityEqualsNetconvertDefault) {
  // Without the pinned edge priorities netconvert 1.15 picks the same right of way and geometry.
  TempDir dir;
  const ScenarioSpec pinned = build_merge(merge_config());
  ScenarioSpec unpinned = pinned;
  for (EdgeSpec& e : unpinned.edges) e.priority = -1;
  const std::string a = slurp(write_scenario(pinned, dir.str("a"), "netconvert").net_xml);
  const std::string b = slurp(write_scenario(unpinned, dir.str("b"), "netconvert").net_xml);
  EXPECT_EQ(state_of(b, "bottom", "center"), "M");
  EXPECT_EQ(state_of(b, "left", "center"), "m");
  EXPECT_EQ(line_with(a, "<junction id=\"center\""), line_with(b, "<junction id=\"center\""));
  for (const char* lane : {":center_0_0", ":center_1_0"})
    EXPECT_EQ(line_with(a, std::string("<lane id=\"") + lane),
              line_with(b, std::string("<lane id=\"") + lane));
}

TEST(Writer, DeterministicBytesAndNoTimestamp) {
  TempDir dir;
  for (const Config& cfg : {ring_config(0.55), eight_config(2), merge_config(1500.0)}) {
    const ScenarioSpec s = build_scenario(cfg);
    const GeneratedFiles a = write_scenario(s, dir.str(s.name + "_a"), "netconvert");
    const GeneratedFiles b = write_scenario(s, dir.str(s.name + "_b"), "netconvert");
    for (auto [pa, pb] : {std::pair{a.nod_xml, b.nod_xml},
                          {a.edg_xml, b.edg_xml},
                          {a.net_xml, b.net_xml},
                          {a.rou_xml, b.rou_xml},
                          {a.sumocfg, b.sumocfg}})
      EXPECT_EQ(slurp(pa), slurp(pb)) << pa;
    const std::string net = slurp(a.net_xml);
    EXPECT_EQ(net.find("generated on"), std::string::npos);
    EXPECT_EQ(net.find(dir.str()), std::string::npos) << "absolute path in " << a.net_xml;
    EXPECT_NE(net.find("<node-files value=\"" + s.name + ".nod.xml\"/>"), std::string::npos);
  }
}

TEST(Writer, RoutesAndSumocfg) {
  TempDir dir;
  WriteOptions o;
  o.net_dir = dir.str("networks/m");
  o.cfg_dir = dir.str("sumo_cfg/m");
  o.sim_step_s = 0.1;
  const GeneratedFiles f = write_scenario(build_merge(merge_config(2000.0, 0.25)), o);
  EXPECT_EQ(std::filesystem::path(f.net_xml).parent_path(), std::filesystem::path(o.net_dir));
  const std::string cfg = slurp(f.sumocfg);
  EXPECT_NE(cfg.find("<net-file value=\"../../networks/m/merge.net.xml\"/>"), std::string::npos)
      << cfg;
  EXPECT_NE(cfg.find("<route-files value=\"merge.rou.xml\"/>"), std::string::npos);
  EXPECT_NE(cfg.find("<step-length value=\"0.1\"/>"), std::string::npos);
  EXPECT_NE(cfg.find("<time-to-teleport value=\"-1\"/>"), std::string::npos);
  const std::string rou = slurp(f.rou_xml);
  const std::string fh = line_with(rou, "<flow id=\"flow_human\"");
  EXPECT_EQ(attr_of(fh, "vehsPerHour"), "1500");
  EXPECT_EQ(attr_of(fh, "departSpeed"), "10");
  EXPECT_EQ(attr_of(fh, "departLane"), "free");
  EXPECT_EQ(attr_of(line_with(rou, "<flow id=\"flow_cav\""), "vehsPerHour"), "500");
  const std::string fr = line_with(rou, "<flow id=\"flow_ramp\"");
  EXPECT_EQ(attr_of(fr, "vehsPerHour"), "100");
  EXPECT_EQ(attr_of(fr, "departSpeed"), "7.5");
  EXPECT_EQ(attr_of(fr, "route"), "ramp");
  EXPECT_EQ(attr_of(line_with(rou, "<route id=\"ramp\""), "edges"), "inflow_merge bottom center");
  const std::string human = line_with(rou, "<vType id=\"human\"");
  // Flow's later vType for SUMO-driven humans (scenarios.md section 7); CAVs keep speedDev 0.
  EXPECT_EQ(attr_of(human, "minGap"), "2.5");
  EXPECT_EQ(attr_of(human, "carFollowModel"), "IDM");
  EXPECT_EQ(attr_of(human, "accel"), "2.6");
  EXPECT_EQ(attr_of(human, "decel"), "4.5");
  EXPECT_EQ(attr_of(human, "speedDev"), "0.1");
  EXPECT_EQ(attr_of(line_with(rou, "<vType id=\"cav\""), "speedDev"), "0");

  const GeneratedFiles r =
      write_scenario(build_ring(ring_config(), 230.0), dir.str("ring"), "netconvert");
  const std::string rcfg = slurp(r.sumocfg);
  EXPECT_NE(rcfg.find("<net-file value=\"ring.net.xml\"/>"), std::string::npos) << rcfg;
  const std::string rrou = slurp(r.rou_xml);
  EXPECT_EQ(attr_of(line_with(rrou, "<vType id=\"human\""), "minGap"), "0");
  EXPECT_EQ(attr_of(line_with(rrou, "<vType id=\"cav\""), "minGap"), "1");
  EXPECT_EQ(attr_of(line_with(rrou, "<route id=\"loop_bottom\""), "edges"),
            "bottom right top left bottom right top left");
  EXPECT_EQ(rrou.find("<vehicle"), std::string::npos);  // initial vehicles are inserted at reset
}

TEST(Writer, MissingNetconvertIsInputErrorNamingIt) {
  TempDir dir;
  const ScenarioSpec s = build_ring(ring_config(), 230.0);
  for (const std::string exe : {"netconvert-missing-xyz", "/no/such/dir/netconvert"}) {
    try {
      write_scenario(s, dir.str(), exe);
      FAIL() << "no error for " << exe;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("'" + exe + "'"), std::string::npos) << e.what();
    }
  }
}

TEST(Writer, NetconvertFailureIsRuntimeErrorWithItsOutput) {
  TempDir dir;
  ScenarioSpec s = build_ring(ring_config(), 230.0);
  s.edges[0].to = "nowhere";  // unknown node: netconvert reports an error and exits non-zero
  try {
    write_scenario(s, dir.str(), "netconvert");
    FAIL() << "no error";
  } catch (const RuntimeError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("netconvert failed"), std::string::npos) << msg;
    EXPECT_NE(msg.find("nowhere"), std::string::npos) << msg;
  }
}

TEST(Layout, MissingFileIsInputError) {
  const ScenarioSpec s = build_ring(ring_config(), 230.0);
  EXPECT_THROW(read_layout("/no/such/file.net.xml", s), InputError);
}

}  // namespace
}  // namespace cavg::scenario
