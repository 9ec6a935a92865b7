// read_layout() on hand-written .net.xml text: lane lengths, edge offsets through a junction
// lane, what an XML reader must take (comments, entities, attribute order) and malformed input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "cavg/common/error.hpp"
#include "cavg/scenario/scenario.hpp"

namespace {

namespace fs = std::filesystem;

std::string write_net(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() /
                     ("cavg_layout_" + std::to_string(::getpid()) + "_" + name + ".net.xml");
  std::ofstream(p) << text;
  return p.string();
}

cavg::scenario::ScenarioSpec open_spec() {
  cavg::scenario::ScenarioSpec spec;
  spec.closed = false;
  spec.route_edges = {"a", "b"};
  return spec;
}

// Edge a (10 m) -> junction lane :j_0_0 (2 m) -> edge b (20 m), with a comment, an entity and
// attributes in another order than netconvert writes them.
const char* kNet = R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- a <lane id="x_0" length="99"/> inside a comment is not a lane -->
<net version="1.9">
  <edge id=":j_0" function="internal">
    <lane length="2.00" id=":j_0_0" index="0"/>
  </edge>
  <edge id="a" name="A &amp; B">
    <lane id="a_0" index="0" length="10.00"/>
  </edge>
  <edge id="b">
    <lane id='b_0' index='0' length='20.00'/>
  </edge>
  <connection from="a" to="b" fromLane="0" toLane="0" via=":j_0_0"/>
  <connection from=":j_0" to="b" fromLane="0" toLane="0"/>
</net>
)";

TEST(Layout, LaneLengthsAndOffsetsThroughAJunctionLane) {
  const std::string file = write_net("ok", kNet);
  const cavg::scenario::NetworkLayout l = cavg::scenario::read_layout(file, open_spec());
  fs::remove(file);
  EXPECT_EQ(l.lane_length_m.size(), 3u);  // not the commented-out lane
  EXPECT_EQ(l.lane_length_m.at(":j_0_0"), 2.0);
  EXPECT_EQ(l.edge_length_m.at("b"), 20.0);
  EXPECT_EQ(l.edge_offset_m.at("a"), 0.0);
  EXPECT_EQ(l.edge_offset_m.at(":j_0"), 10.0);
  EXPECT_EQ(l.edge_offset_m.at("b"), 12.0);
  EXPECT_EQ(l.total_length_m, 32.0);
}

TEST(Layout, MalformedXmlAndMissingAttributesNameTheFile) {
  auto message = [](const std::string& name, const std::string& text) {
    const std::string file = write_net(name, text);
    std::string what = "no error";
    try {
      cavg::scenario::read_layout(file, open_spec());
    } catch (const cavg::InputError& e) {
      what = e.what();
    }
    fs::remove(file);
    return std::make_pair(file, what);
  };
  auto [f1, m1] = message("unclosed", "<net><edge id=\"a\"><lane id=\"a_0\" length=\"1\"></net>");
  EXPECT_NE(m1.find(f1 + ": malformed XML at offset"), std::string::npos) << m1;
  auto [f2, m2] = message("nolength", "<net><edge id=\"a\"><lane id=\"a_0\"/></edge></net>");
  EXPECT_EQ(m2, f2 + ": <lane> without id or length");
  auto [f3, m3] = message("badnum", "<net><edge id=\"a\"><lane id=\"a_0\" length=\"x\"/></edge></net>");
  EXPECT_EQ(m3, f3 + ": bad number 'x' in lane 'a_0'");
}

}  // namespace
