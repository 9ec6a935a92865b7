// A user's own SUMO scenario through the CLI (scenarios.md section 9): a netgenerate grid with
// traffic lights and flows written by the test trains, evaluates and simulates, with the
// open-network figures in summary.json; bad inputs are one-line errors naming the file or key,
// exit 2, with nothing written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "cavg/scenario/user_scenario.hpp"
#include "cli_util.hpp"

using namespace cavg_test;
namespace fs = std::filesystem;

namespace {

// A fresh grid scenario; returns its config's path.
std::string grid(const std::string& name) {
  const std::string dir = fresh_dir(name);
  return cavg::scenario::write_grid_example(dir);
}

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// One bad input: exit 2, one line on stderr containing `needle`, no run directory files.
void expect_bad(const std::string& args, const std::string& out, const std::string& needle) {
  const CliResult r = run_cavg(args + " --out " + out);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out + "/config.yaml")) << out;
  EXPECT_FALSE(fs::exists(out + "/summary.json")) << out;
}

}  // namespace

TEST(UserScenario, GridTrainsEvaluatesAndSimulatesWithOpenNetworkFigures) {
  const std::string cfg = grid("user_grid");
  const std::string dir = fs::path(cfg).parent_path().string();
  const std::string sets = " --set train.episodes=2 --set eval.episodes=1 --set env.horizon=100";
  CliResult r = run_cavg("train --config " + cfg + " --out " + dir + "/run" + sets);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_cavg("eval --run " + dir + "/run --out " + dir + "/eval --episodes 1");
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_cavg("simulate --config " + cfg + " --out " + dir + "/sim --episodes 1" + sets);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* sub : {"/run/eval", "/eval", "/sim"}) {
    const std::string s = slurp(dir + sub + "/summary.json");
    for (const char* key : {"\"scenario\": \"sumo\"", "\"velocity_mean_mps\"",
                            "\"velocity_with_waiting_mps\"", "\"outflow_vph\"",
                            "\"travel_time_mean_s\"", "\"collisions\"", "\"teleports\""})
      EXPECT_NE(s.find(key), std::string::npos) << sub << ": " << key << "\n" << s;
    // Vehicles cross the 3x3 grid in well under the episode: some arrive, with a travel time.
    std::smatch m;
    ASSERT_TRUE(std::regex_search(s, m, std::regex("\"travel_time_mean_s\": ([0-9.e+-]+)")));
    EXPECT_GT(std::stod(m[1]), 0.0) << s;
  }
  // A user's network keeps SUMO's own collision handling (the .sumocfg's, else SUMO's default):
  // none of the benchmarks' forced junction check and warn-and-hold action, under which a
  // collision ends the episode.
  const std::string sumo_args = slurp(dir + "/run/sumo.txt");
  EXPECT_EQ(sumo_args.find("--collision.action"), std::string::npos) << sumo_args;
  EXPECT_EQ(sumo_args.find("--collision.check-junctions"), std::string::npos) << sumo_args;
  EXPECT_NE(sumo_args.find("--seed"), std::string::npos) << sumo_args;
  // The copies SUMO ran: the network, the routes and a .sumocfg naming them.
  EXPECT_TRUE(fs::exists(dir + "/run/network/sumo/grid.net.xml"));
  EXPECT_NE(slurp(dir + "/run/network/sumo/sumo.sumocfg").find("grid.rou.xml"), std::string::npos);
  // netgen copies and checks the scenario into a directory of its own.
  r = run_cavg("netgen --config " + cfg + " --out " + dir + "/netgen");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir + "/netgen/sumo.sumocfg"));
  EXPECT_TRUE(fs::exists(dir + "/netgen/grid.rou.xml"));
}

TEST(UserScenario, BadFilesAndVTypesAreOneLineErrors) {
  const std::string cfg = grid("user_bad");
  const std::string d = fs::path(cfg).parent_path().string();
  const std::string out = d + "/out";
  // A missing net; a missing route file.
  write(d + "/a.yaml", "scenario: {name: sumo, sumo: {net: none.net.xml, routes: [grid.rou.xml]}}\n"
                       "traffic: {cav_vtypes: [car]}\n");
  expect_bad("train --config " + d + "/a.yaml", out, d + "/none.net.xml: no such file (named by "
                                                        "scenario.sumo.net)");
  write(d + "/b.yaml", "scenario: {name: sumo, sumo: {net: grid.net.xml, routes: [x.rou.xml]}}\n");
  expect_bad("simulate --config " + d + "/b.yaml", out, "x.rou.xml: no such file");
  // A missing .sumocfg; one naming a missing file (relative to the .sumocfg, as in SUMO).
  write(d + "/c.yaml", "scenario: {name: sumo, sumo: {config: none.sumocfg}}\n");
  expect_bad("simulate --config " + d + "/c.yaml", out, "none.sumocfg: no such file");
  fs::create_directories(d + "/cfg");
  write(d + "/cfg/s.sumocfg", "<configuration><input><net-file value=\"../grid.net.xml\"/>"
                              "<route-files value=\"gone.rou.xml\"/></input></configuration>\n");
  write(d + "/d.yaml", "scenario: {name: sumo, sumo: {config: cfg/s.sumocfg}}\n");
  expect_bad("simulate --config " + d + "/d.yaml", out,
             d + "/cfg/gone.rou.xml: no such file (named by " + d + "/cfg/s.sumocfg (route-files))");
  // A vType of traffic.cav_vtypes that the routes never define.
  expect_bad("train --config " + cfg + " --set traffic.cav_vtypes=[truck]", out,
             "'traffic.cav_vtypes': vType 'truck' is not defined");
  // No vehicle that could become a CAV, when training (simulating it is fine).
  expect_bad("train --config " + cfg + " --set traffic.cav_vtypes=[]", out,
             "no vehicle of the demand can become a CAV");
  const CliResult r = run_cavg("simulate --config " + cfg + " --set traffic.cav_vtypes=[] --out " +
                               d + "/sim --episodes 1 --set env.horizon=20");
  EXPECT_EQ(r.code, 0) << r.err;
  // The user scenario's keys belong to it.
  expect_bad("simulate --config " + repo("experiments/ring-v0.yaml") + " --set env.lookahead_m=50",
             out, "'env.lookahead_m': does not apply to scenario 'ring'");
}

TEST(UserScenario, BenchTimesTheEnvStepAgainstBareSumoOnTheScenario) {
  const std::string cfg = grid("user_bench");
  const std::string dir = fs::path(cfg).parent_path().string();
  const CliResult r =
      run_cavg("bench --scenario " + cfg + " --reps 2 --json --out " + dir + "/bench");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* key : {"\"scenario\": {", "\"env_step_us\"", "\"sumo_step_us\"", "\"ratio\"",
                          "\"reps\": 2", "\"steps\": 1000"})
    EXPECT_NE(r.out.find(key), std::string::npos) << key << "\n" << r.out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex("\"ratio\": ([0-9.e+-]+)")));
  EXPECT_GT(std::stod(m[1]), 1.0) << "the env step does the bare step and more";
  const CliResult u = run_cavg("bench --scenario " + cfg + " --only env");
  EXPECT_EQ(u.code, 2);
  EXPECT_NE(u.err.find("--scenario excludes --only"), std::string::npos) << u.err;
  const CliResult c = run_cavg("bench --scenario " + repo("experiments/ring-v0.yaml") + " --reps 1");
  EXPECT_EQ(c.code, 2);
  EXPECT_NE(c.err.find("'scenario.name'"), std::string::npos) << c.err;
}
