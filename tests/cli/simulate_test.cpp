// cavg simulate end to end on short horizons: the files of interface.md, their headers and values,
// and reproducibility.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "cavg/common/json.hpp"
#include "cli_util.hpp"

using namespace cavg_test;
namespace fs = std::filesystem;

namespace {

std::map<std::string, double> summary_numbers(const std::string& dir,
                                              std::map<std::string, std::string>* strings) {
  std::map<std::string, double> num;
  std::map<std::string, std::string> str;
  cavg::read_json_scalars(slurp(dir + "/summary.json"), dir, num, str);
  if (strings) *strings = str;
  return num;
}

}  // namespace

TEST(Simulate, WritesTheInterfaceFiles) {
  for (const char* variant : {"ring-v2", "eight-v0", "merge-v2"}) {
    const std::string out = fresh_dir(std::string("sim_") + variant);
    const CliResult r =
        run_cavg("simulate --config " + repo(std::string("experiments/") + variant + ".yaml") +
                 " --out " + out + " --episodes 2 --set env.horizon=50 --set env.warmup_steps=20");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("results: " + out), std::string::npos);
    for (const char* f : {"summary.json", "spacetime.csv", "config.yaml", "sumo.txt"})
      EXPECT_TRUE(fs::exists(out + "/" + f)) << variant << " " << f;
    const std::string st = slurp(out + "/spacetime.csv");
    EXPECT_EQ(st.substr(0, st.find('\n')),
              "episode,time_s,vehicle_id,kind,edge,lane,position_m,x_m,y_m,speed_mps,accel_mps2");
    EXPECT_NE(st.find("\n1,5.00,"), std::string::npos) << "second episode's last step missing";
    EXPECT_NE(st.find(",cav,"), std::string::npos);
    EXPECT_EQ(st.find("nan"), std::string::npos);
    std::map<std::string, std::string> str;
    auto num = summary_numbers(out, &str);
    EXPECT_EQ(str["method"], "idm");
    EXPECT_EQ(str["sumo_version"], "SUMO 1.15.0");
    EXPECT_EQ(num["episodes"], 2);
    EXPECT_TRUE(std::isfinite(num["velocity_mean_mps"]));
    EXPECT_GT(num["velocity_mean_mps"], 0.0);
    const std::string sumo = slurp(out + "/sumo.txt");
    EXPECT_NE(sumo.find("--seed"), std::string::npos);
    EXPECT_NE(sumo.find("--time-to-teleport"), std::string::npos);
    const std::string cfg = slurp(out + "/config.yaml");
    EXPECT_NE(cfg.find("horizon: 50"), std::string::npos);
  }
}

TEST(Simulate, SameSeedSameFilesOtherSeedDifferent) {
  const std::string a = fresh_dir("sim_a"), b = fresh_dir("sim_b"), c = fresh_dir("sim_c");
  const std::string base = "simulate --config " + repo("experiments/ring-v0.yaml") +
                           " --episodes 1 --set env.horizon=100 --set env.warmup_steps=50";
  ASSERT_EQ(run_cavg(base + " --out " + a).code, 0);
  ASSERT_EQ(run_cavg(base + " --out " + b).code, 0);
  ASSERT_EQ(run_cavg(base + " --out " + c + " --set seed=2").code, 0);
  EXPECT_EQ(slurp(a + "/spacetime.csv"), slurp(b + "/spacetime.csv"));
  EXPECT_NE(slurp(a + "/spacetime.csv"), slurp(c + "/spacetime.csv"));
  EXPECT_EQ(summary_numbers(a, nullptr), summary_numbers(b, nullptr));
}

TEST(Simulate, SpacetimeThinningAndNetgen) {
  const std::string out = fresh_dir("sim_thin");
  ASSERT_EQ(run_cavg("simulate --config " + repo("experiments/ring-v0.yaml") + " --out " + out +
                     " --episodes 1 --set env.horizon=40 --set env.warmup_steps=0"
                     " --spacetime-every 10")
                .code,
            0);
  // 4 recorded steps x 22 vehicles + header
  EXPECT_EQ(count_lines(slurp(out + "/spacetime.csv")), 4 * 22 + 1);
  const std::string net = fresh_dir("netgen");
  const CliResult r = run_cavg("netgen --config " + repo("experiments/eight-v0.yaml") +
                               " --out " + net);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"figure_eight.nod.xml", "figure_eight.edg.xml", "figure_eight.net.xml",
                        "figure_eight.rou.xml", "figure_eight.sumocfg"})
    EXPECT_TRUE(fs::exists(net + "/" + f)) << f;
}

TEST(Simulate, MergeHumanOnlyWavesTravelUpstreamInTheSpacetimeCsv) {
  // The calibrated merge-v2 (scenarios.md section 7), humans only, 180 s after the 300 s warm-up:
  // tools/merge_waves.py cross-correlates the highway's speed at detectors 100 m apart and must
  // find the downstream detector leading, i.e. waves travelling upstream at 1-15 m/s.
  const std::string out = fresh_dir("sim_merge_waves");
  const CliResult r = run_cavg("simulate --config " + repo("experiments/merge-v2.yaml") +
                               " --out " + out + " --episodes 1 --set env.horizon=1800" +
                               " --set seed=1001");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string cmd = "python3 " + repo("tools/merge_waves.py") + " " + out +
                          "/spacetime.csv --check > " + out + "/waves.txt 2>&1";
  const int status = std::system(cmd.c_str());
  const std::string report = slurp(out + "/waves.txt");
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << report;
  EXPECT_NE(report.find("waves: pairs"), std::string::npos) << report;
  std::printf("%s", report.c_str());
}
