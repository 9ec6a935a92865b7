// The replay ring of the off-policy methods: wrap-around, dead slots stored as zero, seeded
// uniform sampling, serialisation and its shape errors.

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <stdexcept>

#include "cavg/common/error.hpp"
#include "cavg/rl/offpolicy/replay.hpp"

namespace cavg::rl {
namespace {

void add_numbered(ReplayBuffer& rb, int n, const Eigen::VectorXf& alive) {
  const int a = rb.max_agents(), d = rb.obs_dim();
  env::RowMatXf obs(a, d), next(a, d);
  for (int i = 0; i < a; ++i)
    for (int k = 0; k < d; ++k) {
      obs(i, k) = 100.0f * n + 10.0f * i + k;
      next(i, k) = -obs(i, k);
    }
  Eigen::VectorXf u = Eigen::VectorXf::Constant(a, 0.01f * n);
  rb.add(obs, alive, u, static_cast<float>(n), next, alive, n % 2 == 1);
}

TEST(Replay, WrapAroundOverwritesTheOldest) {
  ReplayBuffer rb(3, 2, 2);
  EXPECT_EQ(rb.record_floats(), 2 * 2 * 2 + 3 * 2 + 2);
  const Eigen::VectorXf alive = Eigen::VectorXf::Ones(2);
  for (int n = 0; n < 5; ++n) {
    add_numbered(rb, n, alive);
    EXPECT_EQ(rb.size(), std::min(n + 1, 3));
    EXPECT_EQ(rb.next_index(), (n + 1) % 3);
  }
  EXPECT_EQ(rb.total_added(), 5);
  // Positions hold transitions 3, 4, 2 (0 and 1 were overwritten).
  ReplayBatch b;
  rb.gather({0, 1, 2}, b);
  EXPECT_FLOAT_EQ(b.reward(0, 0), 3.0f);
  EXPECT_FLOAT_EQ(b.reward(1, 0), 4.0f);
  EXPECT_FLOAT_EQ(b.reward(2, 0), 2.0f);
  EXPECT_FLOAT_EQ(b.terminal(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(b.terminal(1, 0), 0.0f);
  // Slot-major flattening: slot 1 feature 0 of transition 4 = 410.
  EXPECT_FLOAT_EQ(b.obs(1, 2), 410.0f);
  EXPECT_FLOAT_EQ(b.next_obs(1, 3), -411.0f);
  EXPECT_FLOAT_EQ(b.actions(1, 1), 0.04f);
  EXPECT_THROW(rb.gather({3}, b), std::out_of_range);
}

TEST(Replay, DeadSlotsAreStoredAsZero) {
  ReplayBuffer rb(4, 3, 2);
  Eigen::VectorXf alive(3);
  alive << 1.0f, 0.0f, 1.0f;
  add_numbered(rb, 7, alive);
  ReplayBatch b;
  rb.gather({0}, b);
  EXPECT_FLOAT_EQ(b.obs(0, 0), 700.0f);
  EXPECT_FLOAT_EQ(b.obs(0, 2), 0.0f);
  EXPECT_FLOAT_EQ(b.obs(0, 3), 0.0f);
  EXPECT_FLOAT_EQ(b.obs(0, 4), 720.0f);
  EXPECT_FLOAT_EQ(b.actions(0, 1), 0.0f);
  EXPECT_FLOAT_EQ(b.actions(0, 2), 0.07f);
  EXPECT_FLOAT_EQ(b.alive(0, 1), 0.0f);
  EXPECT_FLOAT_EQ(b.next_obs(0, 2), 0.0f);
  EXPECT_FLOAT_EQ(b.next_alive(0, 2), 1.0f);
}

TEST(Replay, SamplingIsSeededUniformAndInRange) {
  ReplayBuffer rb(10, 1, 1);
  const Eigen::VectorXf alive = Eigen::VectorXf::Ones(1);
  std::vector<int> idx;
  std::mt19937_64 empty_rng(1);
  EXPECT_THROW(rb.sample_indices(4, empty_rng, idx), std::logic_error);
  for (int n = 0; n < 7; ++n) add_numbered(rb, n, alive);
  std::mt19937_64 r1(42), r2(42), r3(43);
  std::vector<int> a, b, c;
  rb.sample_indices(14000, r1, a);
  rb.sample_indices(14000, r2, b);
  rb.sample_indices(14000, r3, c);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  std::map<int, int> counts;
  for (int i : a) {
    ASSERT_GE(i, 0);
    ASSERT_LT(i, 7);  // only stored positions, never the 3 unused ones
    ++counts[i];
  }
  ASSERT_EQ(counts.size(), 7u);
  for (const auto& [i, n] : counts) EXPECT_NEAR(n, 2000, 200) << "index " << i;
  // sample() = the same indices gathered.
  std::mt19937_64 r4(42);
  ReplayBatch batch;
  rb.sample(5, r4, batch);
  for (int k = 0; k < 5; ++k) EXPECT_FLOAT_EQ(batch.reward(k, 0), static_cast<float>(a[k]));
}

TEST(Replay, SerializeRoundTripAndShapeErrors) {
  ReplayBuffer rb(3, 2, 2);
  Eigen::VectorXf alive(2);
  alive << 1.0f, 0.0f;
  for (int n = 0; n < 4; ++n) add_numbered(rb, n, alive);
  const std::string img = rb.serialize();
  EXPECT_EQ(img.size(), 48u + 3u * rb.record_floats() * 4u);
  ReplayBuffer back(3, 2, 2);
  back.deserialize(img, "ckpt");
  EXPECT_EQ(back.size(), 3);
  EXPECT_EQ(back.next_index(), 1);
  EXPECT_EQ(back.total_added(), 4);
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < rb.record_floats(); ++k) EXPECT_EQ(back.record(i)[k], rb.record(i)[k]);
  }
  ReplayBuffer other(5, 2, 2);
  try {
    other.deserialize(img, "run/checkpoints/latest.ckpt");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("train.replay_size"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("latest.ckpt"), std::string::npos) << e.what();
  }
  EXPECT_EQ(other.size(), 0);
  EXPECT_THROW(back.deserialize(img.substr(0, img.size() - 3), "ckpt"), InputError);
  EXPECT_THROW(back.deserialize("garbage", "ckpt"), InputError);
  EXPECT_EQ(back.size(), 3);  // unchanged after failures
}

}  // namespace
}  // namespace cavg::rl
