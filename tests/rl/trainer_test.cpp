// The trainer end to end on the fake env: a tiny learning problem, determinism, stop-and-resume
// equality, truncation of rows after the last checkpoint, bad inputs and non-finite losses.

#include "cavg/rl/trainer.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/rl/bench.hpp"
#include "small_config.hpp"

namespace cavg::rl {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    path_ = (fs::temp_directory_path() / ("cavg_rl_" + tag + "_" + std::to_string(::getpid())))
                .string();
    fs::remove_all(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string sub(const std::string& name) const { return path_join(path_, name); }

 private:
  std::string path_;
};

std::string slurp(const std::string& path) { return read_text_file(path); }

/// metrics.csv without the non-deterministic columns (wall_s = column 3, the last column).
std::vector<std::string> deterministic_rows(const std::string& path) {
  std::istringstream is(slurp(path));
  std::vector<std::string> rows;
  std::string line;
  while (std::getline(is, line)) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    std::string c;
    while (std::getline(ls, c, ',')) cells.push_back(c);
    std::string kept;
    for (std::size_t i = 0; i + 1 < cells.size(); ++i) {
      if (i == 3) continue;
      kept += cells[i] + ",";
    }
    rows.push_back(kept);
  }
  return rows;
}

TrainOptions opts(const std::string& dir) {
  TrainOptions o;
  o.out_dir = dir;
  return o;
}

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

class Learning : public ::testing::TestWithParam<MethodName> {};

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
  TempDir tmp(std::string("learn_") + to_string(GetParam()));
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
                         ::testing::Values(MethodName::kMarlCavg, MethodName::kMappo,
                                           MethodName::kPpo),
                         [](const auto& info) { return std::string(to_string(info.param)); });

test::FakeEnvSettings churn_env() {
  test::FakeEnvSettings es;
  es.collide_at_step = 5;  // even-seed episodes end by collision
  return es;
}

TEST(Trainer, SameSeedSameMetricsAndResumeEqualsUninterrupted) {
  for (MethodName m : {MethodName::kMarlCavg, MethodName::kMappo, MethodName::kPpo}) {
    SCOPED_TRACE(to_string(m));
    Config cfg = test::small_config(m);
    cfg.train.episodes = 11;
    cfg.train.episodes_per_update = 2;  // 6 updates, the last one with a single episode
    cfg.train.checkpoint_every = 2;
    TempDir tmp(std::string("repro_") + to_string(m));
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

    // Stop after update 3 (checkpoint at 3), then resume in a fresh process-like state.
    {
      test::FakeEnv env(churn_env());
      TrainOptions o = opts(tmp.sub("c"));
      int done = 0;
      o.progress = [&](int k, int total, double) {
        done = k;
        EXPECT_EQ(total, 6);
      };
      o.stop_requested = [&]() { return done >= 3; };
      const TrainResult r = train(cfg, env, o);
      EXPECT_TRUE(r.stopped);
      EXPECT_EQ(r.updates, 3);
      EXPECT_EQ(deterministic_rows(tmp.sub("c/metrics.csv")).size(), 4u);
    }
    {
      test::FakeEnv env(churn_env());
      TrainOptions o = opts(tmp.sub("c"));
      o.resume = true;
      const TrainResult r = train(cfg, env, o);
      EXPECT_FALSE(r.stopped);
      EXPECT_EQ(r.updates, 6);
      EXPECT_EQ(r.episodes, 11);
    }
    EXPECT_EQ(ref, deterministic_rows(tmp.sub("c/metrics.csv")));

    // A crash after update 3 (checkpoint at 2): the resume drops row 3 and redoes it.
    {
      test::FakeEnv env(churn_env());
      TrainOptions o = opts(tmp.sub("d"));
      o.progress = [&](int k, int, double) {
        if (k == 3) throw std::runtime_error("simulated crash");
      };
      EXPECT_THROW(train(cfg, env, o), std::runtime_error);
      EXPECT_EQ(deterministic_rows(tmp.sub("d/metrics.csv")).size(), 4u);
    }
    {
      test::FakeEnv env(churn_env());
      TrainOptions o = opts(tmp.sub("d"));
      o.resume = true;
      train(cfg, env, o);
    }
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

template <class E>
std::string expect_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no exception";
  return "";
}

TEST(Trainer, BadInputsAreInputErrorsAndOverwriteNothing) {
  Config cfg = test::small_config(MethodName::kMarlCavg);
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

  // Methods the trainer cannot train.
  for (MethodName m : {MethodName::kIdm, MethodName::kDdpg}) {
    Config c = cfg;
    c.method.name = m;
    const std::string what = expect_error<ConfigError>([&] { train(c, env, opts(tmp.sub("x"))); });
    EXPECT_NE(what.find("method.name"), std::string::npos) << what;
  }
  EXPECT_FALSE(path_exists(tmp.sub("x")));
}

TEST(Trainer, NonFiniteLossNamesTheUpdateAndLeavesAConsistentRun) {
  Config cfg = test::small_config(MethodName::kMarlCavg);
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
  Config cfg = test::small_config(MethodName::kMarlCavg);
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
  Config cfg = test::small_config(MethodName::kMarlCavg);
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

TEST(Bench, SplitsTimeIntoSimulationInferenceAndUpdate) {
  Config cfg = test::small_config(MethodName::kMarlCavg);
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
}

}  // namespace
}  // namespace cavg::rl

namespace cavg::rl {
namespace {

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
  for (const MethodName m : {MethodName::kMarlCavg, MethodName::kMappo, MethodName::kPpo}) {
    test::FakeEnvSettings es;  // 4 agent slots, horizon 6
    es.churn = false;
    test::FakeEnv env(es);
    Config cfg = test::small_config(m);
    cfg.train.episodes = 4;
    cfg.train.episodes_per_update = 2;  // 12 frames per update
    cfg.train.ppo.epochs = 3;
    cfg.train.ppo.minibatches = 5;
    TempDir tmp(std::string("budget_") + to_string(m));
    train(cfg, env, opts(tmp.sub("fixed")));
    EXPECT_EQ(adam_steps(tmp.sub("fixed")), (std::vector<int>{15, 15})) << to_string(m);
    // Rows per minibatch instead: 16 rows are 4 frames of 4 agents (3 minibatches per epoch), but
    // 16 frames of the centralised policy (one minibatch larger than the 12-frame rollout).
    cfg.train.ppo.minibatches = 0;
    cfg.train.ppo.minibatch = 16;
    train(cfg, env, opts(tmp.sub("rows")));
    const int per_update = m == MethodName::kPpo ? 3 : 9;
    EXPECT_EQ(adam_steps(tmp.sub("rows")), (std::vector<int>{per_update, per_update}))
        << to_string(m);
  }
}

}  // namespace
}  // namespace cavg::rl
