// The off-policy trainer end to end on the fake env: a tiny seeded learning problem (the actor
// moves to the targets), warm start and exploration noise, reproducible metrics.csv (stop-and-
// resume, bad inputs, non-finite rewards, loading for evaluation: trainer_resume_test.cpp).

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <sstream>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/seeds.hpp"
#include "cavg/rl/bench.hpp"
#include "cavg/rl/offpolicy/ddpg.hpp"
#include "small_config.hpp"
#include "trainer_helpers.hpp"

namespace cavg::rl {
namespace {

TEST(OffPolicyTrainer, HeaderStartsWithTheInterfaceColumns) {
  const std::string h = off_policy_metrics_header();
  EXPECT_EQ(h.rfind("update,episodes,env_steps,wall_s,return_mean,velocity_mean_mps,"
                    "accel_abs_mean_mps2,collisions,critic_loss,actor_loss,q_mean",
                    0),
            0u);
  EXPECT_EQ(h.substr(h.size() - std::string(",env_steps_per_s").size()), ",env_steps_per_s");
  // The method registry's families.
  EXPECT_EQ(find_method_config("ddpg")->family, MethodFamily::kOffPolicy);
  EXPECT_EQ(find_method_config("maddpg")->family, MethodFamily::kOffPolicy);
  EXPECT_EQ(find_method_config("mappo")->family, MethodFamily::kOnPolicy);
  EXPECT_EQ(find_method_config("idm")->family, MethodFamily::kFixed);
  EXPECT_FALSE(find_method_config("idm")->trains);
}

class Learning : public ::testing::TestWithParam<std::string> {};

// One-step-return bandit with churn: reward -mean (a_i - c_i)^2, gamma 0. After training the
// deterministic actor of every alive slot sits near its target (initially all near 0).
TEST_P(Learning, ActorMovesToTheTargets) {
  TempDir tmp(std::string("learn_") + GetParam());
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
                         ::testing::Values("ddpg", "maddpg"),
                         [](const auto& info) { return info.param; });

TEST(OffPolicyTrainer, WarmStartColumnsAndReplaySize) {
  TempDir tmp("warm");
  FakeEnv env(offpolicy_settings());  // horizon 6
  Config cfg = small_config("maddpg");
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

// The bench times episodes after the warm start, with the gradient steps training takes there
// (WarmStartColumnsAndReplaySize: 6 per 6-step episode once past step 14 with 8 stored).
TEST(OffPolicyBench, TimesEpisodesAfterTheWarmStartWithTheirGradientSteps) {
  FakeEnv env(offpolicy_settings());  // horizon 6
  Config cfg = small_config("maddpg");
  cfg.train.off_policy.warm_start_steps = 14;
  cfg.train.off_policy.batch_size = 8;
  cfg.train.off_policy.replay_size = 20;
  const OffPolicyBenchResult r = bench_off_policy(cfg, env, 2);
  EXPECT_EQ(r.method, "maddpg");
  EXPECT_EQ(r.episodes, 2);
  EXPECT_EQ(r.env_steps, 12);
  EXPECT_EQ(r.grad_steps, 12);
  EXPECT_GT(r.total_s, 0.0);
  EXPECT_NEAR(r.env_steps_per_s, 12 / r.total_s, 1e-9 * r.env_steps_per_s);
  cfg.train.off_policy.update_every_steps = 4;  // 12 steps after 18: gradient steps at 20, 24, 28
  EXPECT_EQ(bench_off_policy(cfg, env, 2).grad_steps, 3);
  Config on = small_config("marl_cavg");
  EXPECT_THROW(bench_off_policy(on, env, 1), ConfigError);
}

TEST(OffPolicyTrainer, UpdateEveryStepsThinsTheGradientSteps) {
  TempDir tmp("every");
  FakeEnv env(offpolicy_settings());  // horizon 6
  Config cfg = small_config("ddpg");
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
    Config cfg = small_config("ddpg");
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
  Config cfg = small_config("ddpg");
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
  ASSERT_FALSE(small_config("ddpg").train.off_policy.warm_start_uniform);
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
  Config cfg = small_config("maddpg");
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
  for (const std::string m : {"ddpg", "maddpg"}) {
    Config cfg = small_config(m);
    const std::string tag = m;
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

}  // namespace
}  // namespace cavg::rl
