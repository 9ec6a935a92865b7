// The trainer end to end on the fake env: a tiny learning problem, determinism, stop-and-resume
// equality, truncation of rows after the last checkpoint, the Adam steps per update and the
// benchmark's time split (bad inputs and failed updates: trainer_failures_test.cpp).

#include "cavg/rl/onpolicy/trainer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/nn/backend.hpp"
#include "cavg/nn/lanes.hpp"
#include "cavg/rl/bench.hpp"
#include "small_config.hpp"
#include "trainer_helpers.hpp"

namespace cavg::rl {
namespace {

using test::churn_env;
using test::deterministic_rows;
using test::opts;
using test::slurp;
using test::TempDir;

TEST(Trainer, MetricsHeaderIsTheInterface) {
  const std::string h = metrics_header();
  EXPECT_EQ(h.rfind("update,episodes,env_steps,wall_s,return_mean,velocity_mean_mps,"
                    "accel_abs_mean_mps2,collisions,",
                    0),
            0u);
  for (const char* s : {"policy_loss", "value_loss", "entropy", "approx_kl", "clip_frac",
                        "explained_variance", "grad_norm", "lr", "env_steps_per_s"}) {
    EXPECT_NE(h.find(s), std::string::npos) << s;
  }
}

class Learning : public ::testing::TestWithParam<std::string> {};

// One-step problem: reward -|a - 0.4| for every agent, constant observation. The initial mean
// action is ~0 (small-gain tanh head); after 40 updates the deterministic action is within 0.1
// of 0.4.
TEST_P(Learning, MeanMovesToTheTarget) {
  test::FakeEnvSettings es;
  es.max_agents = 2;
  es.horizon = 1;
  es.churn = false;
  es.targets = {0.4f};
  test::FakeEnv env(es);
  Config cfg = test::small_config(GetParam());
  cfg.train.episodes = 640;
  cfg.train.episodes_per_update = 16;
  cfg.train.ppo.epochs = 4;
  cfg.train.ppo.minibatch = 16;
  cfg.train.lr = 1e-2;
  cfg.train.checkpoint_every = 100;
  TempDir tmp(std::string("learn_") + GetParam());
  const TrainResult r = train(cfg, env, opts(tmp.sub("run")));
  EXPECT_EQ(r.updates, 40);
  EXPECT_EQ(r.episodes, 640);
  EXPECT_EQ(r.env_steps, 640);
  const run::PolicyFn pol = load_policy(tmp.sub("run"), cfg, env.dims());
  Eigen::VectorXf a;
  pol(env.reset(123), a);
  EXPECT_NEAR(a(0), 0.4f, 0.1f);
  EXPECT_NEAR(a(1), 0.4f, 0.1f);
  EXPECT_GT(r.last_return_mean, -0.3);  // initial expected |a - c| with std e^-0.5 is ~0.55
}

INSTANTIATE_TEST_SUITE_P(Policies, Learning,
                         ::testing::Values("marl_cavg", "mappo",
                                           "ppo"),
                         [](const auto& info) { return info.param; });

// A run of `cfg` (6 updates) into `dir`, stopped after update 3, then resumed to the end.
void stop_after_update_3_then_resume(const Config& cfg, const std::string& dir) {
  // Stop after update 3 (checkpoint at 3), then resume in a fresh process-like state.
  {
    test::FakeEnv env(churn_env());
    TrainOptions o = opts(dir);
    int done = 0;
    o.progress = [&](int k, int total, double) {
      done = k;
      EXPECT_EQ(total, 6);
    };
    o.stop_requested = [&]() { return done >= 3; };
    const TrainResult r = train(cfg, env, o);
    EXPECT_TRUE(r.stopped);
    EXPECT_EQ(r.updates, 3);
    EXPECT_EQ(deterministic_rows(dir + "/metrics.csv").size(), 4u);
  }
  {
    test::FakeEnv env(churn_env());
    TrainOptions o = opts(dir);
    o.resume = true;
    const TrainResult r = train(cfg, env, o);
    EXPECT_FALSE(r.stopped);
    EXPECT_EQ(r.updates, 6);
    EXPECT_EQ(r.episodes, 11);
  }
}

// A run of `cfg` into `dir` that crashes after update 3 (checkpoint at 2), then resumed.
void crash_after_update_3_then_resume(const Config& cfg, const std::string& dir) {
  // A crash after update 3 (checkpoint at 2): the resume drops row 3 and redoes it.
  {
    test::FakeEnv env(churn_env());
    TrainOptions o = opts(dir);
    o.progress = [&](int k, int, double) {
      if (k == 3) throw std::runtime_error("simulated crash");
    };
    EXPECT_THROW(train(cfg, env, o), std::runtime_error);
    EXPECT_EQ(deterministic_rows(dir + "/metrics.csv").size(), 4u);
  }
  {
    test::FakeEnv env(churn_env());
    TrainOptions o = opts(dir);
    o.resume = true;
    train(cfg, env, o);
  }
}

TEST(Trainer, SameSeedSameMetricsAndResumeEqualsUninterrupted) {
  for (const std::string m : {"marl_cavg", "mappo", "ppo"}) {
    SCOPED_TRACE(m);
    Config cfg = test::small_config(m);
    cfg.train.episodes = 11;
    cfg.train.episodes_per_update = 2;  // 6 updates, the last one with a single episode
    cfg.train.checkpoint_every = 2;
    TempDir tmp(std::string("repro_") + m);
    {
      test::FakeEnv env(churn_env());
      train(cfg, env, opts(tmp.sub("a")));
    }
    {
      test::FakeEnv env(churn_env());
      train(cfg, env, opts(tmp.sub("b")));
    }
    const auto ref = deterministic_rows(tmp.sub("a/metrics.csv"));
    ASSERT_EQ(ref.size(), 7u);
    EXPECT_EQ(ref[6].rfind("6,11,", 0), 0u) << ref[6];
    EXPECT_EQ(ref, deterministic_rows(tmp.sub("b/metrics.csv")));
    EXPECT_NE(slurp(tmp.sub("a/metrics.csv")).find(",1,"), std::string::npos);  // a collision

    stop_after_update_3_then_resume(cfg, tmp.sub("c"));
    EXPECT_EQ(ref, deterministic_rows(tmp.sub("c/metrics.csv")));

    crash_after_update_3_then_resume(cfg, tmp.sub("d"));
    EXPECT_EQ(ref, deterministic_rows(tmp.sub("d/metrics.csv")));
    // Same final parameters: identical deterministic actions.
    test::FakeEnv env(churn_env());
    const run::PolicyFn pa = load_policy(tmp.sub("a"), cfg, env.dims());
    const run::PolicyFn pd = load_policy(tmp.sub("d"), cfg, env.dims());
    Eigen::VectorXf xa, xd;
    const env::EnvOutput& o = env.reset(77);
    pa(o, xa);
    pd(o, xd);
    EXPECT_EQ(xa, xd);
  }
}

// The update's two lanes (nn/lanes.hpp) keep each network's arithmetic: the same metrics and the
// same checkpoint, byte for byte, with 1 and 2 threads.
TEST(Trainer, UpdateThreadsDoNotChangeResults) {
  for (const std::string m : {"marl_cavg", "mappo", "ppo"}) {
    SCOPED_TRACE(m);
    Config cfg = test::small_config(m);
    cfg.model = ModelConfig{};  // full-width networks: lanes long enough to overlap
    cfg.train.episodes = 4;
    cfg.train.episodes_per_update = 2;
    TempDir tmp(std::string("threads_") + m);
    for (int n : {1, 2}) {
      nn::set_threads(n);
      test::FakeEnv env(churn_env());
      train(cfg, env, opts(tmp.sub("t" + std::to_string(n))));
    }
    nn::set_threads(1);
    EXPECT_EQ(deterministic_rows(tmp.sub("t1/metrics.csv")),
              deterministic_rows(tmp.sub("t2/metrics.csv")));
    // The same final parameters: the same deterministic actions.
    test::FakeEnv env(churn_env());
    const run::PolicyFn p1 = load_policy(tmp.sub("t1"), cfg, env.dims());
    const run::PolicyFn p2 = load_policy(tmp.sub("t2"), cfg, env.dims());
    for (std::uint64_t seed : {3u, 77u}) {
      Eigen::VectorXf x1, x2;
      const env::EnvOutput& o = env.reset(seed);
      p1(o, x1);
      p2(o, x2);
      EXPECT_EQ(x1, x2);
    }
  }
}

TEST(Bench, SplitsTimeIntoSimulationInferenceAndUpdate) {
  Config cfg = test::small_config("marl_cavg");
  cfg.train.episodes_per_update = 2;
  test::FakeEnv env(churn_env());
  TrainBenchSettings s;
  s.updates = 2;
  const TrainBenchResult r = bench_training(cfg, env, s);
  EXPECT_EQ(r.updates, 2);
  EXPECT_GT(r.env_steps, 0);
  EXPECT_GT(r.samples, r.env_steps);  // several agents per step
  EXPECT_GT(r.inference_s, 0.0);
  EXPECT_GT(r.update_s, 0.0);
  EXPECT_LE(r.sim_s + r.inference_s + r.update_s, r.total_s * 1.01 + 1e-4);
  EXPECT_NEAR(r.env_steps_per_s, r.env_steps / r.total_s, 1e-6 * r.env_steps_per_s);
  // The update's GEMM work: 2 updates x epochs x minibatches steps, each counting its present
  // rows; its rate per CPU-second against the plain GEMM's.
  EXPECT_GT(r.update_gemm_flops, 0.0);
  EXPECT_GT(r.update_cpu_s, 0.0);
  EXPECT_LE(r.update_cpu_s, r.update_s * 1.01 + 1e-3);
  EXPECT_NEAR(r.update_gflops, r.update_gemm_flops / r.update_cpu_s * 1e-9, 1e-9 * r.update_gflops);
  EXPECT_GT(r.gemm_gflops, 0.0);
  EXPECT_NEAR(r.update_gemm_ratio, r.update_gflops / r.gemm_gflops, 1e-9);
  // The products' own time: inside the update, a real part of it, and the rate over it.
  EXPECT_GT(r.update_product_s, 0.0);
  EXPECT_GT(r.update_product_share, 0.0);
  EXPECT_LE(r.update_product_s, r.update_s * 1.01 + 1e-3);
  EXPECT_NEAR(r.update_product_share, r.update_product_s / r.update_cpu_s, 1e-12);
  EXPECT_NEAR(r.product_gflops, r.update_gemm_flops / r.update_product_s * 1e-9,
              1e-9 * r.product_gflops);
  EXPECT_FALSE(nn::product_timing());  // off again after the bench
}

/// The adam_steps column of every metrics.csv row of `run`.
std::vector<int> adam_steps(const std::string& run) {
  std::istringstream is(read_text_file(run + "/metrics.csv"));
  std::string line;
  std::getline(is, line);
  std::vector<std::string> head;
  {
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) head.push_back(c);
  }
  const auto col = std::find(head.begin(), head.end(), "adam_steps") - head.begin();
  std::vector<int> out;
  while (std::getline(is, line)) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    out.push_back(std::stoi(cells.at(col)));
  }
  return out;
}

// method.md "Optimisation budget": train.minibatches fixes the Adam steps per update at
// epochs * minibatches whatever the method and agent count; the legacy row count does not.
TEST(Trainer, MinibatchesFixTheAdamStepsOfEveryMethod) {
  for (const std::string m : {"marl_cavg", "mappo", "ppo"}) {
    test::FakeEnvSettings es;  // 4 agent slots, horizon 6
    es.churn = false;
    test::FakeEnv env(es);
    Config cfg = test::small_config(m);
    cfg.train.episodes = 4;
    cfg.train.episodes_per_update = 2;  // 12 frames per update
    cfg.train.ppo.epochs = 3;
    cfg.train.ppo.minibatches = 5;
    TempDir tmp(std::string("budget_") + m);
    train(cfg, env, opts(tmp.sub("fixed")));
    EXPECT_EQ(adam_steps(tmp.sub("fixed")), (std::vector<int>{15, 15})) << m;
    // Rows per minibatch instead: 16 rows are 4 frames of 4 agents (3 minibatches per epoch), but
    // 16 frames of the centralised policy (one minibatch larger than the 12-frame rollout).
    cfg.train.ppo.minibatches = 0;
    cfg.train.ppo.minibatch = 16;
    train(cfg, env, opts(tmp.sub("rows")));
    const int per_update = m == "ppo" ? 3 : 9;
    EXPECT_EQ(adam_steps(tmp.sub("rows")), (std::vector<int>{per_update, per_update}))
        << m;
  }
}

}  // namespace
}  // namespace cavg::rl
