// The run directory's layout: the names of its files, their paths, and that the Python tools read
// the same names (tools/run_layout.py parses the header).
#include "cavg/common/run_layout.hpp"

#include <gtest/gtest.h>

#include <set>
#include <sstream>
#include <string>

#include "cavg/common/files.hpp"
#include "cavg/common/process.hpp"

namespace cavg {
namespace {

TEST(RunLayout, NamesEveryFileOnce) {
  std::set<std::string> keys, names;
  for (const RunFile& f : run_files::kAll) {
    EXPECT_TRUE(keys.insert(f.key).second) << f.key;
    EXPECT_TRUE(names.insert(f.name).second) << f.name;
  }
  EXPECT_EQ(keys.size(), 13u);
}

TEST(RunLayout, PathsOfARunDirectory) {
  const RunLayout run("runs/a");
  EXPECT_EQ(run.config(), "runs/a/config.yaml");
  EXPECT_EQ(run.metrics(), "runs/a/metrics.csv");
  EXPECT_EQ(run.seeds(), "runs/a/seeds.csv");
  EXPECT_EQ(run.identity(), "runs/a/run.json");
  EXPECT_EQ(run.resume_log(), "runs/a/resume.log");
  EXPECT_EQ(run.sumo(), "runs/a/sumo.txt");
  EXPECT_EQ(run.checkpoints(), "runs/a/checkpoints");
  EXPECT_EQ(run.latest_checkpoint(), "runs/a/checkpoints/latest.ckpt");
  EXPECT_EQ(run.network(), "runs/a/network");
  EXPECT_EQ(run.eval().summary(), "runs/a/eval/summary.json");
  EXPECT_EQ(run.eval().spacetime(), "runs/a/eval/spacetime.csv");
  EXPECT_EQ(run.lock(), "runs/a/.cavg.lock");
  // As path_join: a trailing slash is not doubled, an empty directory gives the name alone.
  EXPECT_EQ(RunLayout("runs/a/").summary(), "runs/a/summary.json");
  EXPECT_EQ(RunLayout("").eval().summary(), "eval/summary.json");
}

TEST(RunLayout, ThePythonToolsReadTheSameNames) {
  const CapturedRun r =
      run_captured("python3", {path_join(CAVG_SOURCE_DIR, "tools/run_layout.py")}, "", 30);
  ASSERT_TRUE(r.ok) << r.why << "\n" << r.output;
  std::ostringstream want;
  for (const RunFile& f : run_files::kAll) want << f.key << " " << f.name << "\n";
  EXPECT_EQ(r.output, want.str());
}

}  // namespace
}  // namespace cavg
