// The committed config fuzz corpus (tests/data/config_fuzz/, written by tools/gen_config_fuzz.py):
// every malformed or mutated config exits 2 with one line on stderr naming the file and leaves no
// output directory; every valid one passes `--dry-run` (exit 0, nothing written).
//
// Each file runs in its own process: a forked child of this test calling cavg::cli::run_main(), the
// binary's whole main(), with stdout and stderr in files. Starting build/cavg itself costs a few
// hundred milliseconds (libsumo and its ~200 shared libraries), a fork a millisecond, so the corpus
// runs in seconds; every 40th file also goes through the real binary to show both agree.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "cli_util.hpp"
#include "run_forked.hpp"

using namespace cavg_test;
namespace fs = std::filesystem;

namespace {

constexpr int kShards = 4;

std::vector<std::string> corpus(const std::string& kind) {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(repo("tests/data/config_fuzz/" + kind)))
    files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<std::string> shard(const std::vector<std::string>& all, int k) {
  std::vector<std::string> out;
  for (std::size_t i = k; i < all.size(); i += kShards) out.push_back(all[i]);
  return out;
}

CliResult run_forked(const std::vector<std::string>& args) {
  return cavg_test::run_forked(args, "fuzz");
}

int g_files = 0;  // every 40th file also runs through the binary

CliResult run_case(const std::vector<std::string>& args) {
  const CliResult r = run_forked(args);
  if (g_files++ % 40 == 0) {
    std::string line;
    for (const auto& a : args) line += " '" + a + "'";
    const CliResult b = run_cavg(line);
    EXPECT_EQ(b.code, r.code) << line;
    EXPECT_EQ(b.err, r.err) << line;
  }
  return r;
}

// `cavg <command> --config F --out D`: exit 2, one line naming F, no D.
void expect_refused(const std::string& command, const std::string& file) {
  const std::string out = fresh_dir("fuzz_out");
  const CliResult r = run_case({command, "--config", file, "--out", out});
  EXPECT_EQ(r.code, 2) << file << "\n" << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << file << "\n" << r.err;
  EXPECT_NE(r.err.find(file), std::string::npos) << file << "\n" << r.err;
  EXPECT_FALSE(fs::exists(out)) << file;
  fs::remove_all(out);
}

class ConfigFuzz : public ::testing::TestWithParam<int> {};

}  // namespace

TEST(ConfigFuzzCorpus, HasEveryClass) {
  EXPECT_GE(corpus("bad").size(), 300u);
  EXPECT_GE(corpus("bad_train").size(), 10u);
  EXPECT_GE(corpus("good").size(), 30u);
}

TEST_P(ConfigFuzz, MalformedConfigsExit2NamingTheFile) {
  for (const std::string& f : shard(corpus("bad"), GetParam())) expect_refused("simulate", f);
}

TEST_P(ConfigFuzz, ConfigsWithoutAgentsDoNotTrain) {
  for (const std::string& f : shard(corpus("bad_train"), GetParam())) expect_refused("train", f);
}

TEST_P(ConfigFuzz, ValidConfigsPassTheDryRun) {
  for (const std::string& f : shard(corpus("good"), GetParam())) {
    const std::string out = fresh_dir("fuzz_good_out");
    const CliResult r = run_case({"train", "--config", f, "--out", out, "--dry-run"});
    EXPECT_EQ(r.code, 0) << f << "\n" << r.err;
    EXPECT_NE(r.out.find("ok: " + f + " is valid"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(out)) << f;
  }
}

INSTANTIATE_TEST_SUITE_P(Shard, ConfigFuzz, ::testing::Range(0, kShards));
