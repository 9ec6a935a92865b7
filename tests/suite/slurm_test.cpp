// SLURM job arrays without a cluster: the array script, the shared index of one-run tasks, and
// submission through stand-in sbatch programs. tests/slurm/ runs a real SLURM.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "cavg/common/error.hpp"
#include "cavg/common/process.hpp"
#include "cavg/suite/slurm.hpp"
#include "cavg/suite/sweep.hpp"
#include "sweep_fixture.hpp"

using namespace sweep_test;

namespace {

std::string row_status(const std::vector<std::map<std::string, std::string>>& rows,
                       const std::string& run) {
  for (const auto& r : rows)
    if (r.at("run") == run) return r.at("status");
  return "absent";
}

}  // namespace

TEST(SlurmScript, EachTaskRunsItsLineOfTheTaskListWithQuotedPaths) {
  const std::string root = tmpdir("slurm_script");
  const std::string dir = root + "/it's here";
  write(dir + "/tasks.txt", "ring__idm__s1\nring__idm__s2\nring__marl_cavg__s1\n");
  const std::string script = suite::slurm_array_script("/bin/echo", dir + "/suite.yaml",
                                                     dir + "/out", dir + "/tasks.txt");
  write(root + "/array.sh", script);
  setenv("SLURM_ARRAY_TASK_ID", "1", 1);
  CapturedRun r = run_captured("sh", {root + "/array.sh"});
  EXPECT_TRUE(r.ok) << r.why << r.output;
  EXPECT_EQ(r.output, "sweep --config " + dir + "/suite.yaml --out " + dir +
                          "/out --run ring__idm__s2\n");
  setenv("SLURM_ARRAY_TASK_ID", "3", 1);  // past the list
  r = run_captured("sh", {root + "/array.sh"});
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.why, "exit 2");
  EXPECT_NE(r.output.find("no run for array task 3"), std::string::npos) << r.output;
  unsetenv("SLURM_ARRAY_TASK_ID");
  r = run_captured("sh", {root + "/array.sh"});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.output.find("not an array task"), std::string::npos) << r.output;
}

TEST(SharedIndex, OneRunTasksKeepEveryRowAndRecordFailures) {
  Fixture f = make_fixture("shared_index", 2);
  const suite::Suite s = suite::load_suite(f.suite_path);
  const auto runs = suite::expand_suite(s, true);
  ASSERT_EQ(runs.size(), 4u);
  auto task = [&](const std::string& name) {
    suite::SweepOptions o = options(f, 1);
    o.only = {name};
    o.shared_index = true;
    return suite::run_sweep(s, runs, f.out, o);
  };
  // One task: its run complete, every other row still in the index, pending.
  const auto r1 = task(runs[2].name);
  EXPECT_EQ(r1.complete, 1);
  auto rows = read_index(f.out);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(row_status(rows, runs[2].name), "complete");
  EXPECT_EQ(row_status(rows, runs[0].name), "pending");
  EXPECT_NE(rows[2].at("wall_s"), "");

  // A failing task: recorded failed, with its cause, by its own and by later tasks' writes.
  setenv("FAKE_FAIL", runs[1].name.c_str(), 1);
  EXPECT_EQ(task(runs[1].name).failed, 1);
  unsetenv("FAKE_FAIL");
  EXPECT_EQ(task(runs[0].name).complete, 1);
  rows = read_index(f.out);
  EXPECT_EQ(row_status(rows, runs[1].name), "failed");
  EXPECT_NE(rows[1].at("note").find("signal 9"), std::string::npos) << rows[1].at("note");
  EXPECT_EQ(row_status(rows, runs[2].name), "complete");  // from the disk, with its wall time
  EXPECT_NE(rows[2].at("wall_s"), "");
  const auto mid = suite::refresh_index(s, runs, f.out);
  EXPECT_EQ(mid.complete, 2);
  EXPECT_EQ(mid.failed, 1);

  // The rest, and the failed one again: complete, each run exactly once.
  EXPECT_EQ(task(runs[3].name).complete, 1);
  EXPECT_EQ(task(runs[1].name).complete, 1);
  const auto end = suite::refresh_index(s, runs, f.out);
  EXPECT_EQ(end.complete, 4);
  EXPECT_EQ(end.failed, 0);
  expect_all_complete(f, runs);
  for (const auto& [k, n] : counts(f)) EXPECT_EQ(n, 1) << k;
  // A task of a complete run does nothing.
  EXPECT_EQ(task(runs[3].name).skipped, 1);
  for (const auto& [k, n] : counts(f)) EXPECT_EQ(n, 1) << k;
}

TEST(SlurmSubmit, OnlyMissingRunsGoIntoOneThrottledArray) {
  Fixture f = make_fixture("slurm_submit", 2);
  const suite::Suite s = suite::load_suite(f.suite_path);
  const auto runs = suite::expand_suite(s, true);
  {
    suite::SweepOptions o = options(f, 1);
    o.only = {runs[0].name};
    suite::run_sweep(s, runs, f.out, o);
  }
  const std::string sbatch = f.root + "/fake_sbatch.sh";
  write(sbatch, "#!/bin/sh\nprintf '%s\\n' \"$@\" > \"" + f.root +
                    "/sbatch_args.txt\"\necho '4242;cluster'\n");
  fs::permissions(sbatch, fs::perms::owner_all);
  suite::SlurmOptions so;
  so.sbatch = sbatch;
  so.max_parallel = 2;
  so.executable = f.script;
  so.extra_args = {"--partition=cpu"};
  const suite::SlurmSubmission sub = suite::submit_slurm(s, runs, f.out, so);
  EXPECT_EQ(sub.job_id, "4242");
  EXPECT_EQ(sub.tasks, 3);
  const auto names = read_lines(sub.task_list);
  ASSERT_EQ(names.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(names[i], runs[i + 1].name);
  const auto args = read_lines(f.root + "/sbatch_args.txt");
  ASSERT_EQ(args.size(), 6u);
  EXPECT_EQ(args[0], "--parsable");
  EXPECT_EQ(args[1], "--array=0-2%2");
  EXPECT_EQ(args[2], "--job-name=cavg-t");
  EXPECT_EQ(args[3], "--output=" + sub.dir + "/task_%a.out");
  EXPECT_EQ(args[4], "--partition=cpu");
  EXPECT_EQ(args[5], sub.script);
  const auto rows = read_index(f.out);  // written before the submission
  EXPECT_EQ(row_status(rows, runs[0].name), "complete");
  EXPECT_EQ(row_status(rows, runs[1].name), "pending");
}

TEST(SlurmSubmit, FailureNamesSbatchAndItsMessageAndNothingMissingSubmitsNothing) {
  Fixture f = make_fixture("slurm_fail", 1);
  const suite::Suite s = suite::load_suite(f.suite_path);
  const auto runs = suite::expand_suite(s, true);
  const std::string sbatch = f.root + "/bad_sbatch.sh";
  write(sbatch, "#!/bin/sh\necho 'sbatch: error: invalid partition specified: gpu' >&2\nexit 1\n");
  fs::permissions(sbatch, fs::perms::owner_all);
  suite::SlurmOptions so;
  so.sbatch = sbatch;
  so.executable = f.script;
  try {
    suite::submit_slurm(s, runs, f.out, so);
    FAIL() << "expected a RuntimeError";
  } catch (const cavg::RuntimeError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(sbatch + " failed (exit 1)"), std::string::npos) << m;
    EXPECT_NE(m.find("invalid partition specified: gpu"), std::string::npos) << m;
  }
  so.sbatch = f.root + "/no_such_sbatch";
  EXPECT_THROW(suite::submit_slurm(s, runs, f.out, so), cavg::RuntimeError);
  suite::run_sweep(s, runs, f.out, options(f, 2));
  so.sbatch = sbatch;  // would fail if it were called
  EXPECT_EQ(suite::submit_slurm(s, runs, f.out, so).tasks, 0);
}
