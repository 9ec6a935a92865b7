// The off-policy learner's data-parallel hook under `mpirun -np 2`: each rank steps on its own
// replay batches; with the reducer the four networks stay bit-identical across the ranks, the
// steps are not the single-rank ones, and a 1-rank group equals the reducer-less learner.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "cavg/rl/offpolicy/ddpg.hpp"
#include "cavg/rl/parallel/mpi_reducer.hpp"
#include "mpi_test_util.hpp"

using namespace cavg::rl;

namespace {

OffPolicySettings small_settings() {
  OffPolicySettings s;
  s.name = "maddpg";
  s.actor = &make_shared_actor;
  s.max_agents = 3;
  s.obs_dim = 4;
  s.hidden = 16;
  s.lr = 1e-2;
  return s;
}

// A replay of 64 random transitions drawn from `seed` (the middle slot is dead in half of them).
ReplayBuffer random_replay(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  ReplayBuffer rb(64, 3, 4);
  cavg::env::RowMatXf obs(3, 4), next(3, 4);
  Eigen::VectorXf alive(3), next_alive(3), u(3);
  for (int i = 0; i < 64; ++i) {
    for (int a = 0; a < 3; ++a) {
      for (int d = 0; d < 4; ++d) {
        obs(a, d) = n(rng);
        next(a, d) = n(rng);
      }
      u(a) = std::tanh(n(rng));
      alive(a) = (a == 1 && i % 2 == 0) ? 0.0f : 1.0f;
      next_alive(a) = alive(a);
    }
    rb.add(obs, alive, u, n(rng), next, next_alive, i % 17 == 16);
  }
  return rb;
}

std::string all_bytes(OffPolicyLearner& l) {
  return cavg_test::param_bytes(l.actor_params()) + cavg_test::param_bytes(l.critic_params()) +
         cavg_test::param_bytes(l.target_actor_params()) + cavg_test::param_bytes(l.target_critic_params());
}

// Five gradient steps on batches of 16 from this rank's replay; returns the parameters' bytes.
std::string train_steps(OffPolicyLearner& l, int rank) {
  ReplayBuffer rb = random_replay(100 + rank);
  std::mt19937_64 sample_rng(7 + rank);
  ReplayBatch batch;
  for (int k = 0; k < 5; ++k) {
    rb.sample(16, sample_rng, batch);
    const OffPolicyStats s = l.update(batch);
    EXPECT_TRUE(std::isfinite(s.critic_loss) && std::isfinite(s.actor_loss));
  }
  return all_bytes(l);
}

int rank_of(MPI_Comm c) {
  int r = 0;
  MPI_Comm_rank(c, &r);
  return r;
}

}  // namespace

TEST(MpiOffPolicy, AveragedStepsKeepTheRanksBitIdentical) {
  MpiReducer world(MPI_COMM_WORLD);
  ASSERT_EQ(world.size(), 2);
  OffPolicyLearner parallel(small_settings(), 42);
  const std::string initial = all_bytes(parallel);
  parallel.set_reducer(&world);
  const std::string mine = train_steps(parallel, world.rank());
  EXPECT_NE(mine, initial);
  for (const std::string& other : world.all_gather(mine)) EXPECT_EQ(other, mine);
  OffPolicyLearner solo(small_settings(), 42);  // this rank's data only
  EXPECT_NE(train_steps(solo, world.rank()), mine);
}

TEST(MpiOffPolicy, OneRankGroupEqualsTheSingleProcessLearner) {
  MPI_Comm self;
  MPI_Comm_split(MPI_COMM_WORLD, rank_of(MPI_COMM_WORLD), 0, &self);
  {
    MpiReducer one(self);
    OffPolicyLearner with(small_settings(), 5), without(small_settings(), 5);
    with.set_reducer(&one);
    EXPECT_EQ(train_steps(with, 0), train_steps(without, 0));
  }
  MPI_Comm_free(&self);
}
