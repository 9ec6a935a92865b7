// The off-policy trainer end to end on the fake env: a tiny seeded learning problem (the actor
// moves to the targets), warm start and exploration noise, reproducible metrics.csv, stop-and-
// resume equality (replay included), bad inputs, non-finite rewards, loading for evaluation.

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <unistd.h>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/seeds.hpp"
#include "cavg/rl/ddpg.hpp"
#include "small_config.hpp"

namespace cavg::rl {
namespace {

namespace fs = std::filesystem;
using offtest::FakeEnv;
using offtest::FakeEnvSettings;
using offtest::offpolicy_settings;
using offtest::small_config;

class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    path_ = (fs::temp_directory_path() / ("cavg_offp_" + tag + "_" + std::to_string(::getpid())))
                .string();
    fs::remove_all(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string sub(const std::string& name) const { return path_join(path_, name); }

 private:
  std::string path_;
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream is(s);
  while (std::getline(is, cur, sep)) out.push_back(cur);
  return out;
}

/// metrics.csv rows without wall_s (column 3) and env_steps_per_s (last column).
std::vector<std::string> deterministic_rows(const std::string& path) {
  std::vector<std::string> rows;
  for (const std::string& line : split(read_text_file(path), '\n')) {
    std::vector<std::string> f = split(line, ',');
    f.erase(f.begin() + 3);
    f.pop_back();
    std::string r;
    for (const std::string& x : f) r += x + ",";
    rows.push_back(r);
  }
  return rows;
}

int column(const std::string& name) {
  const std::vector<std::string> h = split(off_policy_metrics_header(), ',');
  for (std::size_t i = 0; i < h.size(); ++i)
    if (h[i] == name) return static_cast<int>(i);
  return -1;
}

std::vector<std::vector<std::string>> table(const std::string& path) {
  std::vector<std::vector<std::string>> t;
  for (const std::string& line : split(read_text_file(path), '\n')) t.push_back(split(line, ','));
  return t;
}

TrainOptions options_for(const std::string& dir) {
  TrainOptions o;
  o.out_dir = dir;
  return o;
}

TEST(OffPolicyTrainer, HeaderStartsWithTheInterfaceColumns) {
  const std::string h = off_policy_metrics_header();
  EXPECT_EQ(h.rfind("update,episodes,env_steps,wall_s,return_mean,velocity_mean_mps,"
                    "accel_abs_mean_mps2,collisions,critic_loss,actor_loss,q_mean",
                    0),
            0u);
  EXPECT_EQ(h.substr(h.size() - std::string(",env_steps_per_s").size()), ",env_steps_per_s");
  EXPECT_TRUE(is_off_policy_method(MethodName::kDdpg));
  EXPECT_TRUE(is_off_policy_method(MethodName::kMaddpg));
  EXPECT_FALSE(is_off_policy_method(MethodName::kMappo));
  EXPECT_FALSE(is_off_policy_method(MethodName::kIdm));
}

class Learning : public ::testing::TestWithParam<MethodName> {};

// One-step-return bandit with churn: reward -mean (a_i - c_i)^2, gamma 0. After training the
// deterministic actor of every alive slot sits near its target (initially all near 0).
TEST_P(Learning, ActorMovesToTheTargets) {
  TempDir tmp(std::string("learn_") + to_string(GetParam()));
  FakeEnvSettings fs_ = offpolicy_settings();
  fs_.horizon = 10;
  FakeEnv env(fs_);
  Config cfg = small_config(GetParam());
  cfg.model.hidden = 32;
  cfg.train.episodes = 300;
  cfg.train.gamma = 0.0;
  cfg.train.off_policy.batch_size = 64;
  cfg.train.off_policy.replay_size = 2000;
  cfg.train.off_policy.warm_start_steps = 100;
  // a bandit: cover the action range before learning
  cfg.train.off_policy.warm_start_uniform = true;
  cfg.train.off_policy.exploration_std = 0.3;
  cfg.train.off_policy.tau = 0.05;
  cfg.train.checkpoint_every = 1000;
  const TrainResult r = train_off_policy(cfg, env, options_for(tmp.sub("run")));
  EXPECT_EQ(r.updates, 300);
  EXPECT_EQ(r.episodes, 300);
  EXPECT_EQ(r.env_steps, 3000);

  const run::PolicyFn pi = load_off_policy(tmp.sub("run"), cfg, env.dims());
  const env::EnvOutput& o = env.reset(12345);
  env::EnvOutput probe = o;
  probe.alive.setOnes();  // every slot, even those that are absent at step 0
  for (int i = 0; i < 4; ++i) {
    probe.obs(i, 0) = env.target(i);
    probe.obs(i, 1) = 0.5f;
    probe.obs(i, 2) = static_cast<float>(i) / 4;
  }
  Eigen::VectorXf a;
  pi(probe, a);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(a(i), env.target(i), 0.12) << "slot " << i;
  }
  // Returns improved: the last 10 episodes against the first 10 (warm start, random actions).
  const auto t = table(tmp.sub("run") + "/metrics.csv");
  const int ret = column("return_mean");
  double first = 0, last = 0;
  for (int k = 1; k <= 10; ++k) first += std::stod(t[k][ret]) / 10;
  for (int k = 291; k <= 300; ++k) last += std::stod(t[k][ret]) / 10;
  EXPECT_GT(last, first + 1.0) << first << " -> " << last;
}

INSTANTIATE_TEST_SUITE_P(Methods, Learning,
                         ::testing::Values(MethodName::kDdpg, MethodName::kMaddpg),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST(OffPolicyTrainer, WarmStartColumnsAndReplaySize) {
  TempDir tmp("warm");
  FakeEnv env(offpolicy_settings());  // horizon 6
  Config cfg = small_config(MethodName::kMaddpg);
  cfg.train.off_policy.warm_start_steps = 14;
  cfg.train.off_policy.batch_size = 8;
  cfg.train.off_policy.replay_size = 20;
  cfg.train.episodes = 5;
  train_off_policy(cfg, env, options_for(tmp.sub("run")));
  const auto t = table(tmp.sub("run") + "/metrics.csv");
  ASSERT_EQ(t.size(), 6u);
  const int gs = column("grad_steps"), rs = column("replay_size"), ex = column("exploring");
  const int es = column("env_steps");
  // env steps 6, 12, 18, 24, 30; gradient steps after every env step > 14 with >= 8 stored.
  const std::vector<std::string> steps = {"6", "12", "18", "24", "30"};
  const std::vector<std::string> grads = {"0", "0", "4", "6", "6"};
  const std::vector<std::string> sizes = {"6", "12", "18", "20", "20"};
  const std::vector<std::string> expl = {"1", "1", "1", "0", "0"};
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(t[k + 1][es], steps[k]);
    EXPECT_EQ(t[k + 1][gs], grads[k]) << "row " << k + 1;
    EXPECT_EQ(t[k + 1][rs], sizes[k]);
    EXPECT_EQ(t[k + 1][ex], expl[k]);
  }
  // Losses are zero while no gradient step has been made, non-zero after.
  EXPECT_EQ(t[1][column("critic_loss")], "0");
  EXPECT_NE(t[3][column("critic_loss")], "0");
}

TEST(OffPolicyTrainer, UpdateEveryStepsThinsTheGradientSteps) {
  TempDir tmp("every");
  FakeEnv env(offpolicy_settings());  // horizon 6
  Config cfg = small_config(MethodName::kDdpg);
  cfg.train.off_policy.warm_start_steps = 0;
  cfg.train.off_policy.batch_size = 2;
  cfg.train.episodes = 3;
  cfg.train.off_policy.update_every_steps = 4;
  train_off_policy(cfg, env, options_for(tmp.sub("run")));
  const auto t = table(tmp.sub("run") + "/metrics.csv");
  ASSERT_EQ(t.size(), 4u);
  // Gradient steps at env steps 4, 8, 12, 16: one in each of episodes 1 (steps 1-6), 2 (7-12)
  // twice, and 3 (13-18) once.
  const int gs = column("grad_steps");
  EXPECT_EQ(t[1][gs], "1");
  EXPECT_EQ(t[2][gs], "2");
  EXPECT_EQ(t[3][gs], "1");
}

TEST(OffPolicyTrainer, TheLearnerSeesScaledRewardsAndMetricsStayUnscaled) {
  TempDir tmp("scale");
  std::vector<std::vector<std::vector<std::string>>> t;
  for (double scale : {1.0, 0.5}) {
    FakeEnv env(offpolicy_settings());  // horizon 6
    Config cfg = small_config(MethodName::kDdpg);
    cfg.train.gamma = 0.0;  // target = learner reward
    // episode 2 (steps 7-12) has exactly one gradient step
    cfg.train.off_policy.warm_start_steps = 11;
    cfg.train.episodes = 2;
    cfg.train.reward_scale = scale;
    const std::string dir = tmp.sub("s" + std::to_string(scale));
    train_off_policy(cfg, env, options_for(dir));
    t.push_back(table(dir + "/metrics.csv"));
  }
  const int tm = column("target_mean"), ret = column("return_mean"), gs = column("grad_steps");
  ASSERT_EQ(t[0][2][gs], "1");
  EXPECT_EQ(t[0][1][ret], t[1][1][ret]);
  EXPECT_EQ(t[0][2][ret], t[1][2][ret]);
  const double full = std::stod(t[0][2][tm]), half = std::stod(t[1][2][tm]);
  EXPECT_LT(full, -0.01);
  EXPECT_DOUBLE_EQ(half, 0.5 * full);
}

/// The actions applied by 20 DDPG episodes of 50 steps that never leave the warm start, with
/// bounds [-3, 1]; `uniform` = train.warm_start_uniform.
std::vector<float> warm_start_actions(bool uniform) {
  TempDir tmp(uniform ? "warm_uniform" : "warm_actor");
  FakeEnvSettings s = offpolicy_settings();
  s.churn = false;
  s.action_min = -3.0f;
  s.action_max = 1.0f;
  s.horizon = 50;
  FakeEnv env(s);
  Config cfg = small_config(MethodName::kDdpg);
  cfg.train.episodes = 20;
  cfg.train.off_policy.warm_start_steps = 1000;  // never leaves the warm start
  cfg.train.off_policy.warm_start_uniform = uniform;
  train_off_policy(cfg, env, options_for(tmp.sub("run")));
  return env.applied();
}

void mean_var(const std::vector<float>& a, double& mean, double& var) {
  mean = var = 0;
  for (float x : a) mean += x / a.size();
  for (float x : a) var += (x - mean) * (x - mean) / a.size();
}

TEST(OffPolicyTrainer, WarmStartActionsAreUniformInTheBounds) {
  const std::vector<float> a = warm_start_actions(true);
  ASSERT_EQ(a.size(), 4000u);
  double mean, var;
  mean_var(a, mean, var);
  EXPECT_NEAR(mean, -1.0, 0.06);             // U(-3, 1)
  EXPECT_NEAR(var, 16.0 / 12.0, 0.08);       // (b - a)^2 / 12
  EXPECT_GE(*std::min_element(a.begin(), a.end()), -3.0f);
  EXPECT_LT(*std::min_element(a.begin(), a.end()), -2.95f);
  EXPECT_LE(*std::max_element(a.begin(), a.end()), 1.0f);
  EXPECT_GT(*std::max_element(a.begin(), a.end()), 0.95f);
}

// The default warm start (method.md "Exploration in traffic") acts with the untrained actor, whose
// output is near the action centre, plus the exploration noise: not uniform over the bounds.
TEST(OffPolicyTrainer, DefaultWarmStartIsTheActorPlusExplorationNoise) {
  ASSERT_FALSE(small_config(MethodName::kDdpg).train.off_policy.warm_start_uniform);
  const std::vector<float> a = warm_start_actions(false);
  ASSERT_EQ(a.size(), 4000u);
  double mean, var;
  mean_var(a, mean, var);
  // Noise std exploration_std * half range = 0.2 * 2 = 0.4 about an actor output near the centre
  // (-1); uniform actions would have variance 16 / 12.
  EXPECT_NEAR(mean, -1.0, 0.3);
  EXPECT_LT(var, 0.4 * 0.4 * 1.5);
  EXPECT_GT(var, 0.4 * 0.4 * 0.5);
}

TEST(OffPolicyTrainer, ExplorationNoiseHasStdExplorationTimesHalfRange) {
  TempDir tmp("noise");
  FakeEnvSettings s = offpolicy_settings();
  s.churn = false;
  s.action_min = -2.0f;
  s.action_max = 2.0f;
  s.horizon = 50;
  FakeEnv env(s);
  Config cfg = small_config(MethodName::kMaddpg);
  cfg.train.episodes = 20;
  cfg.train.off_policy.warm_start_steps = 0;
  cfg.train.off_policy.exploration_std = 0.1;
  cfg.train.lr = 0.0;  // the actor never changes: applied = mu(o) + noise
  train_off_policy(cfg, env, options_for(tmp.sub("run")));
  // The deterministic actions of the untrained actor, from its checkpoint (lr 0: unchanged).
  const run::PolicyFn pi = load_off_policy(tmp.sub("run"), cfg, env.dims());
  const std::vector<float>& a = env.applied();
  ASSERT_EQ(a.size(), 4000u);
  // Recreate each step's observation to get mu: obs = [c_i, step/h, i/4].
  env::EnvOutput probe = env.reset(1);
  double sum = 0, sq = 0;
  std::size_t n = 0;
  Eigen::VectorXf mu;
  for (int ep = 0; ep < 20; ++ep) {
    for (int t = 0; t < 50; ++t) {
      for (int i = 0; i < 4; ++i) probe.obs(i, 1) = static_cast<float>(t) / 50;
      pi(probe, mu);
      for (int i = 0; i < 4; ++i) {
        const double d = a[n++] - mu(i);
        sum += d;
        sq += d * d;
      }
    }
  }
  const double m = sum / n, sd = std::sqrt(sq / n - m * m);
  EXPECT_NEAR(m, 0.0, 0.02);
  EXPECT_NEAR(sd, 0.2, 0.01);  // 0.1 * (2 - (-2)) / 2
}

TEST(OffPolicyTrainer, MetricsAreReproducibleAndSeedDependent) {
  TempDir tmp("repro");
  for (MethodName m : {MethodName::kDdpg, MethodName::kMaddpg}) {
    Config cfg = small_config(m);
    const std::string tag = to_string(m);
    FakeEnv e1(offpolicy_settings()), e2(offpolicy_settings()), e3(offpolicy_settings());
    train_off_policy(cfg, e1, options_for(tmp.sub(tag + "a")));
    train_off_policy(cfg, e2, options_for(tmp.sub(tag + "b")));
    Config other = cfg;
    other.seed = cfg.seed + 1;
    train_off_policy(other, e3, options_for(tmp.sub(tag + "c")));
    const auto a = deterministic_rows(tmp.sub(tag + "a") + "/metrics.csv");
    const auto b = deterministic_rows(tmp.sub(tag + "b") + "/metrics.csv");
    const auto c = deterministic_rows(tmp.sub(tag + "c") + "/metrics.csv");
    ASSERT_EQ(a.size(), 7u);
    EXPECT_EQ(a, b) << tag;
    EXPECT_NE(a, c) << tag;
  }
}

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

class Resume : public ::testing::TestWithParam<MethodName> {};

TEST_P(Resume, StopAndResumeEqualsAnUninterruptedRun) {
  TempDir tmp(std::string("resume_") + to_string(GetParam()));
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
                         ::testing::Values(MethodName::kDdpg, MethodName::kMaddpg),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST(OffPolicyTrainer, ResumeDropsRowsAfterTheCheckpoint) {
  TempDir tmp("drop");
  Config cfg = small_config(MethodName::kDdpg);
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
  Config mappo = small_config(MethodName::kMappo);
  try {
    train_off_policy(mappo, env, options_for(tmp.sub("m")));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "method.name");
  }
  Config bad = small_config(MethodName::kDdpg);
  bad.train.off_policy.tau = 0.0;
  try {
    train_off_policy(bad, env, options_for(tmp.sub("t")));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "train.tau");
  }
  bad = small_config(MethodName::kDdpg);
  bad.train.off_policy.batch_size = 0;
  EXPECT_THROW(train_off_policy(bad, env, options_for(tmp.sub("b"))), ConfigError);

  // Resume from a directory that is not a run.
  Config cfg = small_config(MethodName::kDdpg);
  TrainOptions r = options_for(tmp.sub("missing"));
  r.resume = true;
  EXPECT_THROW(train_off_policy(cfg, env, r), InputError);
  // A fresh run over an existing one.
  cfg.train.episodes = 2;
  train_off_policy(cfg, env, options_for(tmp.sub("run")));
  EXPECT_THROW(train_off_policy(cfg, env, options_for(tmp.sub("run"))), InputError);
  // Resume with the other method: header is the same, architecture differs.
  Config other = small_config(MethodName::kMaddpg);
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
  Config cfg = small_config(MethodName::kMaddpg);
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
  Config cfg = small_config(MethodName::kDdpg);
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
