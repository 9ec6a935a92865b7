// The off-policy trainer on the fake env: stop-and-resume equality (replay included), rows
// after the checkpoint dropped on resume, bad inputs, non-finite rewards, loading for evaluation.

#include <gtest/gtest.h>

#include <string>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/rl/offpolicy/ddpg.hpp"
#include "small_config.hpp"
#include "trainer_helpers.hpp"

namespace cavg::rl {
namespace {

/// Blob of a checkpoint with the wall_s line removed (the only non-deterministic entry).
std::string deterministic_blob(const std::string& run_dir, OffPolicyLearner& into) {
  std::string blob = into.load(checkpoint_path(run_dir));
  const std::size_t w = blob.find("\nwall_s ");
  EXPECT_NE(w, std::string::npos);
  const std::size_t end = blob.find('\n', w + 1);
  return blob.substr(0, w) + blob.substr(end);
}

bool same_values(nn::ParamStore& x, nn::ParamStore& y) {
  if (x.size() != y.size()) return false;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!(x.at(i).value == y.at(i).value)) return false;
  return true;
}

class Resume : public ::testing::TestWithParam<std::string> {};

TEST_P(Resume, StopAndResumeEqualsAnUninterruptedRun) {
  TempDir tmp(std::string("resume_") + GetParam());
  Config cfg = small_config(GetParam());
  cfg.train.episodes = 7;
  cfg.train.checkpoint_every = 100;  // only the stop request and the end write checkpoints
  FakeEnvSettings fsettings = offpolicy_settings();
  fsettings.collide_at_step = 4;  // even seeds collide: terminal transitions in the replay
  FakeEnv full_env(fsettings);
  const TrainResult full = train_off_policy(cfg, full_env, options_for(tmp.sub("full")));
  EXPECT_EQ(full.updates, 7);

  FakeEnv env1(fsettings);
  TrainOptions o = options_for(tmp.sub("split"));
  int done = 0;
  o.progress = [&](int k, int total, double) {
    done = k;
    EXPECT_EQ(total, 7);
  };
  o.stop_requested = [&] { return done >= 4; };
  const TrainResult part = train_off_policy(cfg, env1, o);
  EXPECT_TRUE(part.stopped);
  EXPECT_EQ(part.updates, 4);
  // The replay has wrapped (capacity 20) by the stop: the resume must carry the ring position.
  FakeEnv env2(fsettings);  // a fresh process would have a fresh env
  TrainOptions o2 = options_for(tmp.sub("split"));
  o2.resume = true;
  const TrainResult rest = train_off_policy(cfg, env2, o2);
  EXPECT_FALSE(rest.stopped);
  EXPECT_EQ(rest.updates, 7);
  EXPECT_EQ(rest.episodes, 7);
  EXPECT_EQ(rest.env_steps, full.env_steps);

  EXPECT_EQ(deterministic_rows(tmp.sub("full") + "/metrics.csv"),
            deterministic_rows(tmp.sub("split") + "/metrics.csv"));
  FakeEnv dims_env(fsettings);
  const OffPolicySettings s = off_policy_settings_from_config(cfg, dims_env.dims());
  OffPolicyLearner a(s, 0), b(s, 0);
  const std::string ba = deterministic_blob(tmp.sub("full"), a);
  const std::string bb = deterministic_blob(tmp.sub("split"), b);
  EXPECT_EQ(ba, bb);  // counters, RNG states and the replay buffer, byte for byte
  EXPECT_TRUE(same_values(a.actor_params(), b.actor_params()));
  EXPECT_TRUE(same_values(a.critic_params(), b.critic_params()));
  EXPECT_TRUE(same_values(a.target_actor_params(), b.target_actor_params()));
  EXPECT_TRUE(same_values(a.target_critic_params(), b.target_critic_params()));
  EXPECT_EQ(a.actor_adam().step_count(), b.actor_adam().step_count());
  EXPECT_GT(a.actor_adam().step_count(), 0);
}

INSTANTIATE_TEST_SUITE_P(Methods, Resume,
                         ::testing::Values("ddpg", "maddpg"),
                         [](const auto& info) { return info.param; });

TEST(OffPolicyTrainer, ResumeDropsRowsAfterTheCheckpoint) {
  TempDir tmp("drop");
  Config cfg = small_config("ddpg");
  cfg.train.episodes = 5;
  cfg.train.checkpoint_every = 2;
  FakeEnv e0(offpolicy_settings());
  train_off_policy(cfg, e0, options_for(tmp.sub("full")));
  // Simulate a crash after update 3: rows 1-3 written, checkpoint at update 2.
  FakeEnv e1(offpolicy_settings());
  TrainOptions o = options_for(tmp.sub("crash"));
  int done = 0;
  o.progress = [&](int k, int, double) {
    done = k;
    if (k == 3) throw std::runtime_error("crash");
  };
  EXPECT_THROW(train_off_policy(cfg, e1, o), std::runtime_error);
  EXPECT_EQ(table(tmp.sub("crash") + "/metrics.csv").size(), 4u);
  FakeEnv e2(offpolicy_settings());
  TrainOptions o2 = options_for(tmp.sub("crash"));
  o2.resume = true;
  train_off_policy(cfg, e2, o2);
  EXPECT_EQ(deterministic_rows(tmp.sub("full") + "/metrics.csv"),
            deterministic_rows(tmp.sub("crash") + "/metrics.csv"));
}

TEST(OffPolicyTrainer, BadInputsAreRejected) {
  TempDir tmp("bad");
  FakeEnv env(offpolicy_settings());
  // Not an off-policy method.
  Config mappo = small_config("mappo");
  try {
    train_off_policy(mappo, env, options_for(tmp.sub("m")));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "method.name");
  }
  // The ranges of train.tau, train.batch_size, ... are the schema's (config_test.cpp,
  // Config.TrainRangesAreTheSchemas), checked when the config is parsed.

  // Resume from a directory that is not a run.
  Config cfg = small_config("ddpg");
  TrainOptions r = options_for(tmp.sub("missing"));
  r.resume = true;
  EXPECT_THROW(train_off_policy(cfg, env, r), InputError);
  // A fresh run over an existing one.
  cfg.train.episodes = 2;
  train_off_policy(cfg, env, options_for(tmp.sub("run")));
  EXPECT_THROW(train_off_policy(cfg, env, options_for(tmp.sub("run"))), InputError);
  // Resume with the other method: header is the same, architecture differs.
  Config other = small_config("maddpg");
  other.train.episodes = 3;
  TrainOptions ro = options_for(tmp.sub("run"));
  ro.resume = true;
  const std::string before = read_text_file(tmp.sub("run") + "/metrics.csv");
  try {
    train_off_policy(other, env, ro);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("architecture"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_text_file(tmp.sub("run") + "/metrics.csv"), before);
  // Resume with another replay size: the stored ring does not fit.
  Config resized = cfg;
  resized.train.off_policy.replay_size = 7;
  resized.train.episodes = 3;
  try {
    train_off_policy(resized, env, ro);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("train.replay_size"), std::string::npos) << e.what();
  }
  // A corrupted checkpoint.
  {
    std::string bytes = read_text_file(checkpoint_path(tmp.sub("run")));
    bytes[bytes.size() / 2] ^= 0x5a;
    write_file_atomic(checkpoint_path(tmp.sub("run")), bytes);
  }
  Config more = cfg;
  more.train.episodes = 3;
  EXPECT_THROW(train_off_policy(more, env, ro), InputError);
  EXPECT_THROW(load_off_policy(tmp.sub("run"), cfg, env.dims()), InputError);
  EXPECT_THROW(load_off_policy(tmp.sub("nothing"), cfg, env.dims()), InputError);
}

TEST(OffPolicyTrainer, NonFiniteRewardIsARuntimeErrorAndWritesNoRow) {
  TempDir tmp("nan");
  FakeEnvSettings s = offpolicy_settings();
  s.nan_after_resets = 2;
  FakeEnv env(s);
  Config cfg = small_config("maddpg");
  cfg.train.episodes = 5;
  try {
    train_off_policy(cfg, env, options_for(tmp.sub("run")));
    FAIL();
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite reward"), std::string::npos) << e.what();
  }
  EXPECT_EQ(table(tmp.sub("run") + "/metrics.csv").size(), 3u);  // header + 2 episodes
}

TEST(OffPolicyTrainer, LoadedPolicyIsTheDeterministicActorInTheBounds) {
  TempDir tmp("load");
  FakeEnvSettings s = offpolicy_settings();
  s.action_min = -3.0f;
  s.action_max = 1.0f;
  FakeEnv env(s);
  Config cfg = small_config("ddpg");
  cfg.train.episodes = 3;
  train_off_policy(cfg, env, options_for(tmp.sub("run")));
  const run::PolicyFn pi = load_off_policy(tmp.sub("run"), cfg, env.dims());
  OffPolicyLearner l(off_policy_settings_from_config(cfg, env.dims()), 0);
  l.load(checkpoint_path(tmp.sub("run")));
  const env::EnvOutput& o = env.reset(3);
  Eigen::VectorXf a, u;
  pi(o, a);
  l.act(o, u);
  ASSERT_EQ(a.size(), 4);
  for (int i = 0; i < 4; ++i) {
    EXPECT_FLOAT_EQ(a(i), -1.0f + 2.0f * u(i));  // offset -1, scale 2
    EXPECT_GE(a(i), -3.0f);
    EXPECT_LE(a(i), 1.0f);
  }
  Eigen::VectorXf again;
  pi(o, again);
  EXPECT_EQ(a, again);
}

}  // namespace
}  // namespace cavg::rl
