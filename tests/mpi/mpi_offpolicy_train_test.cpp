// Data-parallel ddpg/maddpg training under `mpirun -np 2` (ctest label mpi), on the off-policy
// tests' fake env, whose episodes with an even seed end early by a collision: the two ranks'
// episodes then have different lengths and the lockstep rounds must still keep every network
// bit-identical. Also: the reducer's gather/scatter, the learner's non-participating worker,
// reproducibility, a 1-rank group against the plain run, and stop on one rank then resume.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "../rl_offpolicy/small_config.hpp"
#include "../support/metrics_csv.hpp"
#include "mpi_test_util.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/seeds.hpp"
#include "cavg/rl/offpolicy/ddpg.hpp"
#include "cavg/rl/parallel/mpi_reducer.hpp"
#include "cavg/rl/onpolicy/trainer.hpp"

using cavg_test::metrics_without_timing;
using cavg_test::param_bytes;
using cavg_test::read_text;
using cavg_test::shared_dir;
using cavg_test::world_rank;
using cavg_test::read_csv;
using namespace cavg::rl;
using namespace cavg::rl::offtest;
using cavg::Config;
namespace fs = std::filesystem;

namespace {

struct Outcome {
  TrainResult result;
  std::vector<std::string> params;  ///< 4 networks per update: actor, critic, targets
  bool identical = true;            ///< the ranks agreed after every call
};

Outcome run(const Config& cfg, const std::string& out, GradientReducer* reducer,
            bool resume = false, std::function<bool()> stop = nullptr) {
  FakeEnvSettings fs_settings = offpolicy_settings();
  fs_settings.collide_at_step = 3;  // even seeds: 3-step episodes; odd: the 6-step horizon
  FakeEnv env(fs_settings);
  Outcome o;
  TrainOptions opt;
  opt.out_dir = out;
  opt.resume = resume;
  opt.reducer = reducer;
  opt.stop_requested = std::move(stop);
  opt.after_update = [&](int, const cavg::nn::ParamStore& p) {
    const std::string mine = param_bytes(p);
    o.params.push_back(mine);
    if (reducer) {
      for (const std::string& other : reducer->all_gather(mine))
        o.identical = o.identical && other == mine;
    }
  };
  o.result = train_off_policy(cfg, env, opt);
  return o;
}

// Length of the fake env's episode with `seed` (collide_at_step 3, horizon 6).
int episode_length(std::uint64_t seed) { return seed % 2 == 0 ? 3 : 6; }

class MpiOffPolicy : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    int size = 0;
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    ASSERT_EQ(size, 2) << "run this binary under mpirun -np 2";
    rank_ = world_rank();
    world_ = std::make_unique<MpiReducer>(MPI_COMM_WORLD);
    base_ = shared_dir(std::string("off_") +
                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    cfg_ = small_config(GetParam());
    cfg_.train.episodes = 6;
    cfg_.train.off_policy.replay_size = 40;
    cfg_.train.off_policy.batch_size = 12;  // rank r's replay fills a batch at a different round
    cfg_.train.off_policy.warm_start_steps = 4;
    cfg_.train.checkpoint_every = 100;
  }
  void TearDown() override {
    MPI_Barrier(MPI_COMM_WORLD);
    if (rank_ == 0 && !HasFailure()) fs::remove_all(base_);
  }
  std::uint64_t seed_of(int episode, int rank) const {
    return cavg::derive_seed(cfg_.seed, cavg::SeedStream::kTrainEpisodes,
                             static_cast<std::uint64_t>(episode), static_cast<std::uint64_t>(rank));
  }

  int rank_ = 0;
  std::unique_ptr<MpiReducer> world_;
  std::string base_;
  Config cfg_;
};

}  // namespace

TEST(MpiReducerBytes, GatherAndScatterCarryEachRanksBytes) {
  MpiReducer world(MPI_COMM_WORLD);
  const int r = world.rank();
  const std::string mine(static_cast<std::size_t>(1000 * (r + 1)), static_cast<char>('a' + r));
  const std::vector<std::string> got = world.gather(mine);
  if (r == 0) {
    ASSERT_EQ(got.size(), 2u);
    EXPECT_EQ(got[0], std::string(1000, 'a'));
    EXPECT_EQ(got[1], std::string(2000, 'b'));
  } else {
    EXPECT_TRUE(got.empty());
  }
  std::vector<std::string> parts;
  if (r == 0) parts = {"first", std::string(5, '\0') + "second"};
  const std::string part = world.scatter(parts);
  EXPECT_EQ(part, r == 0 ? std::string("first") : std::string(5, '\0') + "second");
}

TEST(MpiOffPolicyLearner, ANonParticipatingWorkerAppliesTheOthersGradient) {
  MpiReducer world(MPI_COMM_WORLD);
  OffPolicySettings s;
  s.name = "ddpg";
  s.actor = &make_joint_actor;
  s.max_agents = 2;
  s.obs_dim = 3;
  s.hidden = 8;
  s.lr = 1e-2;
  ReplayBuffer rb(16, 2, 3);
  std::mt19937_64 rng(5);
  std::normal_distribution<float> n(0.0f, 1.0f);
  cavg::env::RowMatXf obs(2, 3), next(2, 3);
  Eigen::VectorXf alive = Eigen::VectorXf::Ones(2), u(2);
  for (int i = 0; i < 16; ++i) {
    for (int a = 0; a < 2; ++a) {
      for (int d = 0; d < 3; ++d) obs(a, d) = n(rng), next(a, d) = n(rng);
      u(a) = std::tanh(n(rng));
    }
    rb.add(obs, alive, u, n(rng), next, alive, false);
  }
  ReplayBatch batch;
  std::mt19937_64 srng(9);
  rb.sample(8, srng, batch);  // the same batch on both ranks (same seeds)

  OffPolicyLearner with_group(s, 3), alone(s, 3);
  with_group.set_reducer(&world);
  // Rank 1 has no data: the step is rank 0's gradient alone, applied on both ranks.
  const OffPolicyStats st = with_group.update(batch, world.rank() == 0);
  const OffPolicyStats ref = alone.update(batch);
  EXPECT_EQ(st.grad_steps, 1);
  EXPECT_EQ(st.critic_loss, ref.critic_loss);
  EXPECT_EQ(param_bytes(with_group.actor_params()), param_bytes(alone.actor_params()));
  EXPECT_EQ(param_bytes(with_group.critic_params()), param_bytes(alone.critic_params()));
  EXPECT_EQ(param_bytes(with_group.target_critic_params()),
            param_bytes(alone.target_critic_params()));
  // Nobody has data: no step anywhere.
  const std::string before = param_bytes(with_group.actor_params());
  const OffPolicyStats none = with_group.update(batch, false);
  EXPECT_EQ(none.grad_steps, 0);
  EXPECT_EQ(param_bytes(with_group.actor_params()), before);
  EXPECT_EQ(with_group.actor_adam().step_count(), 1);
}

TEST_P(MpiOffPolicy, RanksStayBitIdenticalWhenTheirEpisodesDifferInLength) {
  // Precondition of the test: some round has one short and one full-length episode.
  int mixed = 0;
  std::int64_t expected_steps = 0;
  for (int e = 0; e < cfg_.train.episodes; ++e) {
    const int l0 = episode_length(seed_of(e, 0)), l1 = episode_length(seed_of(e, 1));
    mixed += l0 != l1;
    expected_steps += l0 + l1;
  }
  ASSERT_GT(mixed, 0) << "choose another cfg.seed";
  const std::string out = base_ + "/run";
  const Outcome o = run(cfg_, out, world_.get());
  EXPECT_TRUE(o.identical);
  ASSERT_EQ(o.params.size(), 4u * 6);
  EXPECT_NE(o.params[0], o.params[4 * 5]);  // the actor learned
  EXPECT_EQ(o.result.updates, 6);
  EXPECT_EQ(o.result.episodes, 12);
  EXPECT_EQ(o.result.env_steps, expected_steps);
  if (rank_ == 0) {
    const auto rows = read_csv(out + "/metrics.csv");
    ASSERT_EQ(rows.size(), 7u);
    std::int64_t steps = 0;
    int grad_steps = 0;
    for (std::size_t i = 1; i < rows.size(); ++i) {
      ASSERT_EQ(rows[i].size(), rows[0].size());
      for (const auto& cell : rows[i]) EXPECT_TRUE(std::isfinite(std::stod(cell))) << cell;
      const int e = static_cast<int>(i) - 1;
      steps += episode_length(seed_of(e, 0)) + episode_length(seed_of(e, 1));
      EXPECT_EQ(rows[i][1], std::to_string(2 * i));
      EXPECT_EQ(rows[i][2], std::to_string(steps));
      grad_steps += std::stoi(rows[i][14]);
    }
    EXPECT_EQ(rows[0][14], "grad_steps");
    EXPECT_GT(grad_steps, 0);
    const auto seeds = read_csv(out + "/seeds.csv");
    ASSERT_EQ(seeds.size(), 13u);
    std::set<std::string> distinct;
    for (std::size_t i = 1; i < seeds.size(); ++i) {
      distinct.insert(seeds[i][3]);
      EXPECT_EQ(seeds[i][3],
                std::to_string(seed_of(std::stoi(seeds[i][2]), std::stoi(seeds[i][1]))));
    }
    EXPECT_EQ(distinct.size(), 12u);
  }
}

TEST_P(MpiOffPolicy, TwoRankRunIsReproducibleAndUsesBothRanksData) {
  const Outcome a = run(cfg_, base_ + "/a", world_.get());
  const Outcome b = run(cfg_, base_ + "/b", world_.get());
  EXPECT_EQ(a.params, b.params);
  const Outcome solo = run(cfg_, base_ + "/solo" + std::to_string(rank_), nullptr);
  EXPECT_NE(solo.params.back(), a.params.back());
  if (rank_ == 0) {
    EXPECT_EQ(metrics_without_timing(base_ + "/a"), metrics_without_timing(base_ + "/b"));
    EXPECT_NE(metrics_without_timing(base_ + "/a"), metrics_without_timing(base_ + "/solo0"));
  }
}

TEST_P(MpiOffPolicy, OneRankGroupEqualsTheSingleProcessRun) {
  MPI_Comm self;
  MPI_Comm_split(MPI_COMM_WORLD, rank_, 0, &self);
  {
    MpiReducer one(self);
    const std::string tag = base_ + "/rank" + std::to_string(rank_);
    const Outcome mpi = run(cfg_, tag + "_mpi1", &one);
    const Outcome plain = run(cfg_, tag + "_plain", nullptr);
    EXPECT_EQ(mpi.params, plain.params);
    EXPECT_EQ(metrics_without_timing(tag + "_mpi1"), metrics_without_timing(tag + "_plain"));
    EXPECT_EQ(read_text(tag + "_mpi1/seeds.csv"), read_text(tag + "_plain/seeds.csv"));
  }
  MPI_Comm_free(&self);
}

TEST_P(MpiOffPolicy, StopOnOneRankThenResumeEqualsUninterrupted) {
  const Outcome full = run(cfg_, base_ + "/full", world_.get());
  int polls = 0;
  auto stop = [&]() { return rank_ == 1 && ++polls > 3; };  // after update 3
  const Outcome first = run(cfg_, base_ + "/split", world_.get(), false, stop);
  EXPECT_TRUE(first.result.stopped);
  EXPECT_EQ(first.result.updates, 3);
  const Outcome rest = run(cfg_, base_ + "/split", world_.get(), true);
  EXPECT_FALSE(rest.result.stopped);
  EXPECT_EQ(rest.result.updates, 6);
  EXPECT_EQ(rest.result.env_steps, full.result.env_steps);
  EXPECT_TRUE(rest.identical);
  ASSERT_EQ(rest.params.size(), 4u * 3);
  // The last update's four networks equal the uninterrupted run's (replays, RNGs and the
  // lockstep counter all carried over on both ranks).
  for (int i = 1; i <= 4; ++i)
    EXPECT_EQ(rest.params[rest.params.size() - i], full.params[full.params.size() - i]);
  if (rank_ == 0) {
    EXPECT_EQ(metrics_without_timing(base_ + "/split"), metrics_without_timing(base_ + "/full"));
    EXPECT_EQ(read_text(base_ + "/split/seeds.csv"), read_text(base_ + "/full/seeds.csv"));
  }
}

TEST_P(MpiOffPolicy, ResumeWithAnotherRankCountIsRefused) {
  // A checkpoint written by each rank alone (1 process) cannot be resumed by the 2-rank group.
  MPI_Comm self;
  MPI_Comm_split(MPI_COMM_WORLD, rank_, 0, &self);
  const std::string dir = base_ + "/single";
  {
    MpiReducer one(self);
    if (rank_ == 0) run(cfg_, dir, nullptr);
  }
  MPI_Comm_free(&self);
  MPI_Barrier(MPI_COMM_WORLD);
  if (rank_ == 0) {
    // Worker 0 validates before any collective; with a 2-rank reducer it must refuse.
    try {
      run(cfg_, dir, world_.get(), true);
      ADD_FAILURE() << "resume with 2 ranks of a 1-process checkpoint was accepted";
    } catch (const cavg::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("written by a run of 1 process(es)"),
                std::string::npos)
          << e.what();
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, MpiOffPolicy,
                         ::testing::Values("ddpg", "maddpg"),
                         [](const auto& info) { return info.param; });
