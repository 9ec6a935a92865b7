// Run directories on real SUMO (issue 12, D7-D11): simulate/eval never overwrite a training run's
// files, a training run killed before its first checkpoint resumes or restarts, one lock per
// directory, the rule of what a resume may change, and stopping during the final evaluation.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "../support/metrics_csv.hpp"
#include "cli_util.hpp"

using namespace cavg_test;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

std::string smoke() { return repo("experiments/smoke.yaml"); }

// `cavg <args>` in the background, stdout+stderr into `log`.
pid_t start_cavg(const std::string& args, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string cmd = "exec " + std::string(CAVG_BINARY) + " " + args + " >" + log + " 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// Exit code of `pid` (-1: killed by a signal).
int wait_code(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool wait_for(const std::string& path, double seconds) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(seconds);
  while (!fs::exists(path)) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

}  // namespace

// D7: simulate and eval wrote a training run's config.yaml and sumo.txt.
TEST(RunDirs, SimulateAndEvalRefuseATrainingRunDirectory) {
  const std::string run = fresh_dir("d7_run");
  ASSERT_EQ(run_cavg("train --config " + smoke() + " --out " + run).code, 0);
  const std::string config = slurp(run + "/config.yaml"), sumo = slurp(run + "/sumo.txt");
  CliResult r = run_cavg("simulate --config " + smoke() + " --out " + run + " --set seed=7");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--out " + run + ": is a training run directory"), std::string::npos)
      << r.err;
  r = run_cavg("eval --run " + run + " --out " + run);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("is the evaluated run itself"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(run + "/config.yaml"), config);
  EXPECT_EQ(slurp(run + "/sumo.txt"), sumo);
  EXPECT_FALSE(fs::exists(run + "/summary.json"));
  EXPECT_FALSE(fs::exists(run + "/spacetime.csv"));
  // A later eval of the run still uses the run's config; results elsewhere are fine.
  r = run_cavg("eval --run " + run + " --out " + run + "/eval-1 --set eval.episodes=1");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(slurp(run + "/eval-1/config.yaml").find("seed: 1\n"), std::string::npos);
  // Rerunning simulate into its own results directory replaces them.
  const std::string sim = fresh_dir("d7_sim");
  const std::string sim_args = "simulate --config " + smoke() + " --out " + sim + " --episodes 1";
  ASSERT_EQ(run_cavg(sim_args).code, 0);
  ASSERT_EQ(run_cavg(sim_args + " --set seed=3").code, 0);
  EXPECT_NE(slurp(sim + "/config.yaml").find("seed: 3\n"), std::string::npos);
  // But train refuses simulate's results.
  r = run_cavg("train --config " + smoke() + " --out " + sim);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("already holds a run"), std::string::npos) << r.err;
}

// D8: a train killed before its first checkpoint could be neither resumed nor restarted.
TEST(RunDirs, KilledBeforeTheFirstCheckpointResumesFromUpdateZeroOrRestarts) {
  const std::string args = "train --config " + smoke() +
                           " --set train.episodes=2 --set train.checkpoint_every=100";
  const std::string ref = fresh_dir("d8_ref");
  ASSERT_EQ(run_cavg(args + " --out " + ref).code, 0);
  const std::string slow = " --set env.horizon=3000";  // long enough to be killed in update 1
  for (const char* how : {"resume", "restart"}) {
    const std::string run = fresh_dir(std::string("d8_") + how);
    const pid_t pid = start_cavg(args + slow + " --out " + run, "/dev/null");
    ASSERT_TRUE(wait_for(run + "/metrics.csv", 120));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    kill(pid, SIGKILL);
    EXPECT_EQ(wait_code(pid), -1);
    ASSERT_FALSE(fs::exists(run + "/checkpoints/latest.ckpt"));
    CliResult r;
    if (std::string(how) == "resume") {
      // The run's config.yaml has the long horizon; a resume may not change it ...
      r = run_cavg("train --resume " + run + " --set env.horizon=100");
      EXPECT_EQ(r.code, 2) << r.err;
      EXPECT_NE(r.err.find("'env.horizon': cannot change on --resume"), std::string::npos) << r.err;
      // ... nor may its config.yaml be edited (issue 27: run.json records its hash) ...
      std::ofstream(run + "/config.yaml") << slurp(ref + "/config.yaml");
      r = run_cavg("train --resume " + run);
      EXPECT_EQ(r.code, 2) << r.err;
      EXPECT_NE(r.err.find("config.yaml: edited since the run wrote it"), std::string::npos)
          << r.err;
      // ... so make it a run of the reference's config from before run ids (no run.json, which
      // a resume adopts) and resume it from update 0.
      fs::remove(run + "/run.json");
      r = run_cavg("train --resume " + run);
      ASSERT_EQ(r.code, 0) << r.err;
      EXPECT_NE(slurp(run + "/resume.log").find("resume from update 0 (no checkpoint yet)"),
                std::string::npos);
    } else {
      r = run_cavg(args + " --out " + run);
      ASSERT_EQ(r.code, 0) << r.err;
    }
    EXPECT_EQ(metrics_without_timing(run), metrics_without_timing(ref)) << how;
    EXPECT_TRUE(fs::exists(run + "/eval/summary.json")) << how;
  }
}

// D9: two trains into one directory: the second exits 2 touching nothing (before: one config.yaml
// held the other's seed).
TEST(RunDirs, TheSecondWriterOfADirectoryIsRefused) {
  for (int trial = 0; trial < 3; ++trial) {
    const std::string run = fresh_dir("d9_" + std::to_string(trial));
    const std::string args = "train --config " + smoke() + " --set env.horizon=3000 --out " + run;
    const std::string log_a = run + ".a.log", log_b = run + ".b.log";
    const pid_t a = start_cavg(args + " --set seed=11", log_a);
    const pid_t b = start_cavg(args + " --set seed=22", log_b);
    // The loser exits at once; the winner trains (for a long time: it is stopped below).
    pid_t loser = -1, winner = -1;
    int loser_code = -2;
    const auto deadline = Clock::now() + std::chrono::seconds(60);
    while (loser < 0 && Clock::now() < deadline) {
      int status = 0;
      for (pid_t p : {a, b}) {
        if (waitpid(p, &status, WNOHANG) == p) {
          loser = p;
          winner = p == a ? b : a;
          loser_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
          break;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_GT(loser, 0) << "neither process was refused";
    EXPECT_EQ(loser_code, 2);
    const std::string loser_err = slurp(loser == a ? log_a : log_b);
    EXPECT_NE(loser_err.find("in use by another cavg process"), std::string::npos) << loser_err;
    EXPECT_EQ(count_lines(loser_err), 1) << loser_err;
    ASSERT_TRUE(wait_for(run + "/config.yaml", 60));
    const std::string seed = winner == a ? "seed: 11\n" : "seed: 22\n";
    EXPECT_NE(slurp(run + "/config.yaml").find(seed), std::string::npos);
    kill(winner, SIGTERM);
    EXPECT_EQ(wait_code(winner), 143);
    EXPECT_NE(slurp(run + "/config.yaml").find(seed), std::string::npos);
    fs::remove(log_a);
    fs::remove(log_b);
  }
}

// D10: a resume with --set env.horizon=50 changed the run but not its config.yaml.
TEST(RunDirs, ResumeRefusesRunChangingKeysAndRecordsAllowedOnes) {
  const std::string run = fresh_dir("d10");
  ASSERT_EQ(run_cavg("train --config " + smoke() + " --out " + run).code, 0);
  const std::string config = slurp(run + "/config.yaml"), metrics = slurp(run + "/metrics.csv");
  CliResult r = run_cavg("train --resume " + run + " --set env.horizon=50");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--set: key 'env.horizon': cannot change on --resume"), std::string::npos)
      << r.err;
  EXPECT_EQ(slurp(run + "/config.yaml"), config);
  EXPECT_EQ(slurp(run + "/metrics.csv"), metrics);
  EXPECT_FALSE(fs::exists(run + "/resume.log"));
  // train.episodes may grow: the run continues, config.yaml and resume.log say so.
  r = run_cavg("train --resume " + run + " --set train.episodes=4 --set eval.episodes=1");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(read_csv(run + "/metrics.csv").size(), 5u);  // header + 4 updates
  EXPECT_NE(slurp(run + "/config.yaml").find("episodes: 4\n"), std::string::npos);
  const std::string log = slurp(run + "/resume.log");
  EXPECT_NE(log.find("resume from update 3 of checkpoints/latest.ckpt: train.episodes: 3 -> 4, "
                     "eval.episodes: 2 -> 1"),
            std::string::npos)
      << log;
}

// D11: SIGTERM during the final evaluation was ignored until the end (exit 0).
TEST(RunDirs, SigtermDuringTheFinalEvaluationStopsPromptly) {
  const std::string run = fresh_dir("d11");
  const pid_t pid = start_cavg("train --config " + smoke() +
                                   " --set train.episodes=1 --set eval.episodes=100000 --out " + run,
                               "/dev/null");
  ASSERT_TRUE(wait_for(run + "/eval", 120));
  ASSERT_TRUE(fs::exists(run + "/checkpoints/latest.ckpt"));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto t0 = Clock::now();
  kill(pid, SIGTERM);
  EXPECT_EQ(wait_code(pid), 143);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 10.0);
  EXPECT_FALSE(fs::exists(run + "/eval/summary.json"));
  EXPECT_FALSE(fs::exists(run + "/eval/spacetime.csv"));
  EXPECT_FALSE(fs::exists(run + "/eval/spacetime.csv.partial"));
  // The finished training resumes straight into the final evaluation.
  const CliResult r = run_cavg("train --resume " + run + " --set eval.episodes=1");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(run + "/eval/summary.json"));
}

// Minor: SIGINT exits 130, SIGTERM 143; a stopped simulate leaves no spacetime.csv.partial, and
// one killed outright has it removed by the next claim of the directory.
TEST(RunDirs, StoppedOrKilledSimulateLeavesNoPartialFile) {
  const std::string sim = fresh_dir("stop_sim");
  const std::string args = "simulate --config " + smoke() +
                           " --episodes 100000 --set env.horizon=3000 --out " + sim;
  for (int sig : {SIGINT, SIGTERM}) {
    const pid_t pid = start_cavg(args, "/dev/null");
    ASSERT_TRUE(wait_for(sim + "/spacetime.csv.partial", 120));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    kill(pid, sig);
    EXPECT_EQ(wait_code(pid), 128 + sig);
    EXPECT_FALSE(fs::exists(sim + "/spacetime.csv.partial"));
    EXPECT_FALSE(fs::exists(sim + "/summary.json"));
  }
  const pid_t pid = start_cavg(args, "/dev/null");
  ASSERT_TRUE(wait_for(sim + "/spacetime.csv.partial", 120));
  kill(pid, SIGKILL);
  EXPECT_EQ(wait_code(pid), -1);
  ASSERT_TRUE(fs::exists(sim + "/spacetime.csv.partial"));
  const CliResult r = run_cavg("simulate --config " + smoke() + " --episodes 1 --out " + sim +
                               " --spacetime-every 0");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(fs::exists(sim + "/spacetime.csv.partial"));
}
