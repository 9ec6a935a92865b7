// Where simulate and eval may write (issue 27): never inside a run's own eval/, checkpoints/ or
// network/, nor into the evaluated run itself; and a dry run that checks the place is writable.
#include <gtest/gtest.h>

#include <filesystem>

#include "../support/temp_dir.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/run/run_dir.hpp"

using cavg::run::DirUse;
using cavg::run::RunDir;

namespace {

// The message of check_results_place(dir, "--out", run); "" when the place is free.
std::string refusal(const std::string& dir, const std::string& run = "") {
  try {
    RunDir::check_results_place(dir, "--out", run);
  } catch (const cavg::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ResultsPlace, InsideARunsEntriesIsRefused) {
  cavg_test::TempDir t("results_place", "entries");
  const std::string run = t.sub("r");
  cavg::make_dirs(cavg::path_join(run, "checkpoints"));
  cavg::write_file_atomic(cavg::path_join(run, "config.yaml"), "seed: 1\n");
  cavg::write_file_atomic(cavg::path_join(run, "metrics.csv"), "update\n");
  for (const char* entry : {"eval", "checkpoints", "network", "eval/deeper"}) {
    const std::string m = refusal(cavg::path_join(run, entry));
    EXPECT_NE(m.find("an entry of the run"), std::string::npos) << entry << ": " << m;
    EXPECT_NE(m.find("e.g. --out"), std::string::npos) << m;
  }
  EXPECT_NE(refusal(run, run).find("is the evaluated run itself"), std::string::npos);
  // Beside the entries, and anywhere outside a run, results may go.
  EXPECT_EQ(refusal(cavg::path_join(run, "eval_5")), "");
  EXPECT_EQ(refusal(t.sub("elsewhere/eval")), "");
}

TEST(ResultsPlace, AResultsDirectorysNetworkIsItsOwn) {
  cavg_test::TempDir t("results_place", "results");
  const std::string res = t.sub("s");
  cavg::make_dirs(res);
  cavg::write_file_atomic(cavg::path_join(res, "summary.json"), "{}\n");
  EXPECT_NE(refusal(cavg::path_join(res, "network")).find("(results of simulate/eval)"),
            std::string::npos);
}

TEST(ResultsPlace, DryRunChecksThePlaceCanBeWritten) {
  cavg_test::TempDir t("results_place", "dry");
  cavg::make_dirs(t.sub("ok"));
  EXPECT_NO_THROW(RunDir::check_writable(t.sub("ok/new/deeper"), DirUse::kResults, "--out"));
  EXPECT_FALSE(std::filesystem::exists(t.sub("ok/new")));  // nothing left behind
  EXPECT_TRUE(std::filesystem::is_empty(t.sub("ok")));
  try {
    RunDir::check_writable("/proc/cavg-dry-run-test", DirUse::kResults, "--out");
    FAIL() << "a dry run into /proc passed";
  } catch (const cavg::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot create a directory in /proc"), std::string::npos)
        << e.what();
  }
}
