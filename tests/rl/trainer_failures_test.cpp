// The trainer's bad inputs and failed updates on the fake env: runs that are not runs, other
// architectures, corrupt checkpoints, methods it cannot train, non-finite and huge losses, and a
// directory without a checkpoint.

#include "cavg/rl/onpolicy/trainer.hpp"

#include <gtest/gtest.h>

#include <string>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "small_config.hpp"
#include "trainer_helpers.hpp"

namespace cavg::rl {
namespace {

using test::churn_env;
using test::deterministic_rows;
using test::expect_error;
using test::opts;
using test::slurp;
using test::TempDir;

TEST(Trainer, BadInputsAreInputErrorsAndOverwriteNothing) {
  Config cfg = test::small_config("marl_cavg");
  cfg.train.episodes = 2;
  TempDir tmp("bad");
  test::FakeEnv env(churn_env());
  // Not a run: missing directory, directory without metrics.csv.
  TrainOptions o = opts(tmp.sub("missing"));
  o.resume = true;
  std::string msg = expect_error<InputError>([&] { train(cfg, env, o); });
  EXPECT_NE(msg.find(tmp.sub("missing")), std::string::npos) << msg;
  make_dirs(tmp.sub("empty"));
  o.out_dir = tmp.sub("empty");
  msg = expect_error<InputError>([&] { train(cfg, env, o); });
  EXPECT_NE(msg.find("metrics.csv"), std::string::npos) << msg;
  EXPECT_FALSE(path_exists(tmp.sub("empty/checkpoints")));

  // A real run, then: a fresh run into it; a resume with another architecture; a corrupt and a
  // truncated checkpoint.
  train(cfg, env, opts(tmp.sub("run")));
  const std::string metrics = slurp(tmp.sub("run/metrics.csv"));
  const std::string ckpt_file = checkpoint_path(tmp.sub("run"));
  const std::string ckpt = slurp(ckpt_file);
  msg = expect_error<InputError>([&] { train(cfg, env, opts(tmp.sub("run"))); });
  EXPECT_NE(msg.find("--resume"), std::string::npos) << msg;

  o.out_dir = tmp.sub("run");
  Config other = cfg;
  other.model.heads = 0;
  msg = expect_error<InputError>([&] { train(other, env, o); });
  EXPECT_NE(msg.find("latest.ckpt"), std::string::npos) << msg;
  EXPECT_NE(msg.find("architecture"), std::string::npos) << msg;
  msg = expect_error<InputError>([&] { load_policy(tmp.sub("run"), other, env.dims()); });
  EXPECT_NE(msg.find("latest.ckpt"), std::string::npos) << msg;

  std::string corrupt = ckpt;
  corrupt[corrupt.size() / 2] ^= 0x5a;
  write_file_atomic(ckpt_file, corrupt);
  msg = expect_error<InputError>([&] { train(cfg, env, o); });
  EXPECT_NE(msg.find("latest.ckpt"), std::string::npos) << msg;
  write_file_atomic(ckpt_file, ckpt.substr(0, ckpt.size() / 3));
  msg = expect_error<InputError>([&] { train(cfg, env, o); });
  EXPECT_NE(msg.find("latest.ckpt"), std::string::npos) << msg;
  EXPECT_EQ(slurp(tmp.sub("run/metrics.csv")), metrics);  // nothing overwritten

  // metrics.csv of another kind of file
  write_file_atomic(ckpt_file, ckpt);
  write_file_atomic(tmp.sub("run/metrics.csv"), "a,b,c\n1,2,3\n");
  msg = expect_error<InputError>([&] { train(cfg, env, o); });
  EXPECT_NE(msg.find("metrics.csv"), std::string::npos) << msg;
  // the intact run resumes (already finished: nothing to do)
  write_file_atomic(tmp.sub("run/metrics.csv"), metrics);
  EXPECT_EQ(train(cfg, env, o).updates, 2);
  EXPECT_EQ(slurp(tmp.sub("run/metrics.csv")), metrics);
}

TEST(Trainer, RefusesMethodsItCannotTrain) {
  Config cfg = test::small_config("marl_cavg");
  TempDir tmp("refused");
  test::FakeEnv env(churn_env());
  for (const std::string m : {"idm", "ddpg"}) {
    Config c = cfg;
    c.method.name = m;
    const std::string what = expect_error<ConfigError>([&] { train(c, env, opts(tmp.sub("x"))); });
    EXPECT_NE(what.find("method.name"), std::string::npos) << what;
  }
  EXPECT_FALSE(path_exists(tmp.sub("x")));
}

TEST(Trainer, NonFiniteLossNamesTheUpdateAndLeavesAConsistentRun) {
  Config cfg = test::small_config("marl_cavg");
  cfg.train.episodes = 5;
  cfg.train.checkpoint_every = 1;
  test::FakeEnvSettings es = churn_env();
  es.nan_after_resets = 2;  // the third episode (update 3) has NaN rewards
  test::FakeEnv env(es);
  TempDir tmp("nan");
  const std::string msg = expect_error<RuntimeError>([&] { train(cfg, env, opts(tmp.sub("r"))); });
  EXPECT_NE(msg.find("update 3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("non-finite"), std::string::npos) << msg;
  EXPECT_NE(msg.find("_loss"), std::string::npos) << msg;
  EXPECT_EQ(deterministic_rows(tmp.sub("r/metrics.csv")).size(), 3u);  // header + updates 1, 2
  // The checkpoint is at update 2 and resumable (the env now behaves).
  test::FakeEnv good(churn_env());
  TrainOptions o = opts(tmp.sub("r"));
  o.resume = true;
  EXPECT_EQ(train(cfg, good, o).updates, 5);
}

// Issue 12: a value loss of 1e21 passed unflagged. A huge value loss fails the update like a
// non-finite one, before anything of it is written.
TEST(Trainer, HugeValueLossIsATrainingFailureThatKeepsTheRun) {
  Config cfg = test::small_config("marl_cavg");
  cfg.train.episodes = 4;
  cfg.train.checkpoint_every = 1;
  test::FakeEnv env(churn_env());
  TempDir tmp("huge");
  train(cfg, env, opts(tmp.sub("r")));  // a sane run of 4 updates first
  const std::string metrics = slurp(tmp.sub("r/metrics.csv"));
  const std::string ckpt = slurp(checkpoint_path(tmp.sub("r")));
  Config huge = cfg;
  huge.train.episodes = 6;
  huge.train.reward_scale = 1e9;  // returns ~1e9: value loss far beyond kMaxValueLoss
  TrainOptions o = opts(tmp.sub("r"));
  o.resume = true;
  const std::string msg = expect_error<RuntimeError>([&] { train(huge, env, o); });
  EXPECT_NE(msg.find("update 5: value_loss"), std::string::npos) << msg;
  EXPECT_NE(msg.find("exceeds 1e+12"), std::string::npos) << msg;
  EXPECT_NE(msg.find("diverged"), std::string::npos) << msg;
  EXPECT_EQ(slurp(tmp.sub("r/metrics.csv")), metrics);  // nothing already written is lost
  EXPECT_EQ(slurp(checkpoint_path(tmp.sub("r"))), ckpt);
}

// Issue 12, D8: a directory whose run never reached a checkpoint is started afresh (its
// metrics.csv rows are redone), not refused.
TEST(Trainer, FreshRunAcceptsADirectoryWithoutACheckpoint) {
  Config cfg = test::small_config("marl_cavg");
  cfg.train.episodes = 2;
  test::FakeEnv env(churn_env());
  TempDir tmp("nockpt");
  train(cfg, env, opts(tmp.sub("ref")));
  make_dirs(tmp.sub("r/checkpoints"));
  write_file_atomic(tmp.sub("r/metrics.csv"), metrics_header() + "\n1,garbage\n");
  write_file_atomic(tmp.sub("r/seeds.csv"), "update,rank,episode,seed\n");
  test::FakeEnv env2(churn_env());
  EXPECT_EQ(train(cfg, env2, opts(tmp.sub("r"))).updates, 2);
  EXPECT_EQ(deterministic_rows(tmp.sub("r/metrics.csv")),
            deterministic_rows(tmp.sub("ref/metrics.csv")));
}

}  // namespace
}  // namespace cavg::rl
