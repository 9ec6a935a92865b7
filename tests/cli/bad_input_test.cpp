// Bad input to the CLI: a one-line error naming the key or file, exit code 2, and no output files
// left behind as if complete.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <vector>

#include "cli_util.hpp"

using namespace cavg_test;
namespace fs = std::filesystem;

namespace {

std::string write_config(const std::string& name, const std::string& text) {
  const std::string path = fresh_dir(name) + ".yaml";
  std::ofstream(path) << text;
  return path;
}

// No result file of simulate exists under its final name.
void expect_no_results(const std::string& out) {
  for (const char* f : {"summary.json", "spacetime.csv", "config.yaml", "sumo.txt"})
    EXPECT_FALSE(fs::exists(out + "/" + f)) << f;
}

}  // namespace

TEST(BadInput, UnknownConfigKey) {
  const std::string cfg = write_config("unknown", "scenario: {name: ring}\nenv:\n  horizn: 10\n");
  const std::string out = fresh_dir("unknown_out");
  const CliResult r = run_cavg("simulate --config " + cfg + " --out " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("'env.horizn'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(cfg + ":3"), std::string::npos) << r.err;
  expect_no_results(out);
}

TEST(BadInput, WrongType) {
  const std::string cfg = write_config("type", "traffic: {vehicles: many}\n");
  const std::string out = fresh_dir("type_out");
  const CliResult r = run_cavg("simulate --config " + cfg + " --out " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("'traffic.vehicles'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("expected an integer"), std::string::npos) << r.err;
  expect_no_results(out);
}

TEST(BadInput, OutOfRangeValueInFileAndOverride) {
  const std::string cfg = write_config("range", "graph: {scan_scale_m: -5}\n");
  const std::string out = fresh_dir("range_out");
  CliResult r = run_cavg("simulate --config " + cfg + " --out " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("'graph.scan_scale_m'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("out of range"), std::string::npos) << r.err;
  r = run_cavg("simulate --config " + repo("experiments/ring-v0.yaml") + " --out " + out +
               " --set traffic.penetration=2");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--set: key 'traffic.penetration'"), std::string::npos) << r.err;
  expect_no_results(out);
}

TEST(BadInput, MissingConfigFile) {
  const std::string out = fresh_dir("missing_out");
  const CliResult r = run_cavg("simulate --config no/such/file.yaml --out " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("no/such/file.yaml"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(BadInput, MissingNetconvert) {
  const std::string out = fresh_dir("nonetconvert_out");
  CliResult r = run_cavg("simulate --config " + repo("experiments/ring-v0.yaml") + " --out " + out +
                         " --set sumo.netconvert=netconvert-not-installed");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("netconvert-not-installed"), std::string::npos) << r.err;
  expect_no_results(out);
  // Also when netconvert is missing from PATH altogether.
  r = run_cavg("netgen --config " + repo("experiments/ring-v0.yaml") + " --out " + out,
               "PATH=/nonexistent");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("netconvert"), std::string::npos) << r.err;
}

TEST(BadInput, UnknownOptionAndCommand) {
  CliResult r = run_cavg("simulate --frobnicate 3");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--frobnicate"), std::string::npos) << r.err;
  r = run_cavg("fly");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("'fly'"), std::string::npos) << r.err;
}

TEST(Help, EverySubcommandHasHelp) {
  for (const char* c : {"netgen", "simulate", "train", "eval", "sweep", "report", "bench"}) {
    const CliResult r = run_cavg(std::string(c) + " --help");
    EXPECT_EQ(r.code, 0) << c;
    EXPECT_NE(r.out.find("usage: cavg"), std::string::npos) << c << ": " << r.out;
  }
}

// Issue 12, D1-D4: malformed configs that ran (or failed with exit 1) now exit 2 with one line
// naming the file (and line), and leave no output directory.
TEST(BadInput, MalformedConfigsNameTheFileAndLine) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"seed: 1\nseed: 2\n", ":2: key 'seed': duplicate key"},
      {"env:\n  horizon: 5\nenv:\n  warmup_steps: 1\n", ":3: key 'env': duplicate key"},
      {"env: {horizon: 5, horizon: 6}\n", ":1: key 'env.horizon': duplicate key"},
      {"seed: 1\n? [a, b]\n: 1\n", ":2: a key must be a plain name"},
      {"seed: 1\n---\nseed: 2\nbogus: 1\n", ":2: a second YAML document"},
      // A control character in a key (issue 27); the newline is escaped: one line.
      {"\"a\\nb\": 1\n", ":1: key 'a\\nb': a control character (0x0a) in a key"},
  };
  int i = 0;
  for (const auto& [text, expected] : cases) {
    const std::string cfg = write_config("malformed" + std::to_string(i++), text);
    const std::string out = fresh_dir("malformed_out");
    const CliResult r = run_cavg("simulate --config " + cfg + " --out " + out);
    EXPECT_EQ(r.code, 2) << text << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(cfg + expected), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << text;
  }
}

// D2 and /dev/zero: a directory ran with all defaults; /dev/zero was read forever.
TEST(BadInput, ConfigThatIsNotARegularFile) {
  const std::string dir = fresh_dir("config_dir");
  fs::create_directories(dir);
  const std::string out = fresh_dir("config_dir_out");
  for (const std::string& path : {dir, std::string("/dev/zero")}) {
    const auto t0 = std::chrono::steady_clock::now();
    const CliResult r = run_cavg("simulate --config " + path + " --out " + out);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 20);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(path + ": cannot read the config file"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
}

// D5, D6: a zero target speed gave NaN at update 1; zero CAVs "trained" with zero losses.
TEST(BadInput, TrainValidatesTargetSpeedAndAgents) {
  const std::string smoke = repo("experiments/smoke.yaml");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"env.target_speed_mps=0", "--set: key 'env.target_speed_mps'"},
      {"traffic.penetration=0", smoke + ": key 'traffic.penetration': gives no CAV"},
      {"traffic.penetration=0.01", "rounds to 0"},
  };
  for (const auto& [set, expected] : cases) {
    const std::string out = fresh_dir("train_invalid");
    const CliResult r = run_cavg("train --config " + smoke + " --out " + out + " --set " + set);
    EXPECT_EQ(r.code, 2) << set << ": " << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << set;
  }
  // A merge without CAVs.
  const std::string out = fresh_dir("train_invalid_merge");
  const CliResult r = run_cavg("train --config " + repo("experiments/merge-v0.yaml") + " --out " +
                               out + " --set traffic.penetration=0");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("'traffic.penetration'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // simulate (no agents needed) still takes penetration 0.
  EXPECT_EQ(run_cavg("simulate --config " + smoke + " --out " + out +
                     " --set traffic.penetration=0 --dry-run")
                .code,
            0);
}

// Minor: a file where a directory belongs exited 1 without naming the key or flag.
TEST(BadInput, FilesWhereDirectoriesBelongNameTheKeyOrFlag) {
  const std::string smoke = repo("experiments/smoke.yaml");
  const std::string file = write_config("a_file", "not a directory\n");
  CliResult r = run_cavg("simulate --config " + smoke + " --out " + fresh_dir("nd_out") +
                         " --set sumo.network_dir=" + file);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("key 'sumo.network_dir'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(fresh_dir("nd_out")));
  for (const std::string& out : {file, file + "/sub"}) {
    r = run_cavg("simulate --config " + smoke + " --out " + out);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("--out " + out + ": "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("is a file, not a directory"), std::string::npos) << r.err;
    r = run_cavg("train --config " + smoke + " --out " + out);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("--out " + out + ": "), std::string::npos) << r.err;
  }
  EXPECT_EQ(slurp(file), "not a directory\n");
}

// Minor: netconvert's failure named the key but not the config file; a hanging netconvert made
// cavg wait forever.
TEST(BadInput, NetconvertFailureAndTimeoutNameTheConfigFile) {
  const std::string smoke = repo("experiments/smoke.yaml");
  const std::string out = fresh_dir("nc_fail");
  CliResult r = run_cavg("netgen --config " + smoke + " --out " + out +
                         " --set sumo.netconvert=/bin/false");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("key sumo.netconvert in " + smoke), std::string::npos) << r.err;
  const std::string hang = fresh_dir("nc_hang") + ".sh";
  std::ofstream(hang) << "#!/bin/sh\nexec sleep 300\n";
  fs::permissions(hang, fs::perms::owner_all);
  const auto t0 = std::chrono::steady_clock::now();
  r = run_cavg("simulate --config " + smoke + " --out " + fresh_dir("nc_hang_out") +
               " --set sumo.netconvert=" + hang + " --set sumo.netconvert_timeout_s=1");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("did not finish within 1 s"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("key sumo.netconvert_timeout_s in " + smoke), std::string::npos) << r.err;
}

// Minor: `netgen --variant ../../escape` wrote outside --out.
TEST(BadInput, NetgenVariantMustBeAPlainName) {
  const std::string root = fresh_dir("variant_root");
  const std::string out = root + "/a/b";
  for (const char* v : {"../../escape", "..", "x/y"}) {
    const CliResult r = run_cavg("netgen --config " + repo("experiments/ring-v0.yaml") +
                                 " --variant '" + v + "' --out " + out);
    EXPECT_EQ(r.code, 2) << v << ": " << r.err;
    EXPECT_NE(r.err.find("--variant"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(root));
}

// The flag parser's one-line errors (exit 2), whatever library parses the words.
TEST(BadInput, FlagErrorsNameTheFlagOrWord) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"simulate --config", "cavg simulate: error: --config needs a value"},
      {"simulate --dry-run=1", "cavg simulate: error: --dry-run takes no value"},
      {"simulate --frobnicate 3",
       "cavg simulate: error: unknown option '--frobnicate' (see --help)"},
      {"train --config x.yaml --set seed=1 seed=2", "unexpected argument 'seed=2' (see --help)"},
      {"sweep --config s.yaml --out d --jobs two", "--jobs: expected a non-negative integer, got 'two'"},
      {"sweep --config s.yaml --out d --wait",
       "cavg sweep: error: --wait and --slurm-args need --slurm"},
  };
  for (const auto& [args, expected] : cases) {
    const CliResult r = run_cavg(args);
    EXPECT_EQ(r.code, 2) << args;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << args << ": " << r.err;
    // The line names its command once ("cavg simulate: error: ...", not twice).
    const std::string command = "cavg " + args.substr(0, args.find(' ')) + ":";
    EXPECT_EQ(r.err.find(command, command.size()), std::string::npos) << r.err;
  }
  // --flag=value is the same as --flag value; a flag given twice keeps its last value.
  const std::string out = fresh_dir("flag_forms");
  const CliResult r = run_cavg("train --config=" + repo("experiments/smoke.yaml") +
                               " --out /nonexistent-first --out=" + out + " --dry-run");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find(out), std::string::npos) << r.out;
}

// A bad CAVG_THREADS (the update's thread count, docs/performance.md) is a usage error that names
// the variable, before anything is written; 1 and 2 are accepted.
TEST(BadInput, ThreadCountFromTheEnvironment) {
  const std::string out = fresh_dir("threads_out");
  for (const char* bad : {"0", "3", "many"}) {
    const CliResult r = run_cavg("train --config " + repo("experiments/ring-v0.yaml") + " --out " +
                                     out + " --set train.episodes=1",
                                 std::string("CAVG_THREADS=") + bad);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(std::string("CAVG_THREADS=") + bad), std::string::npos) << r.err;
    expect_no_results(out);
  }
  for (const char* good : {"1", "2"}) {
    const CliResult r = run_cavg("bench --only nn --reps 1 --json", std::string("CAVG_THREADS=") + good);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find(std::string("\"threads\": ") + good), std::string::npos) << r.out;
  }
}
