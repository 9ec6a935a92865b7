// Report arithmetic on fabricated sweep directories: means, sample stds, the tables and curves.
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
#include "report_fixture.hpp"

namespace fs = std::filesystem;
using namespace cavg;

using namespace report_fixture;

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

TEST(Report, MissingIndexIsAnInputError) {
  const std::string dir = tmpdir("missing");
  EXPECT_THROW(suite::load_sweep(dir), InputError);
}

// scenarios.md section 8: an open network's table has the throughput columns (outflow, waiting
// vehicles, velocity counting the waiting, travel time, teleports) beside the paper's velocity;
// a closed network's does not.
