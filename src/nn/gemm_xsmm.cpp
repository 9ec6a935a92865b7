// The libxsmm side of nn.backend: xsmm. libxsmm's JIT kernels compute column-major
// C (m x n) = A (m x k) op(B) with op(B) = B or B^T and any leading dimensions; this file maps
// every operand layout the layers use onto that form and splits the batch dimension into panels.
#include <algorithm>
#include <stdexcept>
#include <vector>

#include "nn/gemm_backend.hpp"

#ifdef CAVG_HAVE_XSMM
#include <libxsmm.h>
#endif

namespace cavg::nn::kernels {

#ifndef CAVG_HAVE_XSMM
void xsmm_product(const View&, const View&, const View&, bool) {
  throw std::logic_error("xsmm_product: this build has no libxsmm");
}
Eigen::Index xsmm_panel_size(Eigen::Index at, Eigen::Index total) {
  return std::min<Eigen::Index>(128, total - at);
}
#else
namespace {

using Index = Eigen::Index;

// Rows (or columns) of the batch dimension per kernel call: the operand panels of a call then
// stay in the first cache levels (measured best of 32-4096 at the layers' widths, AVX-512).
constexpr Index kPanel = 128;

// The size of the panel starting at `at` of a dimension of `total`: kPanel, the last one
// partial. libxsmm generates each shape's kernel once (a JIT compilation of tens of
// microseconds), so the PPO minibatches of present rows, of every size, add at most one kernel
// per (product, size). Splitting the partial panel into powers of two (at most 8 shapes per
// product) was measured slower: merge-v2's update at 0.74x the Eigen backend's GFLOP/s against
// 0.87x (its minibatches of ~100-200 rows then run kernels of 2-16 rows).
Index panel_size(Index at, Index total) { return std::min(kPanel, total - at); }

bool col_major(const View& v) { return v.rs == 1 || v.rows == 1; }
Index leading_dim(const View& v) { return v.cols == 1 ? std::max<Index>(v.rows, 1) : v.cs; }

// A column-major copy of v in `buf` (the operands copied are weights or one panel: small); a
// row-major v is transposed by libxsmm's transposition kernel.
View col_major_copy(const View& v, std::vector<float>& buf) {
  buf.resize(static_cast<std::size_t>(v.rows * v.cols));
  if (v.cs == 1) {
    libxsmm_otrans(buf.data(), v.p, sizeof(float), static_cast<libxsmm_blasint>(v.cols),
                   static_cast<libxsmm_blasint>(v.rows), static_cast<libxsmm_blasint>(v.rs),
                   static_cast<libxsmm_blasint>(v.rows));
  } else {
    for (Index j = 0; j < v.cols; ++j)
      for (Index i = 0; i < v.rows; ++i) buf[i + j * v.rows] = v.p[i * v.rs + j * v.cs];
  }
  return {buf.data(), v.rows, v.cols, 1, v.rows};
}

using StridedMap = Eigen::Map<const Eigen::MatrixXf, 0, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>>;
using StridedMut = Eigen::Map<Eigen::MatrixXf, 0, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>>;

// The product with Eigen, for a shape libxsmm gives no kernel for.
void eigen_product(const View& c, const View& a, const View& b, bool accumulate) {
  using S = Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>;
  StridedMut cm(const_cast<float*>(c.p), c.rows, c.cols, S(c.cs, c.rs));
  const StridedMap am(a.p, a.rows, a.cols, S(a.cs, a.rs)), bm(b.p, b.rows, b.cols, S(b.cs, b.rs));
  if (accumulate) {
    cm.noalias() += am * bm;
  } else {
    cm.noalias() = am * bm;
  }
}

struct Operands {
  View c, a, b;     // c and a column-major; b column-major or (trans_b) b^T column-major
  bool trans_b;
};

// One kernel call: c (m x n) [+]= a (m x k) op(b), m, n, k from the views.
void call_kernel(const Operands& o, Index m, Index n, Index k, bool accumulate) {
  const libxsmm_blasint lda = leading_dim(o.a), ldc = leading_dim(o.c);
  const libxsmm_blasint ldb = o.trans_b ? leading_dim(transposed(o.b)) : leading_dim(o.b);
  const float alpha = 1.0f, beta = accumulate ? 1.0f : 0.0f;
  const int flags = (o.trans_b ? LIBXSMM_GEMM_FLAG_TRANS_B : 0) |
                    (accumulate ? 0 : LIBXSMM_GEMM_FLAG_BETA_0);
  const libxsmm_smmfunction f = libxsmm_smmdispatch(
      static_cast<libxsmm_blasint>(m), static_cast<libxsmm_blasint>(n),
      static_cast<libxsmm_blasint>(k), &lda, &ldb, &ldc, &alpha, &beta, &flags, nullptr);
  if (f != nullptr) {
    f(o.a.p, o.b.p, const_cast<float*>(o.c.p));
    return;
  }
  const View c{o.c.p, m, n, 1, ldc}, a{o.a.p, m, k, 1, lda};
  const View b = o.trans_b ? transposed(View{o.b.p, n, k, 1, ldb}) : View{o.b.p, k, n, 1, ldb};
  eigen_product(c, a, b, accumulate);
}

}  // namespace

Index xsmm_panel_size(Index at, Index total) { return panel_size(at, total); }

void xsmm_product(const View& c_in, const View& a_in, const View& b_in, bool accumulate) {
  if (a_in.rows != c_in.rows || b_in.cols != c_in.cols || a_in.cols != b_in.rows)
    throw std::logic_error("xsmm_product: shape mismatch");
  View c = c_in, a = a_in, b = b_in;
  if (!col_major(c)) {  // row-major c: c^T = b^T a^T
    c = transposed(c_in);
    a = transposed(b_in);
    b = transposed(a_in);
  }
  if (!col_major(c)) throw std::logic_error("xsmm_product: output is neither row- nor column-major");
  const Index m = c.rows, n = c.cols, k = a.cols;
  if (m == 0 || n == 0) return;
  if (k == 0) {
    if (!accumulate)
      for (Index j = 0; j < n; ++j)
        for (Index i = 0; i < m; ++i) const_cast<float*>(c.p)[i + j * leading_dim(c)] = 0.0f;
    return;
  }
  thread_local std::vector<float> buf_a, buf_b;
  const bool copy_a_panels = !col_major(a) && m >= n;  // the batch rows of a, panel by panel
  if (!col_major(a) && !copy_a_panels) a = col_major_copy(a, buf_a);
  bool trans_b = false;
  if (!col_major(b)) {
    if (col_major(transposed(b))) {
      trans_b = true;
    } else {
      b = col_major_copy(b, buf_b);
    }
  }
  const Index ldc = leading_dim(c);
  const Index ldb = trans_b ? leading_dim(transposed(b)) : leading_dim(b);
  if (m >= n) {  // panels of c's rows (and a's)
    for (Index r0 = 0, pm = 0; r0 < m; r0 += pm) {
      pm = panel_size(r0, m);
      const View ap = copy_a_panels
                          ? col_major_copy({a.p + r0 * a.rs, pm, k, a.rs, a.cs}, buf_a)
                          : View{a.p + r0, pm, k, 1, leading_dim(a)};
      const Operands o{{c.p + r0, pm, n, 1, ldc}, ap, b, trans_b};
      call_kernel(o, pm, n, k, accumulate);
    }
    return;
  }
  for (Index j0 = 0, pn = 0; j0 < n; j0 += pn) {  // panels of c's columns (and op(b)'s)
    pn = panel_size(j0, n);
    const View bp = trans_b ? View{b.p + j0 * b.cs, k, pn, b.rs, b.cs}
                            : View{b.p + j0 * ldb, k, pn, 1, ldb};
    const Operands o{{c.p + j0 * ldc, m, pn, 1, ldc}, a, bp, trans_b};
    call_kernel(o, m, pn, k, accumulate);
  }
}
#endif

}  // namespace cavg::nn::kernels
