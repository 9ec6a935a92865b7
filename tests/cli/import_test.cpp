// `cavg import` end to end on real netconvert, netgenerate and randomTrips.py: an OSM extract the
// test writes itself (a 3 x 3 street grid with one signalised crossing), a netgenerate grid, the
// demand's determinism by seed, and the bad inputs of the issue (exit 2, one line naming the file).
#include <gtest/gtest.h>

#include <cmath>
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

// A 3 x 3 grid of OSM nodes 200 m apart near 52.5 N 13.4 E: three primary roads (two lanes,
// 50 km/h) one way, three secondary roads (30 km/h) the other; the centre node has signals.
std::string write_osm(const std::string& dir) {
  fs::create_directories(dir);
  const double lat0 = 52.5, lon0 = 13.4, dlat = 200.0 / 111320.0;
  const double dlon = 200.0 / (111320.0 * std::cos(lat0 * M_PI / 180.0));
  std::string s = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<osm version=\"0.6\">\n";
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int id = 1 + 3 * i + j;
      char buf[256];
      std::snprintf(buf, sizeof buf, "<node id=\"%d\" lat=\"%.7f\" lon=\"%.7f\" version=\"1\">%s</node>\n",
                    id, lat0 + i * dlat, lon0 + j * dlon,
                    id == 5 ? "<tag k=\"highway\" v=\"traffic_signals\"/>" : "");
      s += buf;
    }
  for (int i = 0; i < 3; ++i) {
    s += "<way id=\"" + std::to_string(100 + i) + "\" version=\"1\">";
    for (int j = 0; j < 3; ++j) s += "<nd ref=\"" + std::to_string(1 + 3 * i + j) + "\"/>";
    s += "<tag k=\"highway\" v=\"primary\"/><tag k=\"lanes\" v=\"2\"/><tag k=\"maxspeed\" v=\"50\"/></way>\n";
    s += "<way id=\"" + std::to_string(200 + i) + "\" version=\"1\">";
    for (int j = 0; j < 3; ++j) s += "<nd ref=\"" + std::to_string(1 + 3 * j + i) + "\"/>";
    s += "<tag k=\"highway\" v=\"secondary\"/><tag k=\"maxspeed\" v=\"30\"/></way>\n";
  }
  s += "</osm>\n";
  const std::string path = dir + "/tiny.osm";
  std::ofstream(path) << s;
  return path;
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

// The routes without their comments (randomTrips writes its run date into one).
std::string routes_body(const std::string& dir) {
  return std::regex_replace(slurp(dir + "/routes.rou.xml"), std::regex("<!--[\\s\\S]*?-->"), "");
}

int lines(const std::string& s) { return cavg_test::count_lines(s); }

}  // namespace

TEST(Import, OsmExtractBecomesATrainableScenario) {
  const std::string root = fresh_dir("import_osm");
  const std::string osm = write_osm(root);
  const auto r = run_cavg("import --osm " + osm + " --out " + root + "/a --period 3 --end 600");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"net.net.xml", "vtypes.add.xml", "routes.rou.xml", "scenario.sumocfg",
                        "train.yaml", "import.log"})
    EXPECT_TRUE(fs::is_regular_file(root + "/a/" + f)) << f;
  EXPECT_FALSE(fs::exists(root + "/a/routes.rou.alt.xml"));
  const std::string net = slurp(root + "/a/net.net.xml");
  EXPECT_GE(count(net, "<tlLogic "), 1) << "the signalised OSM node keeps its signal";
  // 600 s at one departure every 3 s: about 200 trips, every one routed and of type "car".
  const std::string routes = routes_body(root + "/a");
  const int vehicles = count(routes, "<vehicle ");
  EXPECT_GT(vehicles, 150);
  EXPECT_LE(vehicles, 201);
  EXPECT_EQ(count(routes, "type=\"car\""), vehicles);
  EXPECT_NE(r.out.find("(" + std::to_string(vehicles) + " vehicles)"), std::string::npos) << r.out;
  const std::string cfg = slurp(root + "/a/train.yaml");
  EXPECT_NE(cfg.find("name: sumo"), std::string::npos);
  EXPECT_NE(cfg.find("config: scenario.sumocfg"), std::string::npos);
  EXPECT_NE(cfg.find("cav_vtypes: [car]"), std::string::npos);
  EXPECT_NE(cfg.find("penetration: 0.25"), std::string::npos);
  const std::string log = slurp(root + "/a/import.log");
  EXPECT_NE(log.find("--osm-files"), std::string::npos) << "the log records netconvert's arguments";
  EXPECT_NE(log.find("randomTrips.py"), std::string::npos);
  fs::remove_all(root);
}

TEST(Import, SameSeedSameTripsOtherSeedOtherTrips) {
  const std::string root = fresh_dir("import_seed");
  fs::create_directories(root);
  const std::string net = root + "/grid.net.xml";
  const std::string gen = "netgenerate --grid --grid.number=3 --grid.length=150 --tls.guess "
                          "--no-turnarounds -o " + net + " >/dev/null 2>&1";
  ASSERT_EQ(std::system(gen.c_str()), 0);
  const std::string base = "import --net " + net + " --end 300 --penetration 0.5 --out " + root;
  ASSERT_EQ(run_cavg(base + "/s7a --seed 7").code, 0);
  ASSERT_EQ(run_cavg(base + "/s7b --seed 7").code, 0);
  ASSERT_EQ(run_cavg(base + "/s8 --seed 8").code, 0);
  EXPECT_EQ(routes_body(root + "/s7a"), routes_body(root + "/s7b"));
  EXPECT_NE(routes_body(root + "/s7a"), routes_body(root + "/s8"));
  EXPECT_EQ(slurp(root + "/s7a/net.net.xml"), slurp(net)) << "--net is copied unchanged";
  EXPECT_NE(slurp(root + "/s7a/train.yaml").find("penetration: 0.5"), std::string::npos);
  fs::remove_all(root);
}

TEST(Import, BadInputIsOneLineNamingTheFileAndWritesNothingElse) {
  const std::string root = fresh_dir("import_bad");
  const std::string osm = write_osm(root);
  struct Case {
    std::string args, needle;
  };
  std::ofstream(root + "/broken.osm") << "<osm version=\"0.6\"><node id=\"1\" lat=\"x\"";
  fs::create_directories(root + "/full");
  std::ofstream(root + "/full/keep.txt") << "mine";
  const Case cases[] = {
      {"--osm " + root + "/missing.osm --out " + root + "/o1", root + "/missing.osm: no such file"},
      {"--osm " + root + "/broken.osm --out " + root + "/o2", "netconvert rejected it: Error:"},
      {"--osm " + osm + " --out " + root + "/full", root + "/full: exists and is not an empty"},
      {"--osm " + osm + " --net " + osm + " --out " + root + "/o3", "exactly one of --osm"},
      {"--osm " + osm + " --penetration 1.5 --out " + root + "/o4", "--penetration must be in [0, 1]"},
      {"--osm " + osm + " --period x --out " + root + "/o5", "--period: expected a number"},
      {"--osm " + osm + " --routes file --out " + root + "/o6", "--routes 'file'"},
      {"--osm " + osm, "--out DIR is required"},
  };
  for (const Case& c : cases) {
    const auto r = run_cavg("import " + c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << c.args << "\n" << r.err;
  }
  EXPECT_EQ(slurp(root + "/full/keep.txt"), "mine");
  // A failed import leaves only its log, which names what ran; the same --out is then reusable.
  EXPECT_NE(slurp(root + "/o2/import.log").find("netconvert"), std::string::npos);
  EXPECT_EQ(run_cavg("import --osm " + osm + " --out " + root + "/o2 --end 60").code, 0);
  EXPECT_EQ(std::distance(fs::directory_iterator(root + "/full"), fs::directory_iterator()), 1);
  fs::remove_all(root);
}

TEST(Import, OsmScenarioTrainsAndEvaluatesAsItIs) {
  const std::string root = fresh_dir("import_train");
  const std::string osm = write_osm(root);
  ASSERT_EQ(run_cavg("import --osm " + osm + " --out " + root + "/s --period 2 --end 400").code, 0);
  const std::string sets =
      " --set env.warmup_steps=300 --set env.horizon=300 --set eval.episodes=2";
  const auto t = run_cavg("train --config " + root + "/s/train.yaml --out " + root +
                          "/run --set train.episodes=5" + sets);
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_EQ(lines(slurp(root + "/run/metrics.csv")), 6) << "header + 5 updates";
  const std::string s = slurp(root + "/run/eval/summary.json");
  for (const char* k : {"\"scenario\": \"sumo\"", "\"outflow_vph\"", "\"velocity_with_waiting_mps\"",
                        "\"travel_time_mean_s\"", "\"teleports\"", "\"collisions\""})
    EXPECT_NE(s.find(k), std::string::npos) << k << "\n" << s;
  const auto e = run_cavg("eval --run " + root + "/run --out " + root + "/eval2 --episodes 1");
  EXPECT_EQ(e.code, 0) << e.err;
  fs::remove_all(root);
}
