// GAE against hand-computed values, the n-step-return definition of the lambda-return and the
// standard delta recursion; the rollout buffer's masks, bootstrapping and slot-to-row conversion.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cavg/rl/onpolicy/rollout.hpp"
#include "small_config.hpp"
#include "rl/onpolicy/runner.hpp"

namespace cavg::rl {
namespace {

using Eigen::VectorXf;

RowMatXf col(std::initializer_list<float> v) {
  RowMatXf m(static_cast<Eigen::Index>(v.size()), 1);
  int i = 0;
  for (float x : v) m(i++, 0) = x;
  return m;
}

TEST(Gae, HandComputedTerminalTruncationAndMonteCarlo) {
  VectorXf r(3);
  r << 1, 2, 3;
  const RowMatXf v = col({0.5f, 1.0f, 1.5f});
  const RowMatXf mask = col({1, 1, 1});
  const RowMatXf cont = col({1, 1, 0});
  RowMatXf adv, ret;
  // Terminal at the end: next value 0. gamma 0.9, lambda 0.8:
  // G2 = 3; G1 = 2 + 0.9 (0.2 * 1.5 + 0.8 * 3) = 4.43; G0 = 1 + 0.9 (0.2 * 1 + 0.8 * 4.43)
  // = 4.3696.
  compute_gae({r, v, col({1.0f, 1.5f, 0.0f}), mask, cont}, 0.9, 0.8, adv, ret);
  EXPECT_NEAR(ret(2, 0), 3.0, 1e-5);
  EXPECT_NEAR(ret(1, 0), 4.43, 1e-5);
  EXPECT_NEAR(ret(0, 0), 4.3696, 1e-5);
  EXPECT_NEAR(adv(0, 0), 3.8696, 1e-5);
  EXPECT_NEAR(adv(1, 0), 3.43, 1e-5);
  EXPECT_NEAR(adv(2, 0), 1.5, 1e-5);
  // Truncation at the horizon bootstraps from V(s_T) = 2: G2 = 3 + 1.8 = 4.8.
  compute_gae({r, v, col({1.0f, 1.5f, 2.0f}), mask, cont}, 0.9, 0.8, adv, ret);
  EXPECT_NEAR(ret(2, 0), 4.8, 1e-5);
  EXPECT_NEAR(ret(1, 0), 2 + 0.9 * (0.2 * 1.5 + 0.8 * 4.8), 1e-5);
  // lambda = 1: Monte-Carlo return 1 + 0.9 * 2 + 0.81 * 3 = 5.23 (terminal end).
  compute_gae({r, v, col({1.0f, 1.5f, 0.0f}), mask, cont}, 0.9, 1.0, adv, ret);
  EXPECT_NEAR(ret(0, 0), 5.23, 1e-5);
  EXPECT_NEAR(adv(0, 0), 5.23 - 0.5, 1e-5);
  // lambda = 0: one-step TD target r + gamma V'.
  compute_gae({r, v, col({1.0f, 1.5f, 0.0f}), mask, cont}, 0.9, 0.0, adv, ret);
  EXPECT_NEAR(ret(0, 0), 1.9, 1e-5);
  EXPECT_NEAR(ret(1, 0), 2 + 0.9 * 1.5, 1e-5);
}

/// Random rollouts with masks (agents appearing and leaving), several episode ends and next values
/// unrelated to the stored values (the adjacency-fixed critic pass).
struct RandomRollout {
  VectorXf r;
  RowMatXf v, nv, mask, cont;
  RandomRollout(int t_len, int units, std::mt19937_64& rng, bool consistent) {
    std::uniform_real_distribution<float> u(-1, 1);
    r.resize(t_len);
    v.resize(t_len, units);
    nv.resize(t_len, units);
    mask.resize(t_len, units);
    cont.resize(t_len, units);
    std::vector<bool> end(t_len);
    for (int t = 0; t < t_len; ++t) {
      r(t) = u(rng);
      end[t] = (t % 7 == 6) || t == t_len - 1;
      for (int k = 0; k < units; ++k) {
        v(t, k) = u(rng);
        // unit k present on [k, t_len - 2k) within each 7-frame episode
        const int e = t % 7;
        mask(t, k) = (e >= k && e < 7 - k) ? 1.0f : 0.0f;
      }
    }
    for (int t = 0; t < t_len; ++t) {
      for (int k = 0; k < units; ++k) {
        const bool next_alive = !end[t] && t + 1 < t_len && mask(t + 1, k) > 0.5f;
        cont(t, k) = (mask(t, k) > 0.5f && next_alive) ? 1.0f : 0.0f;
        if (consistent) {
          nv(t, k) = next_alive ? v(t + 1, k) : (end[t] && t % 3 == 0 ? u(rng) : 0.0f);
        } else {
          nv(t, k) = (next_alive || (end[t] && t % 3 == 0)) ? u(rng) : 0.0f;
        }
      }
    }
  }
};

TEST(Gae, MatchesNStepReturnDefinition) {
  std::mt19937_64 rng(3);
  const RandomRollout ro(40, 3, rng, /*consistent=*/false);
  const double gamma = 0.97, lambda = 0.9;
  RowMatXf adv, ret;
  compute_gae({ro.r, ro.v, ro.nv, ro.mask, ro.cont}, gamma, lambda, adv, ret);
  for (int k = 0; k < 3; ++k) {
    for (int t = 0; t < 40; ++t) {
      if (ro.mask(t, k) < 0.5f) {
        EXPECT_EQ(adv(t, k), 0.0f);
        continue;
      }
      int e = t;  // last frame of the chain
      while (ro.cont(e, k) > 0.5f) ++e;
      const int n_max = e - t + 1;
      // G^(n) = sum_{j<n} gamma^j r_{t+j} + gamma^n nv_{t+n-1}
      double lam_ret = 0.0, disc = 0.0;
      for (int n = 1; n <= n_max; ++n) {
        disc += std::pow(gamma, n - 1) * ro.r(t + n - 1);
        const double gn = disc + std::pow(gamma, n) * ro.nv(t + n - 1, k);
        lam_ret +=
            (n < n_max ? (1 - lambda) * std::pow(lambda, n - 1) : std::pow(lambda, n - 1)) * gn;
      }
      EXPECT_NEAR(ret(t, k), lam_ret, 1e-4) << "t=" << t << " unit " << k;
      EXPECT_NEAR(adv(t, k), lam_ret - ro.v(t, k), 1e-4);
    }
  }
}

TEST(Gae, EqualsStandardDeltaRecursionWhenNextValuesAreStoredValues) {
  std::mt19937_64 rng(5);
  const RandomRollout ro(50, 2, rng, /*consistent=*/true);
  const double gamma = 0.99, lambda = 0.95;
  RowMatXf adv, ret;
  compute_gae({ro.r, ro.v, ro.nv, ro.mask, ro.cont}, gamma, lambda, adv, ret);
  for (int k = 0; k < 2; ++k) {
    double a_next = 0.0;
    for (int t = 49; t >= 0; --t) {
      if (ro.mask(t, k) < 0.5f) {
        a_next = 0.0;
        continue;
      }
      const double delta = ro.r(t) + gamma * ro.nv(t, k) - ro.v(t, k);
      const double a = delta + (ro.cont(t, k) > 0.5f ? gamma * lambda * a_next : 0.0);
      EXPECT_NEAR(adv(t, k), a, 1e-4);
      EXPECT_NEAR(ret(t, k), a + ro.v(t, k), 1e-4);
      a_next = a;
    }
  }
}

TEST(RolloutBuffer, MasksBootstrapsAndRowIndices) {
  test::FakeEnvSettings es;  // 4 slots, horizon 6, churn
  test::FakeEnv env(es);
  Config cfg = test::small_config("marl_cavg");
  cfg.train.episodes_per_update = 2;
  OnPolicyRunner runner(cfg, env);
  runner.collect(0, 2);
  const RolloutBuffer& buf = runner.buffer();
  ASSERT_EQ(buf.frames(), 12);
  const int h = es.horizon;
  for (int f = 0; f < buf.frames(); ++f) {
    const int k = f % h;
    // slot 1 leaves after step h-3: its last frame does not continue and bootstraps from 0
    EXPECT_EQ(buf.mask()(f, 1), k < h - 2 ? 1.0f : 0.0f);
    if (k == h - 3) {
      EXPECT_EQ(buf.cont()(f, 1), 0.0f);
      EXPECT_EQ(buf.next_value()(f, 1), 0.0f);
    }
    // slot 2 appears at step 2; slot 0 is always present
    EXPECT_EQ(buf.mask()(f, 2), k >= 2 ? 1.0f : 0.0f);
    EXPECT_EQ(buf.mask()(f, 0), 1.0f);
    if (k < h - 1) {
      EXPECT_EQ(buf.cont()(f, 0), 1.0f);
    } else {
      // horizon truncation: no continuation, but bootstrapped from V(s_T) (non-zero critic)
      EXPECT_EQ(buf.cont()(f, 0), 0.0f);
      EXPECT_NE(buf.next_value()(f, 0), 0.0f);
    }
    EXPECT_FLOAT_EQ(buf.reward()(f), buf.reward()(f));  // finite
  }
  // Frames gathered in a shuffled order: neighbour slots become rows of the batch.
  FrameBatch b;
  buf.gather({4, 1}, b);
  ASSERT_EQ(b.frames, 2);
  const int a = es.max_agents;
  for (int j = 0; j < 2; ++j) {
    const int f = j == 0 ? 4 : 1;
    for (int s = 0; s < a; ++s) {
      const int row = j * a + s;
      const bool alive = buf.alive()(f, s) > 0.5f;
      EXPECT_EQ(b.alive(row, 0), alive ? 1.0f : 0.0f);
      EXPECT_EQ(b.nbr_idx(row, 0), alive ? row : -1);
      for (int c = 1; c < b.nbr_idx.cols(); ++c) {
        const int idx = b.nbr_idx(row, c);
        if (idx < 0) continue;
        EXPECT_GE(idx, j * a);  // same frame
        EXPECT_LT(idx, (j + 1) * a);
        EXPECT_EQ(b.alive(idx, 0), 1.0f);
      }
      EXPECT_EQ(b.actions(row, 0), buf.actions()(f, s));
    }
  }
}

}  // namespace
}  // namespace cavg::rl
