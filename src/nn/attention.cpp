// MultiHeadAttention: masked multi-head attention over the neighbour slots (method.md Eq. 6-10).
#include <cmath>
#include <limits>
#include <stdexcept>

#include "cavg/nn/layers.hpp"
#include "nn/layer_kernels.hpp"

namespace cavg::nn {

using namespace kernels;

// ---------------------------------------------------------------------------------------------
MultiHeadAttention::MultiHeadAttention(ParamStore& store, const std::string& name, int in_dim,
                                       int model_dim, int heads, int out_dim,
                                       std::mt19937_64& rng)
    : in_dim_(in_dim),
      model_dim_(model_dim),
      heads_(heads),
      head_dim_(heads > 0 ? model_dim / heads : 0),
      out_dim_(out_dim) {
  if (heads < 1 || heads > 64 || model_dim < 1 || model_dim % heads != 0) {
    throw std::invalid_argument("MultiHeadAttention: need 1 <= heads <= 64 dividing model_dim (heads=" +
                                std::to_string(heads) + ", model_dim=" +
                                std::to_string(model_dim) + ")");
  }
  wqkv_ = &store.add(name + ".qkv.w", in_dim, 3 * model_dim);
  wo_ = &store.add(name + ".o.w", model_dim, out_dim);
  bo_ = &store.add(name + ".o.b", 1, out_dim);
  init_weight(*wqkv_, in_dim, 1.0f, rng);
  init_weight(*wo_, model_dim, 1.0f, rng);
}

namespace {

// The attention works internally in a head-interleaved column order: within each of the Q, K
// and V blocks (and in O = concat_heads(...)), working column t * heads + h holds the parameter
// column h * head_dim + t (head h, component t). The per-slot loops then run over all heads at
// once with a contiguous, vectorisable inner loop over the heads (a dot product per head becomes
// an element-wise multiply-add across heads), instead of head_dim-long horizontal reductions.
// Each head still sums its components t in ascending order and its slots in ascending order, so
// the arithmetic of every score, weight and output is that of the head-major formulation.
// The parameters keep their head-major layout; the forward builds interleaved copies of Wqkv and
// Wo (a few KB) and the backward scatters the gradients back.

// Calls f(c, p) for every working index c = t * nh + h and its parameter index p = h * hd + t,
// in ascending c, by loops over (t, h): no division per element.
template <typename F>
void for_each_interleaved(Eigen::Index nh, Eigen::Index hd, F&& f) {
  for (Eigen::Index t = 0; t < hd; ++t) {
    for (Eigen::Index hh = 0; hh < nh; ++hh) f(t * nh + hh, hh * hd + t);
  }
}

// Largest head count with stack accumulators (the config allows at most 64 heads).
constexpr Eigen::Index kMaxHeads = 64;

// Row loops of the attention, templated on the head count so that every operation across the
// heads is one fixed-size Eigen array expression (one AVX register at 8 heads; NH = 0: run-time
// count nh_dyn). Accumulators live in stack buffers of kMaxHeads floats.
template <int NH>
struct HeadVec {
  using Arr = Eigen::Array<float, NH == 0 ? Eigen::Dynamic : NH, 1>;
  using Map = Eigen::Map<Arr>;
  using CMap = Eigen::Map<const Arr>;
};

template <int NH>
void attention_rows_forward(Eigen::Index nh_dyn, Eigen::Index hd, const RowMatI& idx,
                            const Eigen::VectorXf& present, const RowMat& qkv, RowMat& phi_m,
                            RowMat& o_m) {
  using Map = typename HeadVec<NH>::Map;
  using CMap = typename HeadVec<NH>::CMap;
  const Eigen::Index nh = NH > 0 ? NH : nh_dyn;
  const Eigen::Index a = nh * hd, row = 3 * a, kk = idx.cols(), n = idx.rows();
  const float scale = 1.0f / std::sqrt(static_cast<float>(hd));
  alignas(64) float s_buf[kMaxHeads], mx_buf[kMaxHeads], sum_buf[kMaxHeads];
  Map s(s_buf, nh), mx(mx_buf, nh), sum(sum_buf, nh);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (present(i) == 0.0f) continue;
    const int* slots = idx.data() + i * kk;
    const float* qi = qkv.data() + i * row;
    float* phi = phi_m.data() + i * kk * nh;
    for (Eigen::Index k = 0; k < kk; ++k) {
      const int j = slots[k];
      if (j < 0) continue;
      const float* kj = qkv.data() + j * row + a;
      s.setZero();
      for (Eigen::Index t = 0; t < hd; ++t) s += CMap(qi + t * nh, nh) * CMap(kj + t * nh, nh);
      Map(phi + k * nh, nh) = s * scale;
    }
    // Softmax over the valid slots of each head (each head sums its slots in ascending order).
    mx.setConstant(-std::numeric_limits<float>::infinity());
    sum.setZero();
    for (Eigen::Index k = 0; k < kk; ++k) {
      if (slots[k] < 0) continue;
      mx = mx.max(CMap(phi + k * nh, nh));
    }
    for (Eigen::Index k = 0; k < kk; ++k) {
      if (slots[k] < 0) continue;
      Map pk(phi + k * nh, nh);
      for (Eigen::Index hh = 0; hh < nh; ++hh) pk[hh] = std::exp(pk[hh] - mx[hh]);
      sum += pk;
    }
    sum = sum.inverse();
    for (Eigen::Index k = 0; k < kk; ++k) {
      if (slots[k] < 0) continue;
      Map(phi + k * nh, nh) *= sum;
    }
    float* oi = o_m.data() + i * a;
    for (Eigen::Index k = 0; k < kk; ++k) {
      const int j = slots[k];
      if (j < 0) continue;
      const float* vj = qkv.data() + j * row + 2 * a;
      const CMap pk(phi + k * nh, nh);
      for (Eigen::Index t = 0; t < hd; ++t) Map(oi + t * nh, nh) += pk * CMap(vj + t * nh, nh);
    }
  }
}

// Backward of attention_rows_forward: from dO (N x a) to dQKV (N x 3a, zeroed by the caller),
// both interleaved. `ds` is scratch of kk * nh floats.
template <int NH>
void attention_rows_backward(Eigen::Index nh_dyn, Eigen::Index hd, const RowMatI& idx,
                             const Eigen::VectorXf& present, const RowMat& qkv,
                             const RowMat& phi_m, const RowMat& do_m, RowMat& dqkv, float* ds) {
  using Map = typename HeadVec<NH>::Map;
  using CMap = typename HeadVec<NH>::CMap;
  const Eigen::Index nh = NH > 0 ? NH : nh_dyn;
  const Eigen::Index a = nh * hd, row = 3 * a, kk = idx.cols(), n = idx.rows();
  const float scale = 1.0f / std::sqrt(static_cast<float>(hd));
  alignas(64) float s_buf[kMaxHeads], c_buf[kMaxHeads];
  Map s(s_buf, nh), c(c_buf, nh);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (present(i) == 0.0f) continue;
    const int* slots = idx.data() + i * kk;
    const float* qi = qkv.data() + i * row;
    const float* doi = do_m.data() + i * a;
    const float* phi = phi_m.data() + i * kk * nh;
    float* dqi = dqkv.data() + i * row;
    // d(loss)/d(phi) and the V gradient.
    for (Eigen::Index k = 0; k < kk; ++k) {
      const int j = slots[k];
      if (j < 0) continue;
      const float* vj = qkv.data() + j * row + 2 * a;
      float* dvj = dqkv.data() + j * row + 2 * a;
      const CMap pk(phi + k * nh, nh);
      s.setZero();
      for (Eigen::Index t = 0; t < hd; ++t) {
        const CMap dt(doi + t * nh, nh);
        s += dt * CMap(vj + t * nh, nh);
        Map(dvj + t * nh, nh) += pk * dt;
      }
      Map(ds + k * nh, nh) = s;
    }
    // Softmax backward: d(score) = phi (d(phi) - sum phi d(phi)), times the 1/sqrt(d) scale.
    c.setZero();
    for (Eigen::Index k = 0; k < kk; ++k) {
      if (slots[k] < 0) continue;
      c += CMap(phi + k * nh, nh) * CMap(ds + k * nh, nh);
    }
    for (Eigen::Index k = 0; k < kk; ++k) {
      if (slots[k] < 0) continue;
      Map dk(ds + k * nh, nh);
      dk = scale * CMap(phi + k * nh, nh) * (dk - c);
    }
    for (Eigen::Index k = 0; k < kk; ++k) {
      const int j = slots[k];
      if (j < 0) continue;
      const float* kj = qkv.data() + j * row + a;
      float* dkj = dqkv.data() + j * row + a;
      const CMap g(ds + k * nh, nh);
      for (Eigen::Index t = 0; t < hd; ++t) {
        Map(dqi + t * nh, nh) += g * CMap(kj + t * nh, nh);
        Map(dkj + t * nh, nh) += g * CMap(qi + t * nh, nh);
      }
    }
  }
}

}  // namespace

void MultiHeadAttention::bind_params(ParamStore& store) {
  wqkv_ = &store.same_as(*wqkv_);
  wo_ = &store.same_as(*wo_);
  bo_ = &store.same_as(*bo_);
}

const Mat& MultiHeadAttention::forward(const Eigen::Ref<const Mat>& h,
                                       const Eigen::Ref<const MatI>& nbr_idx) {
  const Eigen::Index n = h.rows();
  const Eigen::Index a = model_dim_, nh = heads_, hd = head_dim_;
  if (h.cols() != in_dim_ || nbr_idx.rows() != n) {
    throw std::invalid_argument("MultiHeadAttention::forward: shape mismatch");
  }
  resolve_slots(nbr_idx, idx_, present_, "MultiHeadAttention::forward");
  // Interleaved copies of the weights (see the comment above the row loops).
  // Column by column (contiguous in the column-major weights): working column/row c = t*nh + h
  // takes parameter column/row p = h*hd + t.
  wqkv_il_.resize(in_dim_, 3 * a);
  wo_il_.resize(a, out_dim_);
  for (Eigen::Index blk = 0; blk < 3; ++blk) {
    for_each_interleaved(nh, hd, [&](Eigen::Index c, Eigen::Index p) {
      wqkv_il_.col(blk * a + c) = wqkv_->value.col(blk * a + p);
    });
  }
  for (Eigen::Index j = 0; j < out_dim_; ++j) {
    const float* src = wo_->value.col(j).data();
    float* dst = wo_il_.col(j).data();
    for_each_interleaved(nh, hd, [&](Eigen::Index c, Eigen::Index p) { dst[c] = src[p]; });
  }
  h_ = h;
  qkv_.resize(n, 3 * a);
  gemm_rows(qkv_, h_, wqkv_il_, false);
  phi_.setZero(n, idx_.cols() * nh);
  o_.setZero(n, a);
  switch (nh) {
    case 1: attention_rows_forward<1>(nh, hd, idx_, present_, qkv_, phi_, o_); break;
    case 2: attention_rows_forward<2>(nh, hd, idx_, present_, qkv_, phi_, o_); break;
    case 4: attention_rows_forward<4>(nh, hd, idx_, present_, qkv_, phi_, o_); break;
    case 8: attention_rows_forward<8>(nh, hd, idx_, present_, qkv_, phi_, o_); break;
    case 16: attention_rows_forward<16>(nh, hd, idx_, present_, qkv_, phi_, o_); break;
    default: attention_rows_forward<0>(nh, hd, idx_, present_, qkv_, phi_, o_); break;
  }
  out_.resize(n, out_dim_);
  gemm_rows_bias(out_, o_, wo_il_, bo_->value);
  zero_absent_rows(out_, present_);
  return out_;
}

const Mat& MultiHeadAttention::backward(const Eigen::Ref<const Mat>& dy, bool need_dh) {
  const Eigen::Index n = out_.rows(), kk = idx_.cols();
  const Eigen::Index a = model_dim_, nh = heads_, hd = head_dim_;
  eigen_assert(dy.rows() == n && dy.cols() == out_dim_);
  dy_ = dy;
  zero_absent_rows(dy_, present_);
  // Gradients in the interleaved order, from zero, then scattered onto the parameters' gradients.
  gwo_il_.setZero(a, out_dim_);
  gemm_at_b_acc(gwo_il_, o_, dy_);
  bo_->grad += dy_.colwise().sum();
  do_.resize(n, a);
  gemm_rows(do_, dy_, wo_il_.transpose(), false);
  dqkv_.setZero(n, 3 * a);
  ds_.resize(kk * nh);
  float* ds = ds_.data();
  switch (nh) {
    case 1: attention_rows_backward<1>(nh, hd, idx_, present_, qkv_, phi_, do_, dqkv_, ds); break;
    case 2: attention_rows_backward<2>(nh, hd, idx_, present_, qkv_, phi_, do_, dqkv_, ds); break;
    case 4: attention_rows_backward<4>(nh, hd, idx_, present_, qkv_, phi_, do_, dqkv_, ds); break;
    case 8: attention_rows_backward<8>(nh, hd, idx_, present_, qkv_, phi_, do_, dqkv_, ds); break;
    case 16: attention_rows_backward<16>(nh, hd, idx_, present_, qkv_, phi_, do_, dqkv_, ds); break;
    default: attention_rows_backward<0>(nh, hd, idx_, present_, qkv_, phi_, do_, dqkv_, ds); break;
  }
  gwqkv_il_.setZero(in_dim_, 3 * a);
  gemm_at_b_acc(gwqkv_il_, h_, dqkv_);
  for (Eigen::Index blk = 0; blk < 3; ++blk) {
    for_each_interleaved(nh, hd, [&](Eigen::Index c, Eigen::Index p) {
      wqkv_->grad.col(blk * a + p) += gwqkv_il_.col(blk * a + c);
    });
  }
  for (Eigen::Index j = 0; j < out_dim_; ++j) {
    const float* src = gwo_il_.col(j).data();
    float* dst = wo_->grad.col(j).data();
    for_each_interleaved(nh, hd, [&](Eigen::Index c, Eigen::Index p) { dst[p] += src[c]; });
  }
  if (need_dh) {
    dh_.resize(n, in_dim_);
    gemm_rows(dh_, dqkv_, wqkv_il_.transpose(), false);
  } else {
    dh_.resize(0, in_dim_);
  }
  return dh_;
}

}  // namespace cavg::nn
