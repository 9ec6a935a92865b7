// The run-directory owner: the lock, the reuse/resume/refuse rule, stale temporaries, and the
// record of a resume's changes.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <optional>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/run/run_dir.hpp"

namespace fs = std::filesystem;
using cavg::InputError;
using cavg::UsageError;
using cavg::run::DirState;
using cavg::run::DirUse;
using cavg::run::RunDir;
using cavg::run::TrainStart;

namespace {

struct Tmp {
  std::string root;
  Tmp() {
    root = (fs::temp_directory_path() / ("cavg_rundir_" + std::to_string(getpid()))).string();
    fs::remove_all(root);
    fs::create_directories(root);
  }
  ~Tmp() { fs::remove_all(root); }
  std::string sub(const std::string& s) const { return root + "/" + s; }
};

void touch(const std::string& path, const std::string& text = "x") {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path) << text;
}

template <typename E, typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(RunDir, InspectsWhatTheDirectoryHolds) {
  Tmp t;
  EXPECT_EQ(cavg::run::inspect_run_dir(t.sub("none")), DirState::kMissing);
  fs::create_directories(t.sub("empty"));
  touch(t.sub("empty/log.txt"));  // a sweep's log is not a run file
  EXPECT_EQ(cavg::run::inspect_run_dir(t.sub("empty")), DirState::kEmpty);
  touch(t.sub("sim/summary.json"));
  touch(t.sub("sim/config.yaml"));
  EXPECT_EQ(cavg::run::inspect_run_dir(t.sub("sim")), DirState::kResults);
  touch(t.sub("early/config.yaml"));  // train killed before its first update
  EXPECT_EQ(cavg::run::inspect_run_dir(t.sub("early")), DirState::kTrainNoCheckpoint);
  touch(t.sub("nockpt/config.yaml"));
  touch(t.sub("nockpt/metrics.csv"));
  fs::create_directories(t.sub("nockpt/checkpoints"));
  EXPECT_EQ(cavg::run::inspect_run_dir(t.sub("nockpt")), DirState::kTrainNoCheckpoint);
  touch(t.sub("run/config.yaml"));
  touch(t.sub("run/metrics.csv"));
  touch(t.sub("run/checkpoints/latest.ckpt"));
  EXPECT_EQ(cavg::run::inspect_run_dir(t.sub("run")), DirState::kTrain);
}

TEST(RunDir, RuleOfReuseResumeAndRefusal) {
  Tmp t;
  touch(t.sub("sim/summary.json"));
  touch(t.sub("nockpt/config.yaml"));
  touch(t.sub("nockpt/metrics.csv"));
  touch(t.sub("run/config.yaml"));
  touch(t.sub("run/checkpoints/latest.ckpt"));
  fs::create_directories(t.sub("empty"));

  // simulate / eval: anything but a training run.
  for (const char* d : {"missing", "empty", "sim"}) {
    RunDir r = RunDir::claim(t.sub(d), DirUse::kResults, "--out");
    EXPECT_TRUE(fs::is_directory(t.sub(d)));
  }
  for (const char* d : {"nockpt", "run"}) {
    const std::string e =
        error_of<InputError>([&] { RunDir::claim(t.sub(d), DirUse::kResults, "--out"); });
    EXPECT_NE(e.find("is a training run directory"), std::string::npos) << d << ": " << e;
  }
  // train --out: a fresh start unless there is a checkpoint or someone else's results.
  EXPECT_EQ(RunDir::claim(t.sub("empty"), DirUse::kTrain, "--out").train_start(), TrainStart::kFresh);
  EXPECT_EQ(RunDir::claim(t.sub("nockpt"), DirUse::kTrain, "--out").train_start(),
            TrainStart::kFresh);
  EXPECT_NE(error_of<InputError>([&] { RunDir::claim(t.sub("run"), DirUse::kTrain, "--out"); })
                .find("already holds a run with a checkpoint; use --resume"),
            std::string::npos);
  EXPECT_NE(error_of<InputError>([&] { RunDir::claim(t.sub("sim"), DirUse::kTrain, "--out"); })
                .find("already holds a run"),
            std::string::npos);
  // train --resume: from the checkpoint, or from update 0 when there is none yet.
  EXPECT_EQ(RunDir::claim(t.sub("run"), DirUse::kResume, "--resume").train_start(),
            TrainStart::kFromCheckpoint);
  EXPECT_EQ(RunDir::claim(t.sub("nockpt"), DirUse::kResume, "--resume").train_start(),
            TrainStart::kFromUpdateZero);
  for (const char* d : {"missing2", "empty", "sim"}) {
    const std::string e =
        error_of<InputError>([&] { RunDir::claim(t.sub(d), DirUse::kResume, "--resume"); });
    EXPECT_NE(e.find("--resume " + t.sub(d) + ": not a run directory"), std::string::npos) << e;
  }
  EXPECT_FALSE(fs::exists(t.sub("missing2")));
  // check() applies the same rule and creates nothing.
  EXPECT_EQ(RunDir::check(t.sub("nockpt"), DirUse::kResume, "--resume"),
            TrainStart::kFromUpdateZero);
  EXPECT_EQ(RunDir::check(t.sub("new"), DirUse::kTrain, "--out"), TrainStart::kFresh);
  EXPECT_FALSE(fs::exists(t.sub("new")));
}

TEST(RunDir, AFileIsNotADirectory) {
  Tmp t;
  touch(t.sub("file"));
  std::string e = error_of<UsageError>([&] { RunDir::claim(t.sub("file"), DirUse::kResults, "--out"); });
  EXPECT_EQ(e, "--out " + t.sub("file") + ": is a file, not a directory");
  e = error_of<UsageError>([&] { RunDir::claim(t.sub("file/sub"), DirUse::kTrain, "--out"); });
  EXPECT_NE(e.find(t.sub("file") + " is a file"), std::string::npos) << e;
}

TEST(RunDir, TheLockKeepsASecondProcessOutAndItTouchesNothing) {
  Tmp t;
  const std::string dir = t.sub("locked");
  std::optional<RunDir> held(RunDir::claim(dir, DirUse::kTrain, "--out"));
  EXPECT_TRUE(fs::exists(dir + "/" + cavg::run::kLockFile));
  // Another process (flock locks belong to open files, so a child opening it again is one).
  const pid_t pid = fork();
  if (pid == 0) {
    try {
      RunDir::claim(dir, DirUse::kTrain, "--out");
      _exit(0);
    } catch (const InputError& e) {
      const std::string msg = e.what();
      _exit(msg.find("in use by another cavg process (pid " + std::to_string(getppid()) + ")") !=
                    std::string::npos
                ? 3
                : 4);
    }
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 3);
  // Released: the next claim succeeds; a directory the claim created and left empty is removed.
  held.reset();
  EXPECT_FALSE(fs::exists(dir));
  { RunDir again = RunDir::claim(dir, DirUse::kTrain, "--out"); }
  // A directory that existed before is kept (with its lock file).
  fs::create_directories(t.sub("kept"));
  { RunDir k = RunDir::claim(t.sub("kept"), DirUse::kResults, "--out"); }
  EXPECT_TRUE(fs::is_directory(t.sub("kept")));
}

TEST(RunDir, StaleTemporariesAreRemovedAtTheClaim) {
  Tmp t;
  touch(t.sub("sim/spacetime.csv.partial"));
  touch(t.sub("sim/summary.json"));
  touch(t.sub("sim/other.txt"));
  { RunDir r = RunDir::claim(t.sub("sim"), DirUse::kResults, "--out"); }
  EXPECT_FALSE(fs::exists(t.sub("sim/spacetime.csv.partial")));
  EXPECT_TRUE(fs::exists(t.sub("sim/summary.json")));
  EXPECT_TRUE(fs::exists(t.sub("sim/other.txt")));
  touch(t.sub("run/config.yaml"));
  touch(t.sub("run/metrics.csv.partial"));
  touch(t.sub("run/checkpoints/latest.ckpt"));
  touch(t.sub("run/checkpoints/latest.ckpt.tmp"));
  touch(t.sub("run/eval/spacetime.csv.partial"));
  { RunDir r = RunDir::claim(t.sub("run"), DirUse::kResume, "--resume"); }
  EXPECT_FALSE(fs::exists(t.sub("run/metrics.csv.partial")));
  EXPECT_FALSE(fs::exists(t.sub("run/checkpoints/latest.ckpt.tmp")));
  EXPECT_FALSE(fs::exists(t.sub("run/eval/spacetime.csv.partial")));
  EXPECT_TRUE(fs::exists(t.sub("run/checkpoints/latest.ckpt")));
}

TEST(RunDir, ResumeRefusesKeysThatChangeTheRunAndRecordsTheOthers) {
  Tmp t;
  touch(t.sub("run/checkpoints/latest.ckpt"));
  const cavg::Config stored = cavg::parse_config("train: {episodes: 3}\n", "config.yaml");
  cavg::Config horizon = cavg::parse_config("", "config.yaml",
                                            {"train.episodes=3", "env.horizon=50"});
  const std::string e = error_of<cavg::ConfigError>(
      [&] { RunDir::check_resume_changes(stored, horizon); });
  EXPECT_NE(e.find("--set: key 'env.horizon': cannot change on --resume"), std::string::npos) << e;
  EXPECT_NE(e.find("trained with 3000"), std::string::npos) << e;
  for (const char* k : {"seed=2", "train.lr=0.1", "model.hidden=8", "method.name=ppo"}) {
    const cavg::Config c = cavg::parse_config("", "c", {"train.episodes=3", k});
    EXPECT_THROW(RunDir::check_resume_changes(stored, c), cavg::ConfigError) << k;
  }
  const cavg::Config more = cavg::parse_config(
      "", "c", {"train.episodes=8", "eval.episodes=1", "sumo.netconvert_timeout_s=30"});
  RunDir::check_resume_changes(stored, more);  // allowed
  RunDir r = RunDir::claim(t.sub("run"), DirUse::kResume, "--resume");
  r.record_resume(stored, stored, "update 2 of checkpoints/latest.ckpt");
  EXPECT_FALSE(fs::exists(t.sub("run/config.yaml")));  // nothing changed: config.yaml untouched
  r.record_resume(stored, more, "update 3 of checkpoints/latest.ckpt");
  const std::string log = cavg::read_text_file(t.sub("run/resume.log"));
  EXPECT_NE(log.find("resume from update 2 of checkpoints/latest.ckpt: no changes\n"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("resume from update 3 of checkpoints/latest.ckpt: train.episodes: 3 -> 8, "
                     "eval.episodes: 3 -> 1, sumo.netconvert_timeout_s: 120.0 -> 30.0\n"),
            std::string::npos)
      << log;
  EXPECT_EQ(cavg::load_config(t.sub("run/config.yaml")).train.episodes, 8);
}
