// A test-only method, registered here with one register_method() call and nothing else: it is
// listed by `cavg methods --json`, trains, writes its checkpoint, resumes exactly, and runs as a
// method of a sweep. It is an on-policy method with its own default (model.hidden 16 unless
// given) and MARL-CAVG's actor-critic: the registry fills in the PPO family's algorithm and
// loader. Every command runs cavg::cli::run_main() in a forked child (one SUMO per process).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "cavg/common/csv.hpp"
#include "cavg/rl/methods.hpp"
#include "cavg/suite/sweep.hpp"
#include "cli/args.hpp"
#include "cli_util.hpp"
#include "run_forked.hpp"

using namespace cavg_test;
namespace fs = std::filesystem;

namespace {

std::unique_ptr<cavg::rl::ActorCritic> test_policy(const cavg::ModelConfig& model,
                                                   const cavg::env::EnvDims& dims,
                                                   std::uint64_t seed) {
  cavg::Config marl;
  marl.method.name = "marl_cavg";
  return cavg::rl::method_entry(marl).policy(model, dims, seed);
}

const bool kRegistered = cavg::rl::register_method(
    {{"test_small_cavg", cavg::MethodFamily::kOnPolicy, true, "train.ppo",
      [](cavg::Config& c, const std::set<std::string>& given) {
        if (!given.count("model.hidden")) c.model.hidden = 16;
      }},
     &test_policy, {}, {}, {}});

CliResult run_forked(const std::vector<std::string>& args) {
  return cavg_test::run_forked(args, "method");
}

// A short ring run of the test method (2 episodes; evaluation 1 episode).
std::string write_config(const std::string& dir) {
  fs::create_directories(dir);
  const std::string path = dir + "/test_method.yaml";
  std::ofstream(path) << "seed: 3\nscenario: {name: ring}\n"
                         "traffic: {vehicles: 22, penetration: 0.55}\n"
                         "env: {horizon: 60, warmup_steps: 20}\n"
                         "model: {heads: 2, head_dim: 4}\n"
                         "method: {name: test_small_cavg}\n"
                         "train: {episodes: 2, epochs: 1, minibatch: 256, checkpoint_every: 1}\n"
                         "eval: {episodes: 1}\n";
  return path;
}

// metrics.csv without its timing columns (wall_s, *_per_s): what an exact resume reproduces.
std::string deterministic_metrics(const std::string& file) {
  const std::vector<std::vector<std::string>> rows = cavg::parse_csv(slurp(file), file);
  std::string out;
  for (const std::vector<std::string>& cells : rows) {
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const std::string& name = rows[0][i];
      if (name != "wall_s" && name.find("_per_s") == std::string::npos) out += cells[i] + ",";
    }
    out += "\n";
  }
  return out;
}

}  // namespace

TEST(TestMethod, IsListedByTheRegistry) {
  ASSERT_TRUE(kRegistered);
  const CliResult r = run_forked({"methods", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("{\"name\": \"test_small_cavg\", \"family\": \"on_policy\", \"trains\": "
                       "true, \"section\": \"train.ppo\"}"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("\"marl_cavg\""), std::string::npos) << r.out;
}

TEST(TestMethod, TrainsCheckpointsAndResumesExactly) {
  const std::string dir = fresh_dir("test_method");
  const std::string cfg = write_config(dir);
  // Uninterrupted: 3 episodes (3 updates).
  CliResult r = run_forked({"train", "--config", cfg, "--out", dir + "/whole", "--set",
                            "train.episodes=3"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir + "/whole/checkpoints/latest.ckpt"));
  EXPECT_TRUE(fs::exists(dir + "/whole/eval/summary.json"));
  const std::string yaml = slurp(dir + "/whole/config.yaml");
  EXPECT_NE(yaml.find("name: test_small_cavg"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("hidden: 16"), std::string::npos) << yaml;  // the method's default
  // 2 episodes, then resumed to 3.
  r = run_forked({"train", "--config", cfg, "--out", dir + "/split"});
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_forked({"train", "--resume", dir + "/split", "--set", "train.episodes=3"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string whole = deterministic_metrics(dir + "/whole/metrics.csv");
  EXPECT_EQ(count_lines(whole), 4) << whole;  // header + 3 updates
  EXPECT_EQ(deterministic_metrics(dir + "/split/metrics.csv"), whole);
  EXPECT_EQ(slurp(dir + "/split/seeds.csv"), slurp(dir + "/whole/seeds.csv"));
  EXPECT_TRUE(fs::exists(dir + "/split/eval/summary.json"));
  fs::remove_all(dir);
}

TEST(TestMethod, RunsInASweep) {
  const std::string dir = fresh_dir("test_method_sweep");
  const std::string cfg = write_config(dir);
  const cavg::suite::Suite suite = cavg::suite::parse_suite(
      "name: t\nscenarios: {ring: " + cfg + "}\nmethods: [idm, test_small_cavg]\nseeds: 1\n",
      "suite.yaml", dir);
  const std::vector<cavg::suite::RunSpec> runs = cavg::suite::expand_suite(suite, true);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[1].method, "test_small_cavg");
  EXPECT_EQ(cavg::suite::summary_relpath(runs[1]), "eval/summary.json");  // it trains
  // The sweep's own step of that run, through the command line.
  const std::vector<cavg::suite::RunStep> steps = cavg::suite::run_steps(suite, runs[1], dir);
  ASSERT_FALSE(steps.empty());
  EXPECT_EQ(steps[0].argv[0], "train");
  const CliResult r = run_forked(steps[0].argv);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(steps[0].output)) << steps[0].output;
  fs::remove_all(dir);
}
