// Helpers of the nn tests: random graph batches and finite-difference gradient checks.
//
// Finite differences: central differences in float with step eps = 1e-3 on small layers; the loss
// L = sum(R .* out) (R fixed random) is accumulated in double. An analytic entry a passes against
// the numeric n when |a - n| <= atol + rtol * max(|a|, |n|), with atol = 2e-3, rtol = 2e-2 (float
// rounding of the loss, ~1e-6, divided by 2 eps gives ~5e-4 of numeric noise; the O(eps^2)
// truncation error is far below rtol).
#pragma once


#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "cavg/nn/param_store.hpp"
#include "cavg/nn/types.hpp"

namespace cavg::nn::test {

struct FdTolerance {
  float eps = 1e-3f;
  double atol = 2e-3;
  double rtol = 2e-2;
};

inline Mat random_mat(int rows, int cols, float bound, std::mt19937_64& rng) {
  Mat m(rows, cols);
  fill_uniform(m, bound, rng);
  return m;
}

inline double weighted_sum(const Mat& out, const Mat& r) {
  return (out.cast<double>().array() * r.cast<double>().array()).sum();
}

/// A graph batch of n rows with K = kk slots: rows listed in `absent` have all slots -1; every
/// present row has itself in slot 0 and a varying number of neighbours (row i gets i % kk of
/// them, some slots left empty between filled ones), drawn among all rows (absent ones included,
/// which the layers must ignore). Weights: self loop 1, others U(0.2, 1.2).
struct GraphBatch {
  MatI idx;
  Mat w;
};

inline GraphBatch make_graph(int n, int kk, const std::vector<int>& absent, std::mt19937_64& rng) {
  GraphBatch g;
  g.idx.setConstant(n, kk, -1);
  g.w.setZero(n, kk);
  for (int i = 0; i < n; ++i) {
    if (std::find(absent.begin(), absent.end(), i) != absent.end()) continue;
    g.idx(i, 0) = i;
    g.w(i, 0) = 1.0f;
    const int want = i % kk;
    std::vector<int> used = {i};
    for (int c = 0; c < want; ++c) {
      int j;
      do {
        j = static_cast<int>(uniform01(rng) * n);
      } while (std::find(used.begin(), used.end(), j) != used.end());
      used.push_back(j);
      // Leave a hole before the last neighbour on odd rows: slots need not be packed.
      const int slot = (i % 2 == 1 && c == want - 1 && c + 2 < kk) ? c + 2 : c + 1;
      g.idx(i, slot) = j;
      g.w(i, slot) = 0.2f + uniform01(rng);
    }
  }
  return g;
}

/// Compares every parameter gradient (at most max_entries per parameter, spread evenly) with
/// central differences of `loss`. `backward` must zero the grads, run forward and backward.
inline void expect_param_grads(ParamStore& store, const std::function<double()>& loss,
                               const std::function<void()>& backward, FdTolerance tol = {},
                               int max_entries = 40) {
  backward();
  for (std::size_t p = 0; p < store.size(); ++p) {
    Param& prm = store.at(p);
    const Mat analytic = prm.grad;
    const Eigen::Index n = prm.value.size();
    const Eigen::Index stride = std::max<Eigen::Index>(1, n / max_entries);
    for (Eigen::Index e = 0; e < n; e += stride) {
      float& v = prm.value.data()[e];
      const float saved = v;
      v = saved + tol.eps;
      const double lp = loss();
      v = saved - tol.eps;
      const double lm = loss();
      v = saved;
      const double num = (lp - lm) / (2.0 * tol.eps);
      const double a = analytic.data()[e];
      EXPECT_LE(std::abs(a - num), tol.atol + tol.rtol * std::max(std::abs(a), std::abs(num)))
          << prm.name << "[" << e << "]: analytic " << a << " numeric " << num;
    }
  }
}

/// Compares an input gradient `analytic` (same shape as x) with central differences of `loss`
/// over perturbations of x.
inline void expect_input_grad(Mat& x, const Mat& analytic, const std::function<double()>& loss,
                              FdTolerance tol = {}) {
  ASSERT_EQ(analytic.rows(), x.rows());
  ASSERT_EQ(analytic.cols(), x.cols());
  for (Eigen::Index e = 0; e < x.size(); ++e) {
    float& v = x.data()[e];
    const float saved = v;
    v = saved + tol.eps;
    const double lp = loss();
    v = saved - tol.eps;
    const double lm = loss();
    v = saved;
    const double num = (lp - lm) / (2.0 * tol.eps);
    const double a = analytic.data()[e];
    EXPECT_LE(std::abs(a - num), tol.atol + tol.rtol * std::max(std::abs(a), std::abs(num)))
        << "input[" << e << "] (row " << e % x.rows() << ", col " << e / x.rows()
        << "): analytic " << a << " numeric " << num;
  }
}

}  // namespace cavg::nn::test
