// Bad input to the CLI: a one-line error naming the key or file, exit code 2, and no output files
// left behind as if complete.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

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
