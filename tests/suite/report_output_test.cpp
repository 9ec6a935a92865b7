// The report's files on fabricated sweep directories: the tables and non-blank plots it writes,
// and the throughput columns of an open network's table.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "cavg/common/files.hpp"
#include "cavg/suite/report.hpp"
#include "cavg/suite/sweep.hpp"
#include "report_fixture.hpp"

namespace fs = std::filesystem;
using namespace cavg;
using namespace report_fixture;

namespace {

// Seeds 1 and 2 of ring__marl_cavg in `sweep`: a metrics.csv of 10 updates and an evaluation
// spacetime.csv of 2 episodes of 200 steps x 22 vehicles, the wave fading after t = 10 s.
void write_curves_and_spacetime(const std::string& sweep) {
  const std::string head =
      "update,episodes,env_steps,wall_s,return_mean,velocity_mean_mps,accel_abs_mean_mps2,"
      "collisions\n";
  for (int s = 1; s <= 2; ++s) {
    std::string m = head;
    for (int u = 1; u <= 10; ++u)
      m += std::to_string(u) + "," + std::to_string(u) + ",100,1," + std::to_string(u * s) +
           ",3,0.1,0\n";
    write(sweep + "/ring__marl_cavg__s" + std::to_string(s) + "/metrics.csv", m);
    std::string st = "episode,time_s,vehicle_id,kind,edge,lane,position_m,x_m,y_m,speed_mps,"
                     "accel_mps2\n";
    for (int ep = 0; ep < 2; ++ep)
      for (int k = 0; k < 200; ++k)
        for (int v = 0; v < 22; ++v) {
          const double t = 0.1 * k;
          const double speed = t < 10 ? 2 + std::sin(t + v) : 3.0 + 0.05 * std::sin(t);
          st += std::to_string(ep) + "," + std::to_string(t) + ",veh" + std::to_string(v) +
                ",human,bottom,0," + std::to_string(std::fmod(10.45 * v + 3 * t, 230.0)) +
                ",0,0," + std::to_string(speed) + ",0\n";
        }
    write(sweep + "/ring__marl_cavg__s" + std::to_string(s) + "/eval/spacetime.csv", st);
  }
}

}  // namespace

TEST(Report, WritesTablesAndNonBlankPlots) {
  const std::string dir = tmpdir("plots");
  const std::string out = dir + "/report";
  std::vector<FakeRun> runs;
  for (int s = 1; s <= 2; ++s) {
    FakeRun r;
    r.scenario_label = "ring";
    r.scenario = "ring";
    r.method = "marl_cavg";
    r.seed = s;
    r.ret = 10 * s;
    r.velocity = 3;
    r.automation_on_s = 10;
    runs.push_back(r);
  }
  fabricate(dir + "/sweep", runs);
  write_curves_and_spacetime(dir + "/sweep");
  suite::ReportOptions opt;
  opt.plot_script = std::string(CAVG_SOURCE_DIR) + "/tools/plot_report.py";
  suite::write_report(dir + "/sweep", out, opt);
  EXPECT_TRUE(fs::exists(out + "/tables.md"));
  EXPECT_TRUE(fs::exists(out + "/tables.csv"));
  // Only episode 0 of the lowest seed goes into the automation plots: 200 steps x 22 vehicles.
  std::ifstream st(out + "/data/spacetime.csv");
  int lines = 0;
  for (std::string l; std::getline(st, l);) ++lines;
  EXPECT_EQ(lines, 1 + 200 * 22);
  const std::string python =
      fs::exists("/usr/bin/python3") ? std::string("/usr/bin/python3") : std::string("python3");
  for (const char* png : {"curve_ring.png", "velocity_ring.png", "spacetime_ring_marl_cavg.png"}) {
    const std::string p = out + "/" + png;
    ASSERT_TRUE(fs::exists(p)) << p;
    EXPECT_GT(fs::file_size(p), 5000u) << p;
    // Independent check: the PNG read back has more than one colour, and a good share of
    // non-white pixels (a plot with data, not only a frame).
    const std::string cmd =
        python + " -c \"import sys, matplotlib; matplotlib.use('Agg'); "
                 "import matplotlib.image as m; im = m.imread(sys.argv[1])[..., :3]; "
                 "flat = im.reshape(-1, 3); "
                 "colours = len({tuple(p) for p in (flat * 255).astype(int)[::7]}); "
                 "ink = (flat.min(axis=1) < 0.9).mean(); "
                 "sys.exit(0 if colours > 10 and ink > 0.01 else 1)\" " + p;
    EXPECT_EQ(std::system(cmd.c_str()), 0) << p;
  }
  // The script's own self-test also proves it rejects blank images and empty data.
  const std::string self = python + " " + CAVG_SOURCE_DIR + "/tools/plot_report.py --selftest";
  EXPECT_EQ(std::system(self.c_str()), 0);
}

TEST(Report, OpenNetworkTablesHaveTheThroughputColumns) {
  const std::string dir = tmpdir("throughput");
  std::vector<FakeRun> runs;
  for (int i = 0; i < 2; ++i) {
    FakeRun r;
    r.scenario_label = "merge1";
    r.scenario = "merge";
    r.method = "marl_cavg";
    r.seed = i + 1;
    r.velocity = 6;
    r.outflow = 1560 + 40 * i;
    r.waiting = 20;
    r.velocity_waiting = 5;
    r.travel_time = 100 + 20 * i;  // mean 110, std sqrt(200)
    r.teleports = 2 * i;           // 0 and 2 over 2 episodes: 0 and 1 per episode
    runs.push_back(r);
    FakeRun ring = r;
    ring.scenario_label = "ring";
    ring.scenario = "ring";
    runs.push_back(ring);
  }
  fabricate(dir, runs);
  const suite::Tables t = suite::build_tables(suite::load_sweep(dir));
  auto rows = csv_rows(t.csv);
  auto tt = rows.at("main|merge1|marl_cavg|||travel_time");
  EXPECT_NEAR(d(tt[8]), 110.0, 1e-9);
  EXPECT_NEAR(d(tt[9]), std::sqrt(200.0), 1e-9);
  auto tp = rows.at("main|merge1|marl_cavg|||teleports_per_episode");
  EXPECT_NEAR(d(tp[8]), 0.5, 1e-9);
  const std::string& md = t.markdown;
  const std::string head =
      "| collisions / episode | outflow (veh/h) | waiting to enter (veh) | velocity, waiting at 0 "
      "(m/s) | travel time (s) | teleports / episode |";
  const auto merge_at = md.find("## merge1 (merge)");
  const auto ring_at = md.find("## ring (ring)");
  ASSERT_NE(merge_at, std::string::npos) << md;
  ASSERT_NE(ring_at, std::string::npos) << md;
  EXPECT_NE(md.find(head, merge_at), std::string::npos) << md;
  EXPECT_NE(md.find("| 1580.000 ± 28.284 | 20.000 ± 0.000 | 5.000 ± 0.000 | 110.000 ± 14.142 | "
                    "0.500 ± 0.707 |"),
            std::string::npos)
      << md;
  // The ring's table (closed network) stops at the collisions.
  const std::string ring_md = md.substr(ring_at, md.find("\n\n", md.find("|", ring_at)) - ring_at);
  EXPECT_EQ(ring_md.find("travel time"), std::string::npos) << ring_md;
}
