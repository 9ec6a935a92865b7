// cavg train / eval end to end on real SUMO with the CI smoke config: the run directory of
// interface.md, finite metrics, reproducibility, stop-and-resume, evaluation on other settings, and
// bad input.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>
#include <vector>

#include "cavg/common/json.hpp"
#include "../support/metrics_csv.hpp"
#include "cli_util.hpp"

using namespace cavg_test;
namespace fs = std::filesystem;

namespace {

const char* kMetricsPrefix =
    "update,episodes,env_steps,wall_s,return_mean,velocity_mean_mps,accel_abs_mean_mps2,collisions";

std::string smoke() { return repo("experiments/smoke.yaml"); }

// summary.json without its identity members (the last ones: run_id, policy_run_id), which differ
// between any two runs (docs/run-identity.md).
std::string summary_without_identity(const std::string& path) {
  const std::string text = slurp(path);
  const std::size_t at = text.find(",\n  \"run_id\"");
  return at == std::string::npos ? text : text.substr(0, at);
}

}  // namespace

TEST(Train, SmokeRunWritesTheRunDirectory) {
  const std::string run = fresh_dir("smoke");
  const CliResult r = run_cavg("train --config " + smoke() + " --out " + run);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"config.yaml", "metrics.csv", "checkpoints/latest.ckpt", "sumo.txt",
                        "eval/summary.json", "eval/spacetime.csv"})
    EXPECT_TRUE(fs::exists(run + "/" + f)) << f;
  const auto rows = read_csv(run + "/metrics.csv");
  ASSERT_EQ(rows.size(), 4u);  // header + 3 updates of one episode each
  std::string header;
  for (size_t i = 0; i < rows[0].size(); ++i) header += (i ? "," : "") + rows[0][i];
  EXPECT_EQ(header.rfind(kMetricsPrefix, 0), 0u) << header;
  for (size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), rows[0].size());
    EXPECT_EQ(rows[i][0], std::to_string(i));
    for (const auto& cell : rows[i]) EXPECT_TRUE(std::isfinite(std::stod(cell))) << cell;
  }
  const std::string st = slurp(run + "/eval/spacetime.csv");
  EXPECT_EQ(st.substr(0, st.find('\n')),
            "episode,time_s,vehicle_id,kind,edge,lane,position_m,x_m,y_m,speed_mps,accel_mps2");
  std::map<std::string, double> num;
  std::map<std::string, std::string> str;
  cavg::read_json_scalars(slurp(run + "/eval/summary.json"), "summary", num, str);
  EXPECT_EQ(str["method"], "marl_cavg");
  EXPECT_EQ(num["episodes"], 2);
  EXPECT_EQ(num["automation_on_s"], 5);
  for (const char* k : {"velocity_mean_mps", "accel_abs_mean_mps2", "return_mean"})
    EXPECT_TRUE(std::isfinite(num[k])) << k;
}

TEST(Train, SameSeedSameMetricsAndStopResumeMatches) {
  const std::string a = fresh_dir("repro_a"), b = fresh_dir("repro_b"), c = fresh_dir("repro_c");
  const std::string args = "train --config " + smoke() + " --set train.episodes=6";
  ASSERT_EQ(run_cavg(args + " --out " + a).code, 0);
  ASSERT_EQ(run_cavg(args + " --out " + b).code, 0);
  EXPECT_EQ(metrics_without_timing(a), metrics_without_timing(b));
  EXPECT_EQ(summary_without_identity(a + "/eval/summary.json"),
            summary_without_identity(b + "/eval/summary.json"));
  // Two runs of one config are two runs: each summary carries its own run's id.
  std::map<std::string, double> num;
  std::map<std::string, std::string> sa, sb, ia, ib;
  cavg::read_json_scalars(slurp(a + "/eval/summary.json"), "a", num, sa);
  cavg::read_json_scalars(slurp(b + "/eval/summary.json"), "b", num, sb);
  cavg::read_json_scalars(slurp(a + "/run.json"), "a", num, ia);
  cavg::read_json_scalars(slurp(b + "/run.json"), "b", num, ib);
  EXPECT_EQ(sa["run_id"], ia["run_id"]);
  EXPECT_EQ(sb["run_id"], ib["run_id"]);
  EXPECT_NE(sa["run_id"], sb["run_id"]);
  EXPECT_EQ(sa["config_hash"], ia["config_hash"]);

  // Stop run c with SIGTERM once its first checkpoint exists, then resume it.
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string cmd = std::string(CAVG_BINARY) + " " + args +
                            " --set env.horizon=400 --out " + c + " >/dev/null 2>&1";
    execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(c + "/checkpoints/latest.ckpt") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  const int code = WEXITSTATUS(status);
  const size_t rows_at_stop = read_csv(c + "/metrics.csv").size() - 1;
  if (code == 143) {  // stopped early (else it finished first)
    EXPECT_LT(rows_at_stop, 6u);
  }
  const CliResult r = run_cavg("train --resume " + c);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string d = fresh_dir("repro_d");
  ASSERT_EQ(run_cavg(args + " --set env.horizon=400 --out " + d).code, 0);
  EXPECT_EQ(metrics_without_timing(c), metrics_without_timing(d));
}

TEST(Eval, OtherTargetSpeedPenetrationAndAutomation) {
  const std::string run = fresh_dir("eval_run");
  ASSERT_EQ(run_cavg("train --config " + smoke() + " --out " + run).code, 0);
  const std::string e1 = fresh_dir("eval_1");
  CliResult r = run_cavg("eval --run " + run + " --out " + e1 +
                         " --set env.target_speed_mps=5.56 --set traffic.penetration=0.77"
                         " --set traffic.max_agents=17");
  ASSERT_EQ(r.code, 0) << r.err;
  std::map<std::string, double> num;
  std::map<std::string, std::string> str;
  cavg::read_json_scalars(slurp(e1 + "/summary.json"), "summary", num, str);
  EXPECT_NEAR(num["target_speed_mps"], 5.56, 1e-12);
  EXPECT_NEAR(num["penetration"], 0.77, 1e-12);
  EXPECT_EQ(str["method"], "marl_cavg");
  // Another scenario file: the policy comes from the run, the scenario from the file.
  const std::string e2 = fresh_dir("eval_2");
  r = run_cavg("eval --run " + run + " --out " + e2 + " --config " +
               repo("experiments/eight-v0.yaml") +
               " --set env.horizon=30 --set eval.episodes=1");
  ASSERT_EQ(r.code, 0) << r.err;
  num.clear();
  str.clear();
  cavg::read_json_scalars(slurp(e2 + "/summary.json"), "summary", num, str);
  EXPECT_EQ(str["scenario"], "figure_eight");
  EXPECT_EQ(str["method"], "marl_cavg");
}

TEST(TrainBadInput, ResumeNonRunUnknownMethodCorruptCheckpoint) {
  const std::string empty = fresh_dir("not_a_run");
  fs::create_directories(empty);
  CliResult r = run_cavg("train --resume " + empty);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("not a run"), std::string::npos) << r.err;

  const std::string out = fresh_dir("bad_method");
  r = run_cavg("train --config " + smoke() + " --out " + out + " --set method.name=sarsa");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("'method.name'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out + "/config.yaml"));

  const std::string run = fresh_dir("corrupt");
  ASSERT_EQ(run_cavg("train --config " + smoke() + " --out " + run).code, 0);
  const std::string metrics_before = slurp(run + "/metrics.csv");
  const std::string summary_before = slurp(run + "/eval/summary.json");
  {
    std::string ckpt = slurp(run + "/checkpoints/latest.ckpt");
    ckpt[ckpt.size() / 2] ^= 0x5a;
    std::ofstream(run + "/checkpoints/latest.ckpt", std::ios::binary) << ckpt;
  }
  r = run_cavg("eval --run " + run + " --out " + run + "/eval");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("latest.ckpt"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(run + "/eval/summary.json"), summary_before);
  r = run_cavg("train --resume " + run + " --set train.episodes=5");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("latest.ckpt"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(run + "/metrics.csv"), metrics_before);
  // A fresh run into an existing run directory is refused.
  r = run_cavg("train --config " + smoke() + " --out " + run);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("already holds a run"), std::string::npos) << r.err;
}
