// User networks end to end (scenarios.md section 9), each built by the test with SUMO's own tools:
// a netgenerate spider with random trips through `cavg import`, and a two-lane highway with an
// on-ramp written as plain XML and named by scenario.sumo.net and .routes. Each trains MARL-CAVG for
// 5 episodes and is evaluated again; summary.json must carry the open-network figures
// (scenarios.md section 8). The grid with traffic lights is user_scenario_test's, the OSM extract
// import_test's.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "cli_util.hpp"

namespace fs = std::filesystem;
using cavg_test::fresh_dir;
using cavg_test::run_cavg;
using cavg_test::slurp;

namespace {

void sh(const std::string& cmd) {
  ASSERT_EQ(std::system((cmd + " >/dev/null 2>&1").c_str()), 0) << cmd;
}

// A short episode keeps the test quick: 30 s of warm-up, 30 s of control.
const std::string kShort =
    " --set env.warmup_steps=300 --set env.horizon=300 --set eval.episodes=2";

// A number of summary.json (NaN when the key is missing).
double number(const std::string& json, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(json, m, std::regex("\"" + key + "\": (-?[0-9.e+-]+)"))) return NAN;
  return std::stod(m[1]);
}

// Trains 5 episodes, evaluates, and checks the summary's open-network figures.
void train_and_check(const std::string& config, const std::string& run) {
  const auto t = run_cavg("train --config " + config + " --out " + run +
                          " --set train.episodes=5" + kShort);
  ASSERT_EQ(t.code, 0) << t.err;
  const auto e = run_cavg("eval --run " + run + " --out " + run + "-eval --set eval.episodes=2");
  ASSERT_EQ(e.code, 0) << e.err;
  for (const std::string& dir : {run + "/eval", run + "-eval"}) {
    const std::string s = slurp(dir + "/summary.json");
    EXPECT_NE(s.find("\"scenario\": \"sumo\""), std::string::npos) << s;
    for (const char* k : {"velocity_mean_mps", "velocity_with_waiting_mps", "outflow_vph",
                          "travel_time_mean_s", "collisions", "teleports", "return_mean"})
      EXPECT_TRUE(std::isfinite(number(s, k))) << dir << ": " << k << "\n" << s;
    EXPECT_GT(number(s, "velocity_mean_mps"), 0.5) << dir;
    EXPECT_GT(number(s, "outflow_vph"), 0.0) << dir;
    EXPECT_LE(number(s, "velocity_with_waiting_mps"), number(s, "velocity_mean_mps") + 1e-9);
    EXPECT_GE(number(s, "teleports"), 0.0);
  }
  EXPECT_EQ(cavg_test::count_lines(slurp(run + "/metrics.csv")), 6) << "header + 5 updates";
}

}  // namespace

TEST(UserNetworks, NetgenerateSpider) {
  const std::string root = fresh_dir("user_spider");
  fs::create_directories(root);
  sh("netgenerate --spider --spider.arm-number=5 --spider.circle-number=3 "
     "--spider.space-radius=100 --tls.guess --no-turnarounds -o " + root + "/spider.net.xml");
  ASSERT_EQ(run_cavg("import --net " + root + "/spider.net.xml --out " + root +
                     "/s --period 1 --end 400").code, 0);
  train_and_check(root + "/s/train.yaml", root + "/run");
  fs::remove_all(root);
}

TEST(UserNetworks, TwoLaneHighwayWithOnRampNamedByNetAndRoutes) {
  const std::string root = fresh_dir("user_ramp");
  fs::create_directories(root);
  std::ofstream(root + "/r.nod.xml")
      << "<nodes><node id=\"A\" x=\"0\" y=\"0\"/><node id=\"B\" x=\"600\" y=\"0\"/>"
         "<node id=\"C\" x=\"700\" y=\"0\"/><node id=\"D\" x=\"1500\" y=\"0\"/>"
         "<node id=\"R\" x=\"300\" y=\"-150\"/></nodes>\n";
  std::ofstream(root + "/r.edg.xml")
      << "<edges><edge id=\"up\" from=\"A\" to=\"B\" numLanes=\"2\" speed=\"30\"/>"
         "<edge id=\"ramp\" from=\"R\" to=\"B\" numLanes=\"1\" speed=\"20\"/>"
         "<edge id=\"merge\" from=\"B\" to=\"C\" numLanes=\"3\" speed=\"30\"/>"
         "<edge id=\"down\" from=\"C\" to=\"D\" numLanes=\"2\" speed=\"30\"/></edges>\n";
  sh("netconvert --node-files " + root + "/r.nod.xml --edge-files " + root +
     "/r.edg.xml --no-turnarounds -o " + root + "/ramp.net.xml");
  std::ofstream(root + "/ramp.rou.xml")
      << "<routes><vType id=\"car\" accel=\"2.6\" decel=\"4.5\" tau=\"1\" minGap=\"2.5\" "
         "carFollowModel=\"IDM\"/>"
         "<route id=\"main\" edges=\"up merge down\"/><route id=\"on\" edges=\"ramp merge down\"/>"
         "<flow id=\"main\" type=\"car\" route=\"main\" begin=\"0\" end=\"3600\" "
         "vehsPerHour=\"2400\" departLane=\"best\" departSpeed=\"max\"/>"
         "<flow id=\"on\" type=\"car\" route=\"on\" begin=\"0\" end=\"3600\" vehsPerHour=\"400\" "
         "departLane=\"best\" departSpeed=\"max\"/></routes>\n";
  std::ofstream(root + "/train.yaml")
      << "scenario:\n  name: sumo\n  sumo:\n    net: ramp.net.xml\n    routes: [ramp.rou.xml]\n"
         "traffic:\n  cav_vtypes: [car]\n  penetration: 0.25\n";
  train_and_check(root + "/train.yaml", root + "/run");
  fs::remove_all(root);
}
