// The PPO loss on hand-made ratios, and finite-difference checks of the full PPO loss with respect
// to every parameter of each policy on minibatches with absent agents and varying neighbour counts.
//
// Finite differences: central differences in float with step eps = 1e-3, loss accumulated in
// double; an analytic entry a passes against the numeric n when |a - n| <= 2e-3 + 3e-2 max(|a|,|n|)
// (float rounding of the loss, ~1e-6, over 2 eps gives ~5e-4 of noise). Ratios are kept at least
// 0.04 away from the clip boundaries so that no step crosses a kink of the surrogate.

#include "cavg/rl/onpolicy/ppo.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cavg/common/error.hpp"
#include "small_config.hpp"
#include "rl/onpolicy/runner.hpp"

namespace cavg::rl {
namespace {

using Eigen::VectorXf;

TEST(PpoLoss, ClippingOnHandMadeRatios) {
  // ratios: 1.5 (A>0: clipped, no gradient), 1.5 (A<0: unclipped min), 0.5 (A>0: unclipped),
  // 0.5 (A<0: clipped, no gradient), 1.1 (inside), and one masked sample.
  VectorXf lp(6), old(6), adv(6), v(6), ret(6), ent(6), mask(6);
  const float r[6] = {1.5f, 1.5f, 0.5f, 0.5f, 1.1f, 3.0f};
  for (int i = 0; i < 6; ++i) {
    old(i) = -1.0f;
    lp(i) = old(i) + std::log(r[i]);
  }
  adv << 2.0f, -1.0f, 1.0f, -3.0f, 0.5f, 10.0f;
  v << 1, 2, 3, 4, 5, 100;
  ret << 2, 2, 1, 4, 6, -100;
  ent << 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 50.0f;
  mask << 1, 1, 1, 1, 1, 0;
  PpoSettings s;
  s.clip = 0.2;
  s.vf_coef = 0.5;
  s.ent_coef = 0.01;
  PpoLossGrads g;
  const PpoLoss l = ppo_loss({lp, old, adv, v, ret, ent, mask}, s, g);
  const VectorXf &dlp = g.d_log_prob, &dv = g.d_value, &dent = g.d_entropy;
  // surrogate terms: min(1.5*2, 1.2*2) = 2.4; min(-1.5, -1.2) = -1.5; min(0.5, 0.8) = 0.5;
  // min(-1.5, -2.4) = -2.4; min(0.55, 0.55) = 0.55 -> policy_loss = -(2.4-1.5+0.5-2.4+0.55)/5
  EXPECT_NEAR(l.policy_loss, -(2.4 - 1.5 + 0.5 - 2.4 + 0.55) / 5, 1e-6);
  EXPECT_NEAR(l.value_loss, 0.5 * (1 + 0 + 4 + 0 + 1) / 5, 1e-6);
  EXPECT_NEAR(l.entropy, 1.0, 1e-6);
  EXPECT_NEAR(l.loss, l.policy_loss + 0.5 * l.value_loss - 0.01 * 1.0, 1e-6);
  EXPECT_NEAR(l.clip_frac, 4.0 / 5, 1e-9);
  double kl = 0;
  for (int i = 0; i < 5; ++i) kl += (r[i] - 1) - std::log(r[i]);
  EXPECT_NEAR(l.approx_kl, kl / 5, 1e-6);
  EXPECT_EQ(dlp(0), 0.0f);                   // ratio > 1+eps with A > 0
  EXPECT_EQ(dlp(3), 0.0f);                   // ratio < 1-eps with A < 0
  EXPECT_NEAR(dlp(1), 1.5 * 1.0 / 5, 1e-6);  // -ratio * A / n
  EXPECT_NEAR(dlp(2), -0.5 * 1.0 / 5, 1e-6);
  EXPECT_NEAR(dlp(4), -1.1 * 0.5 / 5, 1e-6);
  EXPECT_EQ(dlp(5), 0.0f);  // masked
  EXPECT_EQ(dv(5), 0.0f);
  EXPECT_EQ(dent(5), 0.0f);
  EXPECT_NEAR(dv(0), 0.5 * (1 - 2) / 5, 1e-6);
  EXPECT_NEAR(dent(0), -0.01 / 5, 1e-9);
  // The same gradients by finite differences of the loss in log_prob (no sample near a kink).
  for (int i = 0; i < 5; ++i) {
    VectorXf p = lp, m = lp;
    PpoLossGrads unused;
    p(i) += 1e-3f;
    m(i) -= 1e-3f;
    const double fd = (ppo_loss({p, old, adv, v, ret, ent, mask}, s, unused).loss -
                       ppo_loss({m, old, adv, v, ret, ent, mask}, s, unused).loss) /
                      2e-3;
    EXPECT_NEAR(fd, dlp(i), 2e-4) << i;
  }
}

/// Full PPO loss of `policy` on `batch` (old log-probs shifted so ratios straddle the clip range).
struct LossSetup {
  VectorXf old_lp, adv, ret, mask;
  PpoSettings s;
};

double full_loss(ActorCritic& policy, const FrameBatch& b, const LossSetup& ls, bool backward) {
  EvalOutput ev;
  policy.evaluate(b, ev);
  PpoLossGrads g;
  const PpoLoss l =
      ppo_loss({ev.log_prob, ls.old_lp, ls.adv, ev.value, ls.ret, ev.entropy, ls.mask}, ls.s, g);
  if (backward) {
    policy.params().zero_grad();
    policy.backward(b, g.d_log_prob, g.d_value, g.d_entropy);
  }
  return l.loss;
}

// The rest of `ls` for n units: old log-probs shifted from `log_prob` so that the ratios straddle
// the clip range, seeded random advantages and returns, and the loss coefficients.
void fill_loss_setup(const VectorXf& log_prob, int n, LossSetup& ls) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> u(-1, 1);
  const float shifts[5] = {-0.5f, -0.1f, 0.05f, 0.12f, 0.4f};  // ratios 0.61 .. 1.49
  ls.old_lp.resize(n);
  ls.adv.resize(n);
  ls.ret.resize(n);
  for (int i = 0; i < n; ++i) {
    ls.old_lp(i) = log_prob(i) - shifts[i % 5];
    ls.adv(i) = u(rng);
    ls.ret(i) = u(rng);
  }
  ls.s.clip = 0.2;
  ls.s.vf_coef = 0.5;
  ls.s.ent_coef = 0.05;
}

// The analytic gradient of the full loss against central differences at about 6 entries of every
// parameter; more than 20 entries are checked and a third of them must be non-zero.
void expect_gradient_matches_finite_differences(ActorCritic& policy, const FrameBatch& b,
                                                const LossSetup& ls) {
  full_loss(policy, b, ls, true);
  nn::ParamStore& store = policy.params();
  int checked = 0, nonzero = 0;
  for (std::size_t p = 0; p < store.size(); ++p) {
    nn::Param& prm = store.at(p);
    const Eigen::Index total = prm.value.size();
    const Eigen::Index step = std::max<Eigen::Index>(1, total / 6);
    for (Eigen::Index e = 0; e < total; e += step) {
      float& x = prm.value.data()[e];
      const float x0 = x;
      x = x0 + 1e-3f;
      const double lp = full_loss(policy, b, ls, false);
      x = x0 - 1e-3f;
      const double lm = full_loss(policy, b, ls, false);
      x = x0;
      const double fd = (lp - lm) / 2e-3;
      const double an = prm.grad.data()[e];
      EXPECT_NEAR(an, fd, 2e-3 + 3e-2 * std::max(std::abs(an), std::abs(fd)))
          << prm.name << "[" << e << "]";
      ++checked;
      if (std::abs(an) > 1e-4) ++nonzero;
    }
  }
  EXPECT_GT(checked, 20);
  EXPECT_GT(nonzero, checked / 3);  // the check is not vacuous
}

class PpoGradient : public ::testing::TestWithParam<std::string> {};

TEST_P(PpoGradient, FullLossMatchesFiniteDifferences) {
  test::FakeEnvSettings es;
  es.max_agents = 5;  // slot 4 behaves like slot 0 (always present), churn on slots 1-3
  es.max_neighbors = 3;
  es.horizon = 6;
  test::FakeEnv env(es);
  Config cfg = test::small_config(GetParam());
  OnPolicyRunner runner(cfg, env);
  runner.collect(0, 1);
  const RolloutBuffer& buf = runner.buffer();
  // Frames with different agent sets: step 0 (slots 0,1,4), 2 (0-4 partly), 4 and 5 (1 gone).
  const std::vector<int> ids = {4, 0, 2, 5};
  FrameBatch b;
  buf.gather(ids, b);
  ActorCritic& policy = runner.policy();
  const int units = policy.units_per_frame();
  LossSetup ls;
  buf.gather_units(buf.mask(), ids, ls.mask);
  ASSERT_LT(b.alive.sum(), b.alive.size() - 0.5f) << "the batch must contain absent agents";
  if (units > 1) {
    ASSERT_LT(ls.mask.sum(), ls.mask.size() - 0.5f);
  }
  EvalOutput ev;
  policy.evaluate(b, ev);
  fill_loss_setup(ev.log_prob, static_cast<int>(ids.size()) * units, ls);

  expect_gradient_matches_finite_differences(policy, b, ls);

  // Absent agents' rows (observations, neighbour data, actions) do not influence the loss; the
  // centralised policy ignores dead slots' actions (its input is central_obs).
  const double l0 = full_loss(policy, b, ls, false);
  FrameBatch b2 = b;
  int changed = 0;
  for (int r = 0; r < b2.obs.rows(); ++r) {
    if (b2.alive(r, 0) < 0.5f) {
      b2.obs.row(r).setConstant(3.0f);
      b2.actions(r, 0) = 0.7f;
      ++changed;
    }
  }
  ASSERT_GT(changed, 0);
  EXPECT_EQ(full_loss(policy, b2, ls, false), l0);
  // ... while an alive agent's action does.
  for (int r = 0; r < b2.obs.rows(); ++r) {
    if (b2.alive(r, 0) > 0.5f) {
      b2.actions(r, 0) += 0.3f;
      break;
    }
  }
  EXPECT_NE(full_loss(policy, b2, ls, false), l0);
}

INSTANTIATE_TEST_SUITE_P(Policies, PpoGradient,
                         ::testing::Values("marl_cavg", "mappo",
                                           "ppo"),
                         [](const auto& info) { return info.param; });

TEST(Policy, CentralisedLogProbIgnoresDeadSlots) {
  test::FakeEnvSettings es;
  test::FakeEnv env(es);
  Config cfg = test::small_config("ppo");
  auto policy = make_policy(cfg, env.dims(), 3);
  env::EnvOutput out = env.reset(9);  // slots 0 and 1 alive, 2 and 3 not
  ASSERT_EQ(out.alive(2), 0.0f);
  ActOutput a;
  std::mt19937_64 rng(1);
  policy->act(out, &rng, a);
  ASSERT_EQ(a.log_prob.size(), 1);
  ASSERT_EQ(a.actions.size(), 4);
  // log-prob by hand over the alive slots: mean from the deterministic act.
  ActOutput m;
  policy->act(out, nullptr, m);
  const float ls = policy->log_std_mean();  // every entry equals init_log_std before training
  EXPECT_FLOAT_EQ(ls, -0.5f);
  double lp = 0;
  for (int s = 0; s < 2; ++s) {
    const double z = (a.actions(s) - m.actions(s)) / std::exp(ls);
    lp += -0.5 * z * z - ls - 0.5 * std::log(2 * M_PI);
  }
  EXPECT_NEAR(a.log_prob(0), lp, 1e-4);
}

// Evaluation acts without the critic: the same actions and log-probabilities, bit for bit, and
// no values.
TEST(Policy, ActingWithoutTheCriticKeepsTheActions) {
  for (const std::string m : {"marl_cavg", "mappo", "ppo"}) {
    SCOPED_TRACE(m);
    test::FakeEnv env(test::FakeEnvSettings{});
    auto policy = make_policy(test::small_config(m), env.dims(), 3);
    const env::EnvOutput out = env.reset(9);
    for (bool sample : {false, true}) {
      std::mt19937_64 r1(4), r2(4);
      ActOutput with, without;
      policy->noise().reset();
      policy->act(out, sample ? &r1 : nullptr, with, true);
      policy->noise().reset();
      policy->act(out, sample ? &r2 : nullptr, without, false);
      EXPECT_EQ(with.actions, without.actions);
      EXPECT_EQ(with.log_prob, without.log_prob);
      EXPECT_EQ(with.value.size(), policy->units_per_frame());
      EXPECT_EQ(without.value.size(), 0);
    }
  }
}

TEST(Policy, UnsupportedMethodsAreConfigErrors) {
  test::FakeEnv env(test::FakeEnvSettings{});
  for (const std::string m : {"idm", "ddpg", "maddpg"}) {
    Config cfg = test::small_config(m);
    try {
      make_policy(cfg, env.dims(), 1);
      FAIL() << "no error for " << m;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), "method.name");
      EXPECT_NE(std::string(e.what()).find(m), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("rl_test.yaml"), std::string::npos);
    }
  }
}

}  // namespace
}  // namespace cavg::rl
