// Report arithmetic on fabricated sweep directories, and the plots (non-blank PNGs).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/suite/report.hpp"
#include "cavg/suite/sweep.hpp"

namespace fs = std::filesystem;
using namespace cavg;

namespace {

std::string tmpdir(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("cavg_test_report_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

void write(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path) << text;
}

struct FakeRun {
  std::string scenario_label, scenario, method, sweep_key, sweep_value, status = "complete";
  int seed = 1;
  double velocity = 0, acc = 0, ret = 0, outflow = 0, automation_on_s = 0;
  double waiting = -1;  // waiting_to_enter_mean; < 0: absent (summaries written before it)
  double velocity_waiting = -1;  // velocity_with_waiting_mps; < 0: absent (likewise)
  double travel_time = -1;       // travel_time_mean_s; < 0: absent (likewise)
  int teleports = -1;            // teleports; < 0: absent (likewise)
  int collisions = 0, episodes = 2;
  std::map<std::string, double> eval_returns;  // eval value -> return_mean
  std::string name() const {
    return scenario_label + "__" + method +
           (sweep_key.empty() ? "" : "__" + sweep_key.substr(sweep_key.rfind('.') + 1) + "-" +
                                         sweep_value) +
           "__s" + std::to_string(seed);
  }
};

std::string summary(const FakeRun& r, double ret) {
  std::ostringstream s;
  s.precision(17);
  s << "{\n  \"scenario\": \"" << r.scenario << "\",\n  \"method\": \"" << r.method
    << "\",\n  \"seed\": " << r.seed << ",\n  \"episodes\": " << r.episodes
    << ",\n  \"velocity_mean_mps\": " << r.velocity << ",\n  \"velocity_std_mps\": 0.1"
    << ",\n  \"accel_abs_mean_mps2\": " << r.acc << ",\n  \"return_mean\": " << ret
    << ",\n  \"return_std\": 1.0,\n  \"collisions\": " << r.collisions
    << ",\n  \"outflow_vph\": " << r.outflow << ",\n  \"automation_on_s\": " << r.automation_on_s;
  if (r.waiting >= 0) s << ",\n  \"waiting_to_enter_mean\": " << r.waiting;
  if (r.velocity_waiting >= 0) s << ",\n  \"velocity_with_waiting_mps\": " << r.velocity_waiting;
  if (r.travel_time >= 0) s << ",\n  \"travel_time_mean_s\": " << r.travel_time;
  if (r.teleports >= 0) s << ",\n  \"teleports\": " << r.teleports;
  s
    << ",\n  \"sumo_version\": \"1.15.0\",\n  \"config_hash\": \"00\",\n"
    << "  \"episode_returns\": [1, 2],\n  \"episode_velocity_mps\": [3, 4]\n}\n";
  return s.str();
}

// Writes the run directories and index.csv (the format of suite::index_csv).
void fabricate(const std::string& dir, const std::vector<FakeRun>& runs,
               const std::string& eval_key = "", const std::string& eval_values = "") {
  std::string index = std::string(suite::kIndexHeader) + "\n";
  for (const auto& r : runs) {
    const std::string rel = r.name() + (r.method == "idm" ? "/summary.json" : "/eval/summary.json");
    if (r.status == "complete") write(dir + "/" + rel, summary(r, r.ret));
    for (const auto& [v, ret] : r.eval_returns)
      write(dir + "/" + r.name() + "/eval_" + v + "/summary.json", summary(r, ret));
    index += r.name() + "," + r.scenario_label + "," + r.method + "," + r.sweep_key + "," +
             r.sweep_value + "," + std::to_string(r.seed) + "," + r.status + ",1.0," + rel + "," +
             (r.eval_returns.empty() ? "" : eval_key) + "," +
             (r.eval_returns.empty() ? "" : eval_values) + ",\n";
  }
  write(dir + "/index.csv", index);
}

// tables.csv rows keyed by "table|scenario|method|sweep_value|eval_value|metric".
std::map<std::string, std::vector<std::string>> csv_rows(const std::string& csv) {
  std::map<std::string, std::vector<std::string>> out;
  std::stringstream ss(csv);
  std::string line;
  std::getline(ss, line);
  EXPECT_EQ(line,
            "table,scenario,method,sweep_key,sweep_value,eval_key,eval_value,metric,mean,std,n,"
            "paper_mean,paper_std");
  while (std::getline(ss, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    if (line.back() == ',') f.push_back("");
    EXPECT_EQ(f.size(), 13u) << line;
    out[f[0] + "|" + f[1] + "|" + f[2] + "|" + f[4] + "|" + f[6] + "|" + f[7]] = f;
  }
  return out;
}

double d(const std::string& s) { return s.empty() ? NAN : std::stod(s); }

}  // namespace

TEST(Report, MeanAndSampleStd) {
  // {1, 2, 6}: mean 3, squared deviations 4 + 1 + 9 = 14, sample variance 14 / 2 = 7.
  const suite::Stat s = suite::mean_std({1.0, 2.0, NAN, 6.0});
  EXPECT_EQ(s.n, 3);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_NEAR(s.std, std::sqrt(7.0), 1e-12);
  const suite::Stat one = suite::mean_std({5.0});
  EXPECT_EQ(one.n, 1);
  EXPECT_DOUBLE_EQ(one.mean, 5.0);
  EXPECT_TRUE(std::isnan(one.std));
  EXPECT_EQ(suite::mean_std({}).n, 0);
}

namespace {

// The runs of the main table: marl_cavg on the ring (3 seeds), idm, a failed seed, and mappo on
// the merge (2 seeds).
std::vector<FakeRun> main_table_runs() {
  std::vector<FakeRun> runs;
  // marl_cavg on the ring, 3 seeds.
  const double vel[] = {3.0, 3.5, 4.0}, acc[] = {0.2, 0.4, 0.6}, ret[] = {100, 200, 600};
  const int coll[] = {0, 1, 2};
  for (int i = 0; i < 3; ++i) {
    FakeRun r;
    r.scenario_label = "ring";
    r.scenario = "ring";
    r.method = "marl_cavg";
    r.seed = i + 1;
    r.velocity = vel[i];
    r.acc = acc[i];
    r.ret = ret[i];
    r.collisions = coll[i];
    runs.push_back(r);
  }
  FakeRun idm = runs[0];
  idm.method = "idm";
  idm.velocity = 2.5;
  runs.push_back(idm);
  FakeRun failed = runs[0];
  failed.seed = 4;
  failed.status = "failed";  // excluded from the statistics
  runs.push_back(failed);
  // merge: 2 seeds of mappo, outflow 1500 and 1700.
  for (int i = 0; i < 2; ++i) {
    FakeRun r;
    r.scenario_label = "merge1";
    r.scenario = "merge";
    r.method = "mappo";
    r.seed = i + 1;
    r.velocity = 5;
    r.outflow = 1500 + 200 * i;
    r.waiting = 2.0 + 2.0 * i;
    if (i == 0) r.velocity_waiting = 4.0;  // the second seed's summary predates the field
    runs.push_back(r);
  }
  return runs;
}

}  // namespace

TEST(Report, MainTableHandComputedMeansAndStdsBesideThePaper) {
  const std::string dir = tmpdir("main");
  const std::vector<FakeRun> runs = main_table_runs();
  fabricate(dir, runs);

  const suite::SweepData sw = suite::load_sweep(dir);
  ASSERT_EQ(sw.runs.size(), 7u);
  EXPECT_FALSE(sw.runs[4].complete);
  const suite::Tables t = suite::build_tables(sw);
  auto rows = csv_rows(t.csv);
  // velocity {3, 3.5, 4}: mean 3.5, sample std sqrt((0.25 + 0 + 0.25) / 2) = 0.5
  auto v = rows.at("main|ring|marl_cavg|||velocity_mps");
  EXPECT_NEAR(d(v[8]), 3.5, 1e-9);
  EXPECT_NEAR(d(v[9]), 0.5, 1e-9);
  EXPECT_EQ(v[10], "3");
  EXPECT_NEAR(d(v[11]), 3.391, 1e-9);  // paper velocity
  EXPECT_NEAR(d(v[12]), 0.092, 1e-9);
  // acc {0.2, 0.4, 0.6}: mean 0.4, std 0.2; paper 0.835 (0.171) in 0.1 m/s^2 -> 0.0835 (0.0171)
  auto a = rows.at("main|ring|marl_cavg|||acc_mps2");
  EXPECT_NEAR(d(a[8]), 0.4, 1e-9);
  EXPECT_NEAR(d(a[9]), 0.2, 1e-9);
  EXPECT_NEAR(d(a[11]), 0.0835, 1e-9);
  EXPECT_NEAR(d(a[12]), 0.0171, 1e-9);
  // return {100, 200, 600}: mean 300, squared deviations 40000 + 10000 + 90000, / 2 -> 70000
  auto r = rows.at("main|ring|marl_cavg|||return");
  EXPECT_NEAR(d(r[8]), 300.0, 1e-9);
  EXPECT_NEAR(d(r[9]), std::sqrt(70000.0), 1e-6);
  EXPECT_NEAR(d(r[11]), 2593.99, 1e-9);
  // collisions per episode {0, 0.5, 1}: mean 0.5, std 0.5
  auto c = rows.at("main|ring|marl_cavg|||collisions_per_episode");
  EXPECT_NEAR(d(c[8]), 0.5, 1e-9);
  EXPECT_NEAR(d(c[9]), 0.5, 1e-9);
  // idm: a single seed, no std; paper's idm has none either
  auto iv = rows.at("main|ring|idm|||velocity_mps");
  EXPECT_NEAR(d(iv[8]), 2.5, 1e-9);
  EXPECT_EQ(iv[9], "");
  EXPECT_NEAR(d(iv[11]), 2.754, 1e-9);
  EXPECT_EQ(iv[12], "");
  // merge outflow {1500, 1700}: mean 1600, std sqrt(2 * 100^2 / 1) = 141.42...
  auto o = rows.at("main|merge1|mappo|||outflow_vph");
  EXPECT_NEAR(d(o[8]), 1600.0, 1e-9);
  EXPECT_NEAR(d(o[9]), std::sqrt(20000.0), 1e-9);
  EXPECT_NEAR(d(rows.at("main|merge1|mappo|||return")[11]), 365.732, 1e-9);
  // waiting to enter {2, 4}: mean 3, std sqrt(2); the ring's summaries have no such field
  auto w = rows.at("main|merge1|mappo|||waiting_to_enter");
  EXPECT_NEAR(d(w[8]), 3.0, 1e-9);
  EXPECT_NEAR(d(w[9]), std::sqrt(2.0), 1e-9);
  EXPECT_EQ(w[10], "2");
  EXPECT_EQ(rows.at("main|ring|marl_cavg|||waiting_to_enter")[10], "0");
  // velocity with the waiting counted: only the seed whose summary has it
  auto vw = rows.at("main|merge1|mappo|||velocity_with_waiting");
  EXPECT_NEAR(d(vw[8]), 4.0, 1e-9);
  EXPECT_EQ(vw[10], "1");
}

TEST(Report, MainTableMarkdownShowsTheSameCells) {
  const std::string dir = tmpdir("main_md");
  fabricate(dir, main_table_runs());
  const suite::Tables t = suite::build_tables(suite::load_sweep(dir));
  // Markdown: the cells of the test above, the counts, and the stated readings.
  const std::string& md = t.markdown;
  EXPECT_NE(md.find("| marl_cavg | 3 | 3.500 ± 0.500 | 3.391 ± 0.092 | 0.4000 ± 0.2000 | "
                    "0.0835 ± 0.0171 | 300.000 ± 264.575 | 2593.990 ± 51.820 | 0.500 ± 0.500 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| idm | 1 | 2.500 | 2.754 | 0.2000 | 0.3318 | 100.000 | 424.120 |"), std::string::npos) << md;
  EXPECT_NE(md.find("1600.000 ± 141.421 | 3.000 ± 1.414 | 4.000 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| velocity, waiting at 0 (m/s) |"), std::string::npos) << md;
  EXPECT_NE(md.find("1 failed"), std::string::npos);
  EXPECT_NE(md.find("sample standard deviation"), std::string::npos);
  EXPECT_NE(md.find("read here as 0.1 m/s^2"), std::string::npos);
}

TEST(Report, SweptKeyAndExtraEvaluationTables) {
  const std::string dir = tmpdir("swept");
  std::vector<FakeRun> runs;
  for (const std::string heads : {"0", "8"})
    for (int s = 1; s <= 2; ++s) {
      FakeRun r;
      r.scenario_label = "ring";
      r.scenario = "ring";
      r.method = "marl_cavg";
      r.sweep_key = "model.heads";
      r.sweep_value = heads;
      r.seed = s;
      r.ret = (heads == "0" ? 10.0 : 20.0) + s;  // {11, 12} and {21, 22}
      r.eval_returns = {{"5", r.ret * 2}, {"11.1", r.ret / 2}};
      runs.push_back(r);
    }
  fabricate(dir, runs, "env.target_speed_mps", "5;11.1");
  const suite::Tables t = suite::build_tables(suite::load_sweep(dir));
  auto rows = csv_rows(t.csv);
  auto h8 = rows.at("sweep|ring|marl_cavg|8||return");
  EXPECT_NEAR(d(h8[8]), 21.5, 1e-9);
  EXPECT_NEAR(d(h8[9]), std::sqrt(0.5), 1e-9);  // (0.25 + 0.25) / 1
  EXPECT_NEAR(d(h8[11]), 2624.20, 1e-9);         // the paper's 8-head ablation
  // Extra evaluation at 5: returns {42, 44}: mean 43 vs base 21.5 -> +100 %.
  auto e5 = rows.at("eval|ring|marl_cavg|8|5|return");
  EXPECT_NEAR(d(e5[8]), 43.0, 1e-9);
  EXPECT_NEAR(d(rows.at("eval|ring|marl_cavg|8|5|return_change_pct")[8]), 100.0, 1e-9);
  EXPECT_NEAR(d(rows.at("eval|ring|marl_cavg|0|11.1|return_change_pct")[8]), -50.0, 1e-9);
  EXPECT_NE(t.markdown.find("| paper (marl_cavg) | 2423.190 ± 39.193 | 2624.200 ± 41.213 |"),
            std::string::npos)
      << t.markdown;
  EXPECT_NE(t.markdown.find("43.000 ± 1.414 (+100.0 %)"), std::string::npos) << t.markdown;
}

TEST(Report, LearningCurvesAverageAcrossSeedsPerEpisode) {
  const std::string dir = tmpdir("curves");
  std::vector<FakeRun> runs;
  for (int s = 1; s <= 2; ++s) {
    FakeRun r;
    r.scenario_label = "ring";
    r.scenario = "ring";
    r.method = "mappo";
    r.seed = s;
    runs.push_back(r);
  }
  fabricate(dir, runs);
  const std::string head =
      "update,episodes,env_steps,wall_s,return_mean,velocity_mean_mps,accel_abs_mean_mps2,"
      "collisions,policy_loss\n";
  write(dir + "/ring__mappo__s1/metrics.csv", head + "1,1,10,0.1,-5,3,0.1,0,0.5\n2,2,20,0.2,1,3,0.1,0,0.5\n");
  write(dir + "/ring__mappo__s2/metrics.csv", head + "1,1,10,0.1,-3,3,0.1,0,0.5\n2,2,20,0.2,5,3,0.1,0,0.5\n");
  const std::string csv = suite::learning_curves_csv(suite::load_sweep(dir));
  // episode 1: {-5, -3} -> mean -4, std sqrt(2); episode 2: {1, 5} -> 3, std sqrt(8)
  EXPECT_EQ(csv,
            "scenario,sweep_value,method,episodes,return_mean,return_std,n\n"
            "ring,,mappo,1,-4,1.41421356,2\n"
            "ring,,mappo,2,3,2.82842712,2\n");
}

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

TEST(Report, MissingIndexIsAnInputError) {
  const std::string dir = tmpdir("missing");
  EXPECT_THROW(suite::load_sweep(dir), InputError);
}

// scenarios.md section 8: an open network's table has the throughput columns (outflow, waiting
// vehicles, velocity counting the waiting, travel time, teleports) beside the paper's velocity;
// a closed network's does not.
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
