// The backend side of nn/'s matrix products (internal to nn/): strided views of Eigen operands
// and the libxsmm product behind nn.backend: xsmm (gemm_xsmm.cpp).
#pragma once

#include <Eigen/Core>

#include "cavg/nn/backend.hpp"

namespace cavg::nn::kernels {

/// A dense operand: element (i, j) at p[i * rs + j * cs] (any layout, any strides).
struct View {
  const float* p;
  Eigen::Index rows, cols, rs, cs;
};

template <typename E>
View view_of(const E& e) {
  return {e.data(), e.rows(), e.cols(), e.rowStride(), e.colStride()};
}

inline View transposed(const View& v) { return {v.p, v.cols, v.rows, v.cs, v.rs}; }

/// c = a b (accumulate = false) or c += a b, with libxsmm's JIT kernels (c's storage given as a
/// view; it is written through). Shapes must agree (std::logic_error otherwise). Throws
/// std::logic_error in builds without libxsmm.
void xsmm_product(const View& c, const View& a, const View& b, bool accumulate);

/// The depth panels of A^T B products through libxsmm (gemm_xsmm.cpp's panel_size): 128 rows,
/// the last one partial; `at` the first row of a panel of `total`.
Eigen::Index xsmm_panel_size(Eigen::Index at, Eigen::Index total);

inline bool use_xsmm() { return gemm_backend() == GemmBackend::kXsmm; }

/// dst = lhs rhs or dst += lhs rhs through libxsmm, for Eigen expressions with direct access.
template <typename Dst, typename Lhs, typename Rhs>
void xsmm_gemm(Dst&& dst, const Lhs& lhs, const Rhs& rhs, bool accumulate) {
  xsmm_product(view_of(dst), view_of(lhs), view_of(rhs), accumulate);
}

}  // namespace cavg::nn::kernels
