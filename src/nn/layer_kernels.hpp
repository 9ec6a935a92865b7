// The kernels the layers share (internal to nn/): panelled matrix products, weight
// initialisation, and the neighbour-slot bookkeeping of GraphConv and MultiHeadAttention.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "cavg/nn/layers.hpp"
#include "nn/gemm_backend.hpp"

namespace cavg::nn::kernels {

// Big products are computed in panels of kPanelRows rows (of the batch dimension). Eigen packs
// each operand panel into a buffer that then fits its stack-allocation limit (128 KB for depths
// and widths up to 192 floats); one product over the whole batch would heap-allocate those
// buffers on every call, and at minibatch 4096 the allocator's release and re-mapping of them
// cost more than a quarter of the pass in page faults.
constexpr Eigen::Index kPanelRows = 128;

// Times one product into product_seconds() while product timing is on (the outermost of nested
// ones only).
class ProductTimer {
 public:
  ProductTimer() : on_(product_timing() && !active_) {
    if (!on_) return;
    active_ = true;
    t0_ = std::chrono::steady_clock::now();
  }
  ~ProductTimer() {
    if (!on_) return;
    add_product_seconds(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count());
    active_ = false;
  }
  ProductTimer(const ProductTimer&) = delete;
  ProductTimer& operator=(const ProductTimer&) = delete;

 private:
  static inline thread_local bool active_ = false;  ///< an outer timer runs on this thread
  bool on_;
  std::chrono::steady_clock::time_point t0_{};
};

// dst = lhs * rhs (accumulate = false) or dst += lhs * rhs, lhs and dst (N x .) split by rows.
template <typename Dst, typename Lhs, typename Rhs>
void gemm_rows(Dst& dst, const Lhs& lhs, const Rhs& rhs, bool accumulate) {
  const ProductTimer timer;
  if (use_xsmm()) return xsmm_gemm(dst, lhs, rhs, accumulate);
  const Eigen::Index n = lhs.rows();
  for (Eigen::Index r0 = 0; r0 < n; r0 += kPanelRows) {
    const Eigen::Index m = std::min(kPanelRows, n - r0);
    if (accumulate) {
      dst.middleRows(r0, m).noalias() += lhs.middleRows(r0, m) * rhs;
    } else {
      dst.middleRows(r0, m).noalias() = lhs.middleRows(r0, m) * rhs;
    }
  }
}

// dst = lhs * rhs + bias (bias: 1 x cols, broadcast over the rows), panel by panel. The bias is
// written first and the product accumulated onto it: Eigen's `dst = lhs * rhs` would zero dst
// before accumulating and the bias would be a third pass over it. Eigen's kernel adds each
// depth block's sum to dst in one rounding, so while the depth fits one block (kc >= 152 floats
// on AVX-512, more on narrower ISAs; the layers here have depth <= 128) the result is
// bit-identical to (lhs * rhs) + bias. A single output column is a matrix-vector product that
// accumulates into dst column by column, so it keeps the separate bias pass. The xsmm backend
// writes the bias and accumulates the product onto it (its kernels add in one rounding too).
template <typename Dst, typename Lhs, typename Rhs>
void gemm_rows_bias(Dst& dst, const Lhs& lhs, const Rhs& rhs, const Mat& bias) {
  const ProductTimer timer;
  if (use_xsmm()) {
    dst.rowwise() = bias.row(0);
    return xsmm_gemm(dst, lhs, rhs, true);
  }
  if (dst.cols() == 1) {
    gemm_rows(dst, lhs, rhs, false);
    dst.array() += bias(0, 0);
    return;
  }
  const Eigen::Index n = lhs.rows();
  for (Eigen::Index r0 = 0; r0 < n; r0 += kPanelRows) {
    const Eigen::Index m = std::min(kPanelRows, n - r0);
    dst.middleRows(r0, m).rowwise() = bias.row(0);
    dst.middleRows(r0, m).noalias() += lhs.middleRows(r0, m) * rhs;
  }
}

// grad += a^T b, with a (N x p) and b (N x q) split along the batch dimension N.
template <typename A, typename B>
void gemm_at_b_acc(Mat& grad, const A& a, const B& b) {
  const ProductTimer timer;
  const Eigen::Index n = a.rows();
  if (use_xsmm()) {
    for (Eigen::Index r0 = 0, m = 0; r0 < n; r0 += m) {
      m = xsmm_panel_size(r0, n);
      xsmm_gemm(grad, a.middleRows(r0, m).transpose(), b.middleRows(r0, m), true);
    }
    return;
  }
  for (Eigen::Index r0 = 0; r0 < n; r0 += kPanelRows) {
    const Eigen::Index m = std::min(kPanelRows, n - r0);
    grad.noalias() += a.middleRows(r0, m).transpose() * b.middleRows(r0, m);
  }
}

inline void init_weight(Param& p, int fan_in, float gain, std::mt19937_64& rng) {
  fill_uniform(p.value, gain / std::sqrt(static_cast<float>(fan_in)), rng);
}

// Marks valid slots: present row i, index in range, naming a present row. Fills `idx` (invalid
// slots -> -1) and `present` (1/0 per row). Throws std::invalid_argument on an out-of-range index.
inline void resolve_slots(const Eigen::Ref<const MatI>& nbr_idx, RowMatI& idx, Eigen::VectorXf& present,
                   const char* who) {
  const Eigen::Index n = nbr_idx.rows(), kk = nbr_idx.cols();
  if (kk < 1) throw std::invalid_argument(std::string(who) + ": nbr_idx needs >= 1 column");
  present.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const int j = nbr_idx(i, 0);
    if (j >= n) throw std::invalid_argument(std::string(who) + ": neighbour index out of range");
    present(i) = j >= 0 ? 1.0f : 0.0f;
  }
  idx.resize(n, kk);
  for (Eigen::Index k = 0; k < kk; ++k) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const int j = nbr_idx(i, k);
      if (j >= n || j < -1) {
        throw std::invalid_argument(std::string(who) + ": neighbour index out of range");
      }
      idx(i, k) = (present(i) > 0.0f && j >= 0 && present(j) > 0.0f) ? j : -1;
    }
  }
}

inline void zero_absent_rows(Mat& m, const Eigen::VectorXf& present) {
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    if (present(i) == 0.0f) m.row(i).setZero();
  }
}

}  // namespace cavg::nn::kernels
