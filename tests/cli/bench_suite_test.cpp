// `cavg bench --suite`: probes of a real suite, its projection, and its usage errors.
#include <gtest/gtest.h>

#include <fstream>
#include <map>

#include "cavg/common/json.hpp"
#include "cli_util.hpp"

using namespace cavg_test;

TEST(BenchSuite, ProbesEveryScenarioMethodAndProjectsTheSuite) {
  const std::string dir = fresh_dir("bench_suite");
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/suite.yaml")
      << "name: probe-test\nscenarios:\n  ring:\n    config: " << repo("experiments/ring-v0.yaml")
      << "\n    set: {env.horizon: 200, env.warmup_steps: 10}\n"
         "methods: [idm, ppo]\nseeds: 3\nset:\n  train.episodes: 10\n  eval.episodes: 2\n";
  const CliResult r = run_cavg("bench --suite " + dir + "/suite.yaml --jobs 2 --json --out " + dir +
                               "/probes");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string json = r.out.substr(r.out.find('{'));
  std::map<std::string, double> num;
  std::map<std::string, std::string> str;
  // The top-level scalars (the probes are a nested object, read below from the text).
  const std::string top = json.substr(0, json.find("\"probes\"")) + "\"end\": 0}";
  cavg::read_json_scalars(top, "bench", num, str);
  EXPECT_EQ(str["suite"], "probe-test");
  EXPECT_EQ(num["runs"], 6);
  EXPECT_EQ(num["jobs"], 2);
  EXPECT_GT(num["cpu_s"], 0);
  // 6 runs on 2 workers: at least half the sum, at most the sum.
  EXPECT_GE(num["projected_wall_s"], 0.5 * num["cpu_s"] - 1e-9);
  EXPECT_LE(num["projected_wall_s"], num["cpu_s"] + 1e-9);
  EXPECT_NE(json.find("\"ring/idm\""), std::string::npos);
  EXPECT_NE(json.find("\"ring/ppo\""), std::string::npos);
  // The ppo probe trained 3 episodes and evaluated 1; the idm probe simulated 1 episode.
  const std::string probe = dir + "/probes/suite/ring__ppo__s1";
  EXPECT_EQ(count_lines(slurp(probe + "/metrics.csv")), 4);
  EXPECT_TRUE(std::filesystem::exists(probe + "/eval1/summary.json"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/probes/suite/ring__idm__s1/summary.json"));
  std::filesystem::remove_all(dir);
}

TEST(BenchSuite, UsageErrorsNameTheFlag) {
  CliResult r = run_cavg("bench --jobs 2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--jobs needs --suite"), std::string::npos) << r.err;
  r = run_cavg("bench --suite nowhere.yaml --only env");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--suite and --only exclude each other"), std::string::npos) << r.err;
  r = run_cavg("bench --suite /nonexistent/suite.yaml");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/nonexistent/suite.yaml"), std::string::npos) << r.err;
  r = run_cavg("bench --reps 0 --only env");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--reps must be at least 1"), std::string::npos) << r.err;
}
