// Off-policy gradients against finite differences with absent agents: the critic's loss and its
// action gradient, the actor's gradient through the critic, bounded actor outputs and the update's
// statistics.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "cavg/common/error.hpp"
#include "cavg/rl/offpolicy/ddpg.hpp"
#include "cavg/rl/offpolicy/replay.hpp"
#include "learner_helpers.hpp"

namespace cavg::rl {
namespace {

using nn::Mat;
using offtest::make_batch;
using offtest::small_settings;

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
// Gradients

class Gradients : public ::testing::TestWithParam<std::string> {};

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
  if (GetParam() == "maddpg") {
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
                         ::testing::Values("ddpg", "maddpg"),
                         [](const auto& info) {
                           return std::string(info.param == "ddpg" ? "ddpg"
                                                                                 : "maddpg");
                         });

}  // namespace
}  // namespace cavg::rl
