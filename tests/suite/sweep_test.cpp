// Sweep expansion, skipping, failure handling and kill -9 robustness, with the fake worker of
// sweep_fixture.hpp standing in for the cavg binary.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>
#include <fcntl.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/json.hpp"
#include "cavg/suite/sweep.hpp"
#include "sweep_fixture.hpp"

namespace fs = std::filesystem;
using namespace cavg;

using namespace sweep_test;

TEST(Suite, ExpandsScenariosMethodsSweptValuesSeedsWithOverridesInOrder) {
  const std::string root = tmpdir("expand");
  write(root + "/configs/ring.yaml", "seed: 1\nscenario:\n  name: ring\n");
  write(root + "/configs/eight.yaml", "seed: 1\nscenario:\n  name: figure_eight\n");
  write(root + "/suite.yaml",
        "name: heads\n"
        "scenarios:\n"
        "  ring: configs/ring.yaml\n"
        "  eight:\n"
        "    config: configs/eight.yaml\n"
        "    set: {traffic.penetration: 0.5}\n"
        "methods: [idm, marl_cavg]\n"
        "seeds: [3, 7]\n"
        "set:\n  train.episodes: 5\n  scenario.ring.length_m: [220, 270]\n"
        "sweep: {key: model.heads, values: [0, 4]}\n");
  const suite::Suite s = suite::load_suite(root + "/suite.yaml");
  EXPECT_EQ(s.name, "heads");
  ASSERT_EQ(s.scenarios.size(), 2u);
  EXPECT_EQ(s.scenarios[1].config_path, fs::path(root + "/configs/eight.yaml").string());
  const auto runs = suite::expand_suite(s, /*validate=*/true);
  ASSERT_EQ(runs.size(), 2u * 2u * 2u * 2u);
  EXPECT_EQ(runs[0].name, "ring__idm__heads-0__s3");
  EXPECT_EQ(runs[1].name, "ring__idm__heads-0__s7");
  EXPECT_EQ(runs[2].name, "ring__idm__heads-4__s3");
  EXPECT_EQ(runs[4].name, "ring__marl_cavg__heads-0__s3");
  EXPECT_EQ(runs[15].name, "eight__marl_cavg__heads-4__s7");
  const std::vector<std::string> want = {"train.episodes=5",       "scenario.ring.length_m=[220,270]",
                                         "traffic.penetration=0.5", "method.name=marl_cavg",
                                         "model.heads=4",          "seed=7"};
  EXPECT_EQ(runs[15].sets, want);
  EXPECT_EQ(runs[15].seed, 7u);
  EXPECT_EQ(runs[15].sweep_value, "4");

  // Steps: train + extra evals for learned methods, simulate for idm.
  suite::Suite se = s;
  se.eval_key = "env.target_speed_mps";
  se.eval_values = {"11.1"};
  se.eval_sets = {"eval.episodes=2"};
  suite::RunSpec r = runs[15];
  r.eval_values = se.eval_values;
  const auto steps = suite::run_steps(se, r, "/x");
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_EQ(steps[0].argv[0], "train");
  EXPECT_EQ(steps[0].output, "/x/eight__marl_cavg__heads-4__s7/eval/summary.json");
  const std::vector<std::string> eval_argv = {
      "eval", "--run", "/x/eight__marl_cavg__heads-4__s7", "--out",
      "/x/eight__marl_cavg__heads-4__s7/eval_11.1", "--set", "eval.episodes=2", "--set",
      "env.target_speed_mps=11.1"};
  EXPECT_EQ(steps[1].argv, eval_argv);
  suite::RunSpec ri = runs[0];
  ri.eval_values = se.eval_values;
  const auto isteps = suite::run_steps(se, ri, "/x");
  EXPECT_EQ(isteps[0].argv[0], "simulate");
  EXPECT_EQ(isteps[0].output, "/x/ring__idm__heads-0__s3/summary.json");
  EXPECT_EQ(isteps[1].argv[0], "simulate");
  EXPECT_EQ(isteps[1].argv.back(), "env.target_speed_mps=11.1");
}

TEST(Suite, SeedCountAndErrorsNameTheKey) {
  const std::string root = tmpdir("errors");
  write(root + "/ring.yaml", "seed: 1\nscenario:\n  name: ring\n");
  const suite::Suite s =
      suite::parse_suite("scenarios: {ring: ring.yaml}\nmethods: [ppo]\nseeds: 3\n", "s.yaml", root);
  const std::vector<std::uint64_t> seeds = {1, 2, 3};
  EXPECT_EQ(s.seeds, seeds);
  auto err = [&](const std::string& text) -> std::string {
    try {
      suite::expand_suite(suite::parse_suite(text, "s.yaml", root), true);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(err("scenarios: {ring: ring.yaml}\nmethods: [dqn]\nseeds: 1\n").find("methods"),
            std::string::npos);
  EXPECT_NE(err("scenarios: {ring: ring.yaml}\nmethods: [ppo]\nseeds: 1\nbogus: 1\n")
                .find("'bogus'"),
            std::string::npos);
  EXPECT_NE(err("scenarios: {ring: ring.yaml}\nmethods: [ppo]\n").find("seeds"),
            std::string::npos);
  // A bad override fails at expansion (the run's config is validated like the file itself).
  EXPECT_NE(err("scenarios: {ring: ring.yaml}\nmethods: [ppo]\nseeds: 1\nset: {train.epizodes: 1}\n")
                .find("train.epizodes"),
            std::string::npos);
  EXPECT_NE(err("scenarios: {ring: missing.yaml}\nmethods: [ppo]\nseeds: 1\n").find("missing.yaml"),
            std::string::npos);
  // Values that sanitize to the same directory name are refused.
  EXPECT_NE(err("scenarios: {ring: ring.yaml}\nmethods: [ppo]\nseeds: 1\n"
                "sweep: {key: sumo.network_dir, values: ['a b', 'a/b']}\n")
                .find("share the directory"),
            std::string::npos);
}

TEST(Sweep, RunsEverythingOnceThenSkipsCompleteRuns) {
  Fixture f = make_fixture("skip", 3, "eval: {key: env.target_speed_mps, values: [5, 11.1]}\n");
  const suite::Suite s = suite::load_suite(f.suite_path);
  const auto runs = suite::expand_suite(s, true);
  ASSERT_EQ(runs.size(), 6u);
  const auto r1 = suite::run_sweep(s, runs, f.out, options(f, 2));
  EXPECT_EQ(r1.complete, 6);
  EXPECT_EQ(r1.failed, 0);
  EXPECT_EQ(r1.skipped, 0);
  expect_all_complete(f, runs);
  auto c = counts(f);
  EXPECT_EQ(c.size(), 6u * 3u);  // main + 2 extra evaluations per run
  for (const auto& [k, n] : c) EXPECT_EQ(n, 1) << k;
  EXPECT_EQ(c.count("ring__marl_cavg__s2+eval_11.1"), 1u);
  // The child got the run's overrides and its output went to RUN/log.txt.
  const std::string argv = read_lines(f.out + "/ring__marl_cavg__s2/argv.txt").at(0);
  EXPECT_NE(argv.find("train --config " + fs::path(f.root + "/configs/ring.yaml").string()),
            std::string::npos);
  EXPECT_NE(argv.find("--set train.episodes=2 --set method.name=marl_cavg --set seed=2"),
            std::string::npos);
  const auto log = read_lines(f.out + "/ring__marl_cavg__s2/log.txt");
  ASSERT_GE(log.size(), 4u);
  EXPECT_EQ(log[0].rfind("$ " + f.script + " train", 0), 0u);

  // Second invocation: nothing runs again; index.csv keeps each run's wall time from the
  // invocation that ran it and says it was already complete.
  const auto first = read_index(f.out);
  const auto r2 = suite::run_sweep(s, runs, f.out, options(f, 2));
  EXPECT_EQ(r2.complete, 6);
  EXPECT_EQ(r2.skipped, 6);
  for (const auto& [k, n] : counts(f)) EXPECT_EQ(n, 1) << k;
  const auto second = read_index(f.out);
  ASSERT_EQ(second.size(), first.size());
  for (std::size_t i = 0; i < second.size(); ++i) {
    EXPECT_GT(std::stod(first[i].at("wall_s")), 0.0) << first[i].at("run");
    EXPECT_EQ(second[i].at("wall_s"), first[i].at("wall_s")) << second[i].at("run");
    EXPECT_EQ(second[i].at("note"), "already complete");
    EXPECT_EQ(first[i].at("note"), "");
  }

  // A missing extra evaluation is redone alone, without retraining.
  fs::remove_all(f.out + "/ring__marl_cavg__s1/eval_5");
  const auto r3 = suite::run_sweep(s, runs, f.out, options(f, 2));
  EXPECT_EQ(r3.skipped, 5);
  c = counts(f);
  EXPECT_EQ(c["ring__marl_cavg__s1+eval_5"], 2);
  EXPECT_EQ(c["ring__marl_cavg__s1"], 1);
  expect_all_complete(f, runs);
}

TEST(Sweep, KilledRunIsRecordedFailedThenRedoneFromScratch) {
  Fixture f = make_fixture("failed", 2);
  setenv("FAKE_FAIL", "ring__marl_cavg__s1", 1);
  const suite::Suite s = suite::load_suite(f.suite_path);
  const auto runs = suite::expand_suite(s, true);
  const auto r1 = suite::run_sweep(s, runs, f.out, options(f, 2));
  EXPECT_EQ(r1.failed, 1);
  EXPECT_EQ(r1.complete, 3);  // the others still ran
  const auto rows = read_index(f.out);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[2].at("run"), "ring__marl_cavg__s1");
  EXPECT_EQ(rows[2].at("status"), "failed");
  EXPECT_NE(rows[2].at("note").find("signal 9"), std::string::npos);
  EXPECT_TRUE(fs::exists(f.out + "/ring__marl_cavg__s1/junk.txt"));

  const auto r2 = suite::run_sweep(s, runs, f.out, options(f, 2));  // fails only once
  EXPECT_EQ(r2.failed, 0);
  EXPECT_EQ(r2.skipped, 3);
  expect_all_complete(f, runs);
  EXPECT_FALSE(fs::exists(f.out + "/ring__marl_cavg__s1/junk.txt"));  // fresh restart
  for (const auto& [k, n] : counts(f)) EXPECT_EQ(n, 1) << k;
  unsetenv("FAKE_FAIL");
}

TEST(Sweep, KillNineMidwayThenRerunCompletesEveryRunExactlyOnce) {
  Fixture f = make_fixture("kill9", 6);  // 12 runs
  setenv("FAKE_SLEEP", "0.25", 1);
  const suite::Suite s = suite::load_suite(f.suite_path);
  const auto runs = suite::expand_suite(s, true);
  ASSERT_EQ(runs.size(), 12u);

  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const auto r = suite::run_sweep(s, runs, f.out, options(f, 2));
    _exit(r.failed ? 1 : 0);
  }
  // Kill the sweep once 3 runs have completed.
  const auto t0 = std::chrono::steady_clock::now();
  int done = 0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30)) {
    done = 0;
    for (const auto& [k, n] : counts(f)) done += n;
    if (done >= 3) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int st = 0;
  ASSERT_EQ(waitpid(pid, &st, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(st));
  int at_kill = 0;
  for (const auto& [k, n] : counts(f)) at_kill += n;
  EXPECT_GE(at_kill, 3);
  EXPECT_LT(at_kill, 12) << "the sweep finished before it was killed: the test tested nothing";

  // Rerun the same sweep: it waits for the killed sweep's orphans instead of duplicating them.
  const auto r = suite::run_sweep(s, runs, f.out, options(f, 2));
  wait_for_locks(f.out);
  EXPECT_EQ(r.failed, 0);
  EXPECT_EQ(r.complete, 12);
  EXPECT_GE(r.skipped, at_kill);
  expect_all_complete(f, runs);
  const auto c = counts(f);
  EXPECT_EQ(c.size(), 12u);
  for (const auto& [k, n] : c) EXPECT_EQ(n, 1) << k << " ran " << n << " times";
  unsetenv("FAKE_SLEEP");
}

TEST(Sweep, ConcurrentSweepsOnOneDirectoryShareTheWork) {
  Fixture f = make_fixture("concurrent", 4);
  setenv("FAKE_SLEEP", "0.1", 1);
  const suite::Suite s = suite::load_suite(f.suite_path);
  const auto runs = suite::expand_suite(s, true);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) _exit(suite::run_sweep(s, runs, f.out, options(f, 2)).failed ? 1 : 0);
  const auto r = suite::run_sweep(s, runs, f.out, options(f, 2));
  int st = 0;
  ASSERT_EQ(waitpid(pid, &st, 0), pid);
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  EXPECT_EQ(r.failed, 0);
  wait_for_locks(f.out);
  for (const auto& [k, n] : counts(f)) EXPECT_EQ(n, 1) << k;
  EXPECT_EQ(counts(f).size(), runs.size());
  unsetenv("FAKE_SLEEP");
}

TEST(Suite, EveryPaperSuiteExpandsAndValidates) {
  const fs::path dir = fs::path(CAVG_SOURCE_DIR) / "experiments" / "paper";
  std::map<std::string, std::size_t> sizes;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.path().extension() != ".yaml") continue;
    const suite::Suite s = suite::load_suite(e.path().string());
    const auto runs = suite::expand_suite(s, /*validate=*/true);
    sizes[fs::relative(e.path(), dir).string()] = runs.size();
  }
  EXPECT_EQ(sizes.at("tables.yaml"), 180u);
  EXPECT_EQ(sizes.at("reduced/tables.yaml"), 54u);
  EXPECT_EQ(sizes.at("reduced/heads.yaml"), 18u);
  EXPECT_EQ(sizes.at("reduced/adjacency.yaml"), 9u);
  EXPECT_EQ(sizes.at("target_speed.yaml"), 50u);
  EXPECT_EQ(sizes.at("heads.yaml"), 60u);
}

// A failure note holding commas and quotes survives index.csv (RFC 4180 quoting) and reaches the
// report's reader intact.
TEST(Sweep, IndexQuotesNotesWithCommasAndQuotes) {
  Fixture f = make_fixture("index_quotes", 1);
  const suite::Suite s = suite::load_suite(f.suite_path);
  const auto runs = suite::expand_suite(s, true);
  std::vector<suite::RunOutcome> outcomes(runs.size());
  outcomes[1].status = suite::RunStatus::kFailed;
  outcomes[1].note = "exit 1, see \"log.txt\", twice";
  const std::string text = suite::index_csv(s, runs, outcomes);
  EXPECT_NE(text.find("\"exit 1, see \"\"log.txt\"\", twice\""), std::string::npos) << text;
  write(f.out + "/index.csv", text);
  const auto rows = read_index(f.out);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].at("note"), "exit 1, see \"log.txt\", twice");
  EXPECT_EQ(rows[1].at("status"), "failed");
  EXPECT_EQ(rows[0].at("note"), "");
}
