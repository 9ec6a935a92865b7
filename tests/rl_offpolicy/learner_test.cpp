// Off-policy building blocks: Polyak target update on hand-made values, the replay ring
// (wrap-around, masking, seeded sampling, serialisation), critic and actor gradients against
// finite differences with absent agents, and the checkpoint bundle round trip.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <random>
#include <unistd.h>

#include "cavg/common/error.hpp"
#include "cavg/rl/ddpg.hpp"
#include "cavg/rl/replay.hpp"

namespace cavg::rl {
namespace {

namespace fs = std::filesystem;
using nn::Mat;

OffPolicySettings small_settings(OffPolicyKind kind) {
  OffPolicySettings s;
  s.kind = kind;
  s.max_agents = 3;
  s.obs_dim = 2;
  s.hidden = 8;
  s.action_min = -2.0f;
  s.action_max = 1.0f;
  s.gamma = 0.9;
  s.tau = 0.25;
  s.lr = 1e-2;
  s.max_grad_norm = 0.0;
  return s;
}

/// A batch of B transitions with random features; slot 1 is dead in rows 1 and 3, slot 2 dead
/// in row 2 and at the next step of rows 0 and 3, row 3 terminal. Dead entries are zero, as the
/// replay stores them, except the dead actions, which hold garbage the networks must ignore.
ReplayBatch make_batch(int b, int a, int d, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto rnd = [&](Mat& m, int rows, int cols) {
    m.resize(rows, cols);
    for (int i = 0; i < m.size(); ++i) m.data()[i] = 2.0f * nn::uniform01(rng) - 1.0f;
  };
  ReplayBatch batch;
  batch.max_agents = a;
  batch.obs_dim = d;
  rnd(batch.obs, b, a * d);
  rnd(batch.next_obs, b, a * d);
  rnd(batch.actions, b, a);
  rnd(batch.reward, b, 1);
  batch.alive.setOnes(b, a);
  batch.next_alive.setOnes(b, a);
  batch.terminal.setZero(b, 1);
  auto kill = [&](Mat& alive, Mat& obs, int row, int slot) {
    alive(row, slot) = 0.0f;
    obs.block(row, slot * d, 1, d).setZero();
  };
  kill(batch.alive, batch.obs, 1, 1);
  kill(batch.alive, batch.obs, 3, 1);
  kill(batch.alive, batch.obs, 2, 2);
  kill(batch.next_alive, batch.next_obs, 0, 2);
  kill(batch.next_alive, batch.next_obs, 3, 2);
  batch.terminal(3, 0) = 1.0f;
  return batch;
}

/// Central finite difference of f() w.r.t. every entry of every parameter of `store`, against
/// the analytic gradients `grads` (copied before). Returns the largest violation of
/// |fd - g| <= abs_tol + rel_tol * max(|fd|, |g|) (<= 0 when all pass) and counts non-zero grads.
/// An entry that fails but whose one-sided differences disagree while the analytic value matches
/// one of them sits on a ReLU kink within eps of the current point; such entries are skipped and
/// counted in *kinks.
template <typename F>
double check_fd(nn::ParamStore& store, const std::vector<Mat>& grads, F f, double eps,
                double abs_tol, double rel_tol, int* nonzero, int* kinks) {
  double worst = -1.0;
  *nonzero = 0;
  *kinks = 0;
  const double l0 = f();
  for (std::size_t p = 0; p < store.size(); ++p) {
    Mat& v = store.at(p).value;
    for (int i = 0; i < v.size(); ++i) {
      const float v0 = v.data()[i];
      v.data()[i] = v0 + static_cast<float>(eps);
      const double lp = f();
      v.data()[i] = v0 - static_cast<float>(eps);
      const double lm = f();
      v.data()[i] = v0;
      const double fd = (lp - lm) / (2 * eps);
      const double g = grads[p].data()[i];
      if (std::abs(g) > 1e-6) ++*nonzero;
      const double tol = abs_tol + rel_tol * std::max(std::abs(fd), std::abs(g));
      double excess = std::abs(fd - g) - tol;
      if (excess > 0) {
        // A ReLU kink within eps: the analytic value is the derivative on one side of it.
        const double right = (lp - l0) / eps, left = (l0 - lm) / eps;
        if (std::abs(right - left) > tol &&
            std::min(std::abs(g - right), std::abs(g - left)) <= tol) {
          ++*kinks;
          continue;
        }
      }
      if (excess > 0) {
        ADD_FAILURE() << store.at(p).name << "[" << i << "]: finite difference " << fd
                      << " vs analytic " << g;
      }
      worst = std::max(worst, excess);
    }
  }
  return worst;
}

/// Adds U(-0.1, 0.1) to every value, so that zero-initialised biases do not put ReLU units
/// exactly on their kink (where a finite difference is one-sided).
void jitter(nn::ParamStore& store, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (std::size_t p = 0; p < store.size(); ++p) {
    Mat& v = store.at(p).value;
    for (int i = 0; i < v.size(); ++i) v.data()[i] += 0.2f * nn::uniform01(rng) - 0.1f;
  }
}

std::vector<Mat> grads_of(const nn::ParamStore& store) {
  std::vector<Mat> g;
  for (std::size_t p = 0; p < store.size(); ++p) g.push_back(store.at(p).grad);
  return g;
}

// ----------------------------------------------------------------------------------------------
// Polyak

TEST(Polyak, LerpOnHandMadeValues) {
  nn::ParamStore online, target;
  online.add("w", 1, 3).value << 1.0f, 2.0f, -4.0f;
  target.add("w", 1, 3).value << 0.0f, 2.0f, 4.0f;
  target.lerp_values_from(online, 0.25f);
  // 0.75 * target + 0.25 * online
  EXPECT_FLOAT_EQ(target.get("w").value(0, 0), 0.25f);
  EXPECT_FLOAT_EQ(target.get("w").value(0, 1), 2.0f);
  EXPECT_FLOAT_EQ(target.get("w").value(0, 2), 2.0f);
  target.lerp_values_from(online, 0.25f);
  EXPECT_FLOAT_EQ(target.get("w").value(0, 0), 0.4375f);
  EXPECT_FLOAT_EQ(target.get("w").value(0, 2), 0.5f);
}

TEST(Polyak, LearnerTargetsStartEqualAndFollowWithTau) {
  OffPolicyLearner l(small_settings(OffPolicyKind::kMaddpg), 5);
  for (nn::ParamStore* pair : {&l.actor_params(), &l.critic_params()}) {
    nn::ParamStore& targ = pair == &l.actor_params() ? l.target_actor_params() : l.target_critic_params();
    ASSERT_EQ(pair->size(), targ.size());
    for (std::size_t i = 0; i < pair->size(); ++i) {
      EXPECT_TRUE(pair->at(i).value == targ.at(i).value) << pair->at(i).name;
    }
  }
  // Hand-made values: online all 1, target all -3, tau 0.25 -> -2, then -1.25.
  for (std::size_t i = 0; i < l.actor_params().size(); ++i) {
    l.actor_params().at(i).value.setConstant(1.0f);
    l.target_actor_params().at(i).value.setConstant(-3.0f);
  }
  for (std::size_t i = 0; i < l.critic_params().size(); ++i) {
    l.critic_params().at(i).value.setConstant(2.0f);
    l.target_critic_params().at(i).value.setConstant(0.0f);
  }
  l.soft_update_targets();
  EXPECT_FLOAT_EQ(l.target_actor_params().at(0).value(0, 0), -2.0f);
  EXPECT_FLOAT_EQ(l.target_critic_params().at(0).value(0, 0), 0.5f);
  l.soft_update_targets();
  for (std::size_t i = 0; i < l.target_actor_params().size(); ++i) {
    EXPECT_TRUE((l.target_actor_params().at(i).value.array() == -1.25f).all());
  }
  for (std::size_t i = 0; i < l.target_critic_params().size(); ++i) {
    EXPECT_TRUE((l.target_critic_params().at(i).value.array() == 0.875f).all());
  }
  // The online networks are not touched by the target update.
  EXPECT_TRUE((l.actor_params().at(0).value.array() == 1.0f).all());
}

TEST(Polyak, UpdateMovesTargetsByTauTowardsTheSteppedOnline) {
  OffPolicySettings s = small_settings(OffPolicyKind::kDdpg);
  OffPolicyLearner l(s, 9);
  const ReplayBatch batch = make_batch(5, s.max_agents, s.obs_dim, 3);
  const Mat targ_before = l.target_critic_params().at(0).value;
  l.update(batch);
  const Mat& online_after = l.critic_params().at(0).value;
  const Mat expect = 0.75f * targ_before + 0.25f * online_after;
  EXPECT_LT((l.target_critic_params().at(0).value - expect).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_GT((online_after - targ_before).cwiseAbs().maxCoeff(), 0.0f);  // the critic stepped
}

// ----------------------------------------------------------------------------------------------
// Replay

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

// ----------------------------------------------------------------------------------------------
// Gradients

class Gradients : public ::testing::TestWithParam<OffPolicyKind> {};

TEST_P(Gradients, CriticLossMatchesFiniteDifferencesWithMasks) {
  const OffPolicySettings s = small_settings(GetParam());
  OffPolicyLearner l(s, 21);
  jitter(l.critic_params(), 1);
  // Make the target networks differ from the online ones so the target term is non-trivial.
  for (std::size_t i = 0; i < l.target_critic_params().size(); ++i) {
    l.target_critic_params().at(i).value.array() += 0.05f;
  }
  ReplayBatch batch = make_batch(6, s.max_agents, s.obs_dim, 17);
  l.critic_loss_grad(batch, nullptr);
  const std::vector<Mat> g = grads_of(l.critic_params());
  int nonzero = 0, kinks = 0;
  const double worst = check_fd(
      l.critic_params(), g, [&] { return l.critic_loss_grad(batch, nullptr); }, 2e-3, 2e-3,
      2e-2, &nonzero, &kinks);
  EXPECT_LE(worst, 0.0);
  EXPECT_GT(nonzero, 20);
  // One unit near its kink affects every parameter upstream of it; a quarter bounds that.
  EXPECT_LE(kinks, nonzero / 4);
  // The garbage actions of dead slots do not matter.
  const double base = l.critic_loss_grad(batch, nullptr);
  batch.actions(1, 1) += 0.7f;
  batch.actions(2, 2) -= 0.9f;
  EXPECT_DOUBLE_EQ(l.critic_loss_grad(batch, nullptr), base);
  // A terminal row has target r: changing its next state changes nothing either.
  batch.next_obs.row(3).array() += 0.5f;
  EXPECT_DOUBLE_EQ(l.critic_loss_grad(batch, nullptr), base);
  batch.next_obs.row(0).array() += 0.5f;
  EXPECT_NE(l.critic_loss_grad(batch, nullptr), base);
}

TEST_P(Gradients, CriticActionGradientMatchesFiniteDifferencesAndIsMasked) {
  const OffPolicySettings s = small_settings(GetParam());
  OffPolicyLearner l(s, 23);
  jitter(l.critic_params(), 4);
  ReplayBatch batch = make_batch(4, s.max_agents, s.obs_dim, 19);
  CentralCritic& c = l.critic();
  c.forward(batch.obs, batch.alive, batch.actions);
  const Mat du = c.backward(Mat::Ones(4, 1), true);
  ASSERT_EQ(du.rows(), 4);
  ASSERT_EQ(du.cols(), s.max_agents);
  const double eps = 1e-3;
  for (int r = 0; r < 4; ++r) {
    for (int i = 0; i < s.max_agents; ++i) {
      Mat up = batch.actions, dn = batch.actions;
      up(r, i) += eps;
      dn(r, i) -= eps;
      const double qp = c.forward(batch.obs, batch.alive, up)(r, 0);
      const double qm = c.forward(batch.obs, batch.alive, dn)(r, 0);
      const double fd = (qp - qm) / (2 * eps);
      if (batch.alive(r, i) < 0.5f) {
        EXPECT_EQ(du(r, i), 0.0f);
        EXPECT_EQ(fd, 0.0);
      } else {
        EXPECT_NEAR(du(r, i), fd, 2e-3 + 2e-2 * std::abs(fd)) << r << "," << i;
      }
    }
  }
}

// The actor step backpropagates through the critic for dL/du only: that gradient equals the one
// of the full backward, and the critic's parameter gradients are left as they were.
TEST_P(Gradients, ActionGradientWithoutCriticParameterGradients) {
  const OffPolicySettings s = small_settings(GetParam());
  OffPolicyLearner l(s, 31);
  jitter(l.critic_params(), 5);
  ReplayBatch batch = make_batch(5, s.max_agents, s.obs_dim, 37);
  CentralCritic& c = l.critic();
  l.critic_params().zero_grad();
  c.forward(batch.obs, batch.alive, batch.actions);
  const Mat du_full = c.backward(Mat::Ones(5, 1), true);
  const std::vector<Mat> g = grads_of(l.critic_params());
  c.forward(batch.obs, batch.alive, batch.actions);
  const Mat du_only = c.backward(Mat::Ones(5, 1), true, /*param_grads=*/false);
  EXPECT_LE((du_only - du_full).cwiseAbs().maxCoeff(), 1e-6f);
  for (std::size_t p = 0; p < g.size(); ++p) {
    EXPECT_TRUE(l.critic_params().at(p).grad.isApprox(g[p], 0.0f)) << l.critic_params().at(p).name;
  }
  const std::vector<Mat> before = grads_of(l.critic_params());
  l.actor_loss_grad(batch);
  for (std::size_t p = 0; p < before.size(); ++p) {
    EXPECT_TRUE(l.critic_params().at(p).grad.isApprox(before[p], 0.0f));
  }
}

TEST_P(Gradients, ActorGradientThroughTheCriticMatchesFiniteDifferences) {
  const OffPolicySettings s = small_settings(GetParam());
  OffPolicyLearner l(s, 29);
  jitter(l.critic_params(), 2);
  jitter(l.actor_params(), 3);
  // A larger actor output layer so the tanh is not nearly linear around 0.
  nn::ParamStore& ap = l.actor_params();
  for (std::size_t i = 0; i < ap.size(); ++i) {
    if (ap.at(i).name.find(".out.") != std::string::npos) ap.at(i).value *= 10.0f;
  }
  const ReplayBatch batch = make_batch(6, s.max_agents, s.obs_dim, 31);
  l.actor_loss_grad(batch);
  const std::vector<Mat> g = grads_of(ap);
  int nonzero = 0, kinks = 0;
  const double worst =
      check_fd(ap, g, [&] { return l.actor_loss_grad(batch); }, 2e-3, 2e-3, 2e-2, &nonzero, &kinks);
  EXPECT_LE(worst, 0.0);
  EXPECT_GT(nonzero, 20);
  // One unit near its kink affects every parameter upstream of it; a quarter bounds that.
  EXPECT_LE(kinks, nonzero / 4);
}

TEST_P(Gradients, ActorOutputsAreBoundedAndZeroOnDeadSlots) {
  const OffPolicySettings s = small_settings(GetParam());
  OffPolicyLearner l(s, 37);
  const ReplayBatch batch = make_batch(6, s.max_agents, s.obs_dim, 41);
  const Mat u = l.actor().forward(batch.obs, batch.alive);
  ASSERT_EQ(u.rows(), 6);
  ASSERT_EQ(u.cols(), s.max_agents);
  for (int r = 0; r < 6; ++r) {
    for (int i = 0; i < s.max_agents; ++i) {
      if (batch.alive(r, i) < 0.5f) {
        EXPECT_EQ(u(r, i), 0.0f);
      } else {
        EXPECT_LT(std::abs(u(r, i)), 1.0f);
      }
    }
  }
  if (GetParam() == OffPolicyKind::kMaddpg) {
    // Shared actor: two slots with the same local observation get the same action.
    ReplayBatch same = batch;
    same.obs.block(0, 0, 1, s.obs_dim) = same.obs.block(0, 2 * s.obs_dim, 1, s.obs_dim);
    const Mat us = l.actor().forward(same.obs, same.alive);
    EXPECT_FLOAT_EQ(us(0, 0), us(0, 2));
  }
}

TEST_P(Gradients, UpdateReportsFiniteStatsAndRejectsNonFiniteRewards) {
  const OffPolicySettings s = small_settings(GetParam());
  OffPolicyLearner l(s, 43);
  ReplayBatch batch = make_batch(6, s.max_agents, s.obs_dim, 47);
  const OffPolicyStats st = l.update(batch);
  EXPECT_TRUE(std::isfinite(st.critic_loss));
  EXPECT_TRUE(std::isfinite(st.actor_loss));
  EXPECT_GT(st.critic_grad_norm, 0.0);
  EXPECT_GT(st.actor_grad_norm, 0.0);
  EXPECT_EQ(st.grad_steps, 1);
  EXPECT_EQ(l.actor_adam().step_count(), 1);
  EXPECT_EQ(l.critic_adam().step_count(), 1);
  const Mat before = l.critic_params().at(0).value;
  batch.reward(2, 0) = std::numeric_limits<float>::infinity();
  EXPECT_THROW(l.update(batch), RuntimeError);
  EXPECT_TRUE(l.critic_params().at(0).value == before);  // the failing step changed nothing
}

INSTANTIATE_TEST_SUITE_P(Kinds, Gradients,
                         ::testing::Values(OffPolicyKind::kDdpg, OffPolicyKind::kMaddpg),
                         [](const auto& info) {
                           return std::string(info.param == OffPolicyKind::kDdpg ? "ddpg"
                                                                                 : "maddpg");
                         });

// ----------------------------------------------------------------------------------------------
// Checkpoint bundle

TEST(Bundle, SaveLoadRestoresEveryNetworkAndBothOptimisers) {
  const OffPolicySettings s = small_settings(OffPolicyKind::kMaddpg);
  const std::string dir =
      (fs::temp_directory_path() / ("cavg_offp_bundle_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string file = dir + "/x.ckpt";
  OffPolicyLearner a(s, 1);
  const ReplayBatch batch = make_batch(6, s.max_agents, s.obs_dim, 5);
  for (int k = 0; k < 3; ++k) a.update(batch);
  a.save(file, std::string("blob\0with nul", 13));
  OffPolicyLearner b(s, 2);
  EXPECT_EQ(b.load(file), std::string("blob\0with nul", 13));
  auto same = [](nn::ParamStore& x, nn::ParamStore& y) {
    for (std::size_t i = 0; i < x.size(); ++i)
      if (!(x.at(i).value == y.at(i).value)) return false;
    return true;
  };
  EXPECT_TRUE(same(a.actor_params(), b.actor_params()));
  EXPECT_TRUE(same(a.critic_params(), b.critic_params()));
  EXPECT_TRUE(same(a.target_actor_params(), b.target_actor_params()));
  EXPECT_TRUE(same(a.target_critic_params(), b.target_critic_params()));
  EXPECT_EQ(b.actor_adam().step_count(), 3);
  EXPECT_EQ(b.critic_adam().step_count(), 3);
  // The next step is identical too (moments restored).
  a.update(batch);
  b.update(batch);
  EXPECT_TRUE(same(a.actor_params(), b.actor_params()));
  EXPECT_TRUE(same(a.critic_params(), b.critic_params()));
  // Another architecture is refused.
  OffPolicySettings s2 = s;
  s2.kind = OffPolicyKind::kDdpg;
  OffPolicyLearner c(s2, 1);
  try {
    c.load(file);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("architecture"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cavg::rl
