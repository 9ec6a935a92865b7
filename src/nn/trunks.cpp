#include "cavg/nn/trunks.hpp"

#include <algorithm>
#include <stdexcept>

#include "nn/gemm_backend.hpp"

namespace cavg::nn {

namespace {
const char* act_name(Activation a) {
  switch (a) {
    case Activation::kIdentity:
      return "identity";
    case Activation::kRelu:
      return "relu";
    case Activation::kTanh:
      return "tanh";
  }
  return "?";
}
}  // namespace

CavgTrunk::CavgTrunk(ParamStore& store, const std::string& prefix,
                     const CavgTrunkSettings& settings, std::mt19937_64& rng)
    : settings_(settings),
      out_dim_(settings.encoder_out + settings.gcn_out +
               (settings.heads > 0 ? settings.attention_out : 0)),
      enc0_(store, prefix + ".enc0", settings.obs_dim, settings.encoder_hidden, rng),
      enc1_(store, prefix + ".enc1", settings.encoder_hidden, settings.encoder_out, rng),
      gcn_(store, prefix + ".gcn", settings.encoder_out, settings.gcn_out,
           settings.gcn_activation, rng) {
  if (settings.heads < 0) throw std::invalid_argument("CavgTrunk: heads must be >= 0");
  if (settings.heads > 0) {
    att_ = std::make_unique<MultiHeadAttention>(store, prefix + ".att", settings.gcn_out,
                                                settings.attention_dim, settings.heads,
                                                settings.attention_out, rng);
  }
}

const Mat& CavgTrunk::forward(const Eigen::Ref<const Mat>& obs,
                              const Eigen::Ref<const MatI>& nbr_idx,
                              const Eigen::Ref<const Mat>& nbr_w) {
  const Eigen::Index n = obs.rows(), kk = nbr_idx.cols();
  if (nbr_idx.rows() != n || nbr_w.rows() != n || nbr_w.cols() != kk)
    throw std::invalid_argument("CavgTrunk::forward: obs and graph inputs have different rows");
  // Absent rows (dead agent slots, padding frames) output zeros and pass no gradient, so the
  // layers run on the present rows only, packed into a compact batch with remapped indices.
  compact_ = false;
  rows_.clear();
  for (Eigen::Index i = 0; i < n; ++i)
    if (nbr_idx(i, 0) >= 0) rows_.push_back(static_cast<int>(i));
  const Eigen::Index np = static_cast<Eigen::Index>(rows_.size());
  // Packing and scattering cost a pass over the batch; measured on the 4096-row bench batch with
  // 5 % absent rows it was slower than running them, so it is done only when at least a quarter
  // of the rows are absent (merge-v2: about two thirds).
  if (4 * np <= 3 * n) {
    pos_.assign(n, -1);
    for (Eigen::Index c = 0; c < np; ++c) pos_[rows_[c]] = static_cast<int>(c);
    // Exactly equivalent only when every present row's slot 0 names a present row (the self
    // slot; otherwise the full batch runs) and every index is in range (else the layers report it).
    bool ok = true;
    for (Eigen::Index i = 0; i < n && ok; ++i) {
      for (Eigen::Index k = 0; k < kk && ok; ++k) ok = nbr_idx(i, k) >= -1 && nbr_idx(i, k) < n;
    }
    for (Eigen::Index c = 0; c < np && ok; ++c) ok = pos_[nbr_idx(rows_[c], 0)] >= 0;
    compact_ = ok;
  }
  if (!compact_) return forward_rows(obs, nbr_idx, nbr_w);
  // Minibatches pad the compact batch to a multiple of 128 rows (absent rows), so that its size,
  // and that of the layers' buffers, changes less often from one minibatch to the next. The size
  // depends on this batch only: the rounding of the products depends on where a row falls in
  // its panel, and a result must not depend on earlier batches (resume equals uninterrupted).
  const Eigen::Index quantum = n >= 1024 ? 128 : 1;
  const Eigen::Index cap =
      std::max<Eigen::Index>(1, std::min(n, (np + quantum - 1) / quantum * quantum));
  if (cobs_.rows() != cap || cobs_.cols() != obs.cols() || cidx_.cols() != kk) {
    cobs_.resize(cap, obs.cols());
    cidx_.resize(cap, kk);
    cw_.resize(cap, kk);
  }
  for (Eigen::Index c = 0; c < np; ++c) {
    const Eigen::Index i = rows_[c];
    cobs_.row(c) = obs.row(i);
    for (Eigen::Index k = 0; k < kk; ++k) {
      const int j = nbr_idx(i, k);
      const int cj = j >= 0 ? pos_[j] : -1;
      cidx_(c, k) = cj;
      cw_(c, k) = cj >= 0 ? nbr_w(i, k) : 0.0f;
    }
  }
  cobs_.bottomRows(cap - np).setZero();
  cidx_.bottomRows(cap - np).setConstant(-1);
  cw_.bottomRows(cap - np).setZero();
  const Mat& packed = forward_rows(cobs_, cidx_, cw_);
  full_out_.setZero(n, out_dim_);
  for (Eigen::Index c = 0; c < np; ++c) full_out_.row(rows_[c]) = packed.row(c);
  return full_out_;
}

void CavgTrunk::backward(const Eigen::Ref<const Mat>& d_out) {
  if (!compact_) {
    backward_rows(d_out);
    return;
  }
  eigen_assert(d_out.rows() == full_out_.rows() && d_out.cols() == out_dim_);
  const Eigen::Index np = static_cast<Eigen::Index>(rows_.size());
  cd_out_.resize(cobs_.rows(), out_dim_);
  for (Eigen::Index c = 0; c < np; ++c) cd_out_.row(c) = d_out.row(rows_[c]);
  cd_out_.bottomRows(cd_out_.rows() - np).setZero();
  backward_rows(cd_out_);
}

const Mat& CavgTrunk::forward_rows(const Eigen::Ref<const Mat>& obs,
                                   const Eigen::Ref<const MatI>& nbr_idx,
                                   const Eigen::Ref<const Mat>& nbr_w) {
  const Eigen::Index n = obs.rows();
  present_.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) present_(i) = nbr_idx(i, 0) >= 0 ? 1.0f : 0.0f;
  e0_.resize(n, settings_.encoder_hidden);
  apply_activation(Activation::kRelu, enc0_.forward(obs), e0_);
  e1_.resize(n, settings_.encoder_out);
  apply_activation(Activation::kRelu, enc1_.forward(e0_), e1_);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (present_(i) == 0.0f) e1_.row(i).setZero();
  }
  const Mat& g = gcn_.forward(e1_, nbr_idx, nbr_w);
  out_.resize(n, out_dim_);
  out_.leftCols(settings_.encoder_out) = e1_;
  out_.middleCols(settings_.encoder_out, settings_.gcn_out) = g;
  if (att_) out_.rightCols(settings_.attention_out) = att_->forward(g, nbr_idx);
  return out_;
}

void CavgTrunk::backward_rows(const Eigen::Ref<const Mat>& d_out) {
  const Eigen::Index n = out_.rows();
  const int eo = settings_.encoder_out, go = settings_.gcn_out;
  eigen_assert(d_out.rows() == n && d_out.cols() == out_dim_);
  d_g_.resize(n, go);
  d_g_ = d_out.middleCols(eo, go);
  if (att_) d_g_ += att_->backward(d_out.rightCols(settings_.attention_out));
  d_e1_.resize(n, eo);
  d_e1_ = d_out.leftCols(eo);
  d_e1_ += gcn_.backward(d_g_);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (present_(i) == 0.0f) d_e1_.row(i).setZero();
  }
  activation_backward(Activation::kRelu, e1_, d_e1_, d_e1_);
  d_e0_.resize(n, settings_.encoder_hidden);
  activation_backward(Activation::kRelu, e0_, enc1_.backward(d_e1_), d_e0_);
  enc0_.backward(d_e0_, /*need_dx=*/false);
}

void CavgTrunk::bind_params(ParamStore& store) {
  enc0_.bind_params(store);
  enc1_.bind_params(store);
  gcn_.bind_params(store);
  if (att_) att_->bind_params(store);
}

std::string CavgTrunk::architecture() const {
  const CavgTrunkSettings& s = settings_;
  return "cavg_trunk(obs=" + std::to_string(s.obs_dim) + ",enc=" +
         std::to_string(s.encoder_hidden) + "-" + std::to_string(s.encoder_out) +
         ",gcn=" + std::to_string(s.gcn_out) + ":" + act_name(s.gcn_activation) +
         ",heads=" + std::to_string(s.heads) + ",att=" + std::to_string(s.attention_dim) + "-" +
         std::to_string(s.attention_out) + ")";
}

double CavgTrunk::gemm_flops_per_sample() const {
  const CavgTrunkSettings& s = settings_;
  // forward 2 k n; backward dW 2 k n, dX 2 k n (not for the first layer).
  double f = 2.0 * s.obs_dim * s.encoder_hidden * 2.0;                 // enc0 fwd + dW
  f += 2.0 * s.encoder_hidden * s.encoder_out * 3.0;                   // enc1
  f += 2.0 * (2.0 * s.encoder_out) * s.gcn_out * 3.0;                  // gcn
  if (s.heads > 0) {
    f += 2.0 * s.gcn_out * (3.0 * s.attention_dim) * 3.0;              // qkv
    f += 2.0 * s.attention_dim * s.attention_out * 3.0;                // output projection
  }
  return f;
}

// ---------------------------------------------------------------------------------------------
MlpTrunk::MlpTrunk(ParamStore& store, const std::string& prefix, const MlpTrunkSettings& settings,
                   std::mt19937_64& rng)
    : settings_(settings) {
  if (settings.layers < 1) throw std::invalid_argument("MlpTrunk: layers must be >= 1");
  lin_.reserve(settings.layers);
  for (int l = 0; l < settings.layers; ++l) {
    lin_.emplace_back(store, prefix + ".l" + std::to_string(l),
                      l == 0 ? settings.in_dim : settings.hidden, settings.hidden, rng);
  }
  act_out_.resize(settings.layers);
}

namespace {
// Rows per panel of the MLP pipeline (as the layers' products, layers.cpp).
constexpr Eigen::Index kMlpPanelRows = 128;
}  // namespace

namespace {
// One layer of the MLP pipeline on one panel: out = act(in w + b) (bias written first).
template <typename In, typename Out>
void mlp_layer_panel(const In& in, const Mat& w, const Mat& b, Activation act, Out out) {
  if (kernels::use_xsmm()) {
    out.rowwise() = b.row(0);
    kernels::xsmm_gemm(out, in, w, true);
  } else if (out.cols() == 1) {  // a matrix-vector product: bias added after (as Linear)
    out.noalias() = in * w;
    out.array() += b(0, 0);
  } else {
    out.rowwise() = b.row(0);
    out.noalias() += in * w;
  }
  apply_activation(act, out, out);
}
}  // namespace

const Mat& MlpTrunk::forward(const Eigen::Ref<const Mat>& x) {
  eigen_assert(x.cols() == settings_.in_dim);
  const Eigen::Index n = x.rows();
  x_ = x;
  for (Mat& a : act_out_) a.resize(n, settings_.hidden);
  for (Eigen::Index r0 = 0; r0 < n; r0 += kMlpPanelRows) {
    const Eigen::Index m = std::min(kMlpPanelRows, n - r0);
    for (std::size_t l = 0; l < lin_.size(); ++l) {
      const Mat& w = lin_[l].weight().value;
      const Mat& b = lin_[l].bias().value;
      auto out = act_out_[l].middleRows(r0, m);
      if (l == 0) {
        mlp_layer_panel(x_.middleRows(r0, m), w, b, settings_.activation, out);
      } else {
        mlp_layer_panel(act_out_[l - 1].middleRows(r0, m), w, b, settings_.activation, out);
      }
    }
  }
  return act_out_.back();
}

void MlpTrunk::infer_linear1(const Eigen::Ref<const Mat>& x, const Mat& w, const Mat& b, Mat& y) {
  eigen_assert(x.cols() == settings_.in_dim && w.rows() == settings_.hidden && w.cols() == 1);
  const Eigen::Index n = x.rows();
  y.resize(n, 1);
  p_a_.resize(kMlpPanelRows, settings_.hidden);
  p_b_.resize(kMlpPanelRows, settings_.hidden);
  for (Eigen::Index r0 = 0; r0 < n; r0 += kMlpPanelRows) {
    const Eigen::Index m = std::min(kMlpPanelRows, n - r0);
    Mat* cur = &p_a_;
    Mat* prev = &p_b_;
    for (std::size_t l = 0; l < lin_.size(); ++l) {
      const Mat& wl = lin_[l].weight().value;
      const Mat& bl = lin_[l].bias().value;
      if (l == 0) {
        mlp_layer_panel(x.middleRows(r0, m), wl, bl, settings_.activation, cur->topRows(m));
      } else {
        mlp_layer_panel(prev->topRows(m), wl, bl, settings_.activation, cur->topRows(m));
      }
      std::swap(cur, prev);
    }
    // The matrix-vector product's rows do not depend on the other rows (as over the whole batch).
    if (kernels::use_xsmm()) {
      kernels::xsmm_gemm(y.middleRows(r0, m), prev->topRows(m), w, false);
    } else {
      y.middleRows(r0, m).noalias() = prev->topRows(m) * w;
    }
  }
  y.array() += b(0, 0);
}

Eigen::Index MlpTrunk::dx_col_multiple() {
  return Eigen::internal::gebp_traits<float, float>::nr;
}

template <typename Top>
const Mat& MlpTrunk::backward_panels(const Top& top, bool need_dx, bool param_grads,
                                     Eigen::Index dx_first_col) {
  const Eigen::Index n = x_.rows(), h = settings_.hidden;
  const Eigen::Index dx_cols = settings_.in_dim - dx_first_col;
  if (dx_first_col < 0 || dx_cols < 0 || dx_first_col % dx_col_multiple() != 0) {
    throw std::invalid_argument("MlpTrunk::backward: bad dx_first_col");
  }
  dx_.resize(need_dx ? n : 0, dx_cols);
  d_a_.resize(kMlpPanelRows, h);
  d_b_.resize(kMlpPanelRows, h);
  for (Eigen::Index r0 = 0; r0 < n; r0 += kMlpPanelRows) {
    const Eigen::Index m = std::min(kMlpPanelRows, n - r0);
    Mat* d = &d_a_;
    Mat* next = &d_b_;
    top(r0, m, d->topRows(m));
    for (std::size_t l = lin_.size(); l-- > 0;) {
      Param& w = lin_[l].weight();
      const auto dm = d->topRows(m);
      if (param_grads) {
        const auto in = l == 0 ? x_.middleRows(r0, m) : act_out_[l - 1].middleRows(r0, m);
        if (kernels::use_xsmm()) {
          for (Eigen::Index q0 = 0, q = 0; q0 < m; q0 += q) {  // depth panels of fixed sizes
            q = kernels::xsmm_panel_size(q0, m);
            kernels::xsmm_gemm(w.grad, in.middleRows(q0, q).transpose(), dm.middleRows(q0, q),
                               true);
          }
        } else {
          w.grad.noalias() += in.transpose() * dm;
        }
        lin_[l].bias().grad += dm.colwise().sum();
      }
      if (l == 0) {
        if (need_dx) {
          if (kernels::use_xsmm()) {
            kernels::xsmm_gemm(dx_.middleRows(r0, m), dm, w.value.bottomRows(dx_cols).transpose(),
                               false);
          } else {
            dx_.middleRows(r0, m).noalias() = dm * w.value.bottomRows(dx_cols).transpose();
          }
        }
        break;
      }
      auto dprev = next->topRows(m);
      if (kernels::use_xsmm()) {
        kernels::xsmm_gemm(dprev, dm, w.value.transpose(), false);
      } else {
        dprev.noalias() = dm * w.value.transpose();
      }
      activation_backward(settings_.activation, act_out_[l - 1].middleRows(r0, m), dprev, dprev);
      std::swap(d, next);
    }
  }
  return dx_;
}

const Mat& MlpTrunk::backward(const Eigen::Ref<const Mat>& d_out, bool need_dx, bool param_grads,
                              Eigen::Index dx_first_col) {
  eigen_assert(d_out.rows() == x_.rows() && d_out.cols() == settings_.hidden);
  const Mat& y = act_out_.back();
  auto top = [&](Eigen::Index r0, Eigen::Index m, Eigen::Ref<Mat> d) {
    activation_backward(settings_.activation, y.middleRows(r0, m), d_out.middleRows(r0, m), d);
  };
  return backward_panels(top, need_dx, param_grads, dx_first_col);
}

const Mat& MlpTrunk::backward_rank1(const Eigen::Ref<const Mat>& g, const Eigen::Ref<const Mat>& w,
                                    bool need_dx, bool param_grads, Eigen::Index dx_first_col) {
  eigen_assert(g.rows() == x_.rows() && g.cols() == 1);
  eigen_assert(w.rows() == settings_.hidden && w.cols() == 1);
  const Mat& y = act_out_.back();
  auto top = [&](Eigen::Index r0, Eigen::Index m, Eigen::Ref<Mat> d) {
    // Eigen's depth-1 product adds each g_r w_j onto +0, so a zero product is stored as +0.
    for (Eigen::Index j = 0; j < d.cols(); ++j) {
      const float wj = w(j, 0);
      for (Eigen::Index i = 0; i < m; ++i) {
        const float p = g(r0 + i, 0) * wj;
        d(i, j) = p == 0.0f ? 0.0f : p;
      }
    }
    activation_backward(settings_.activation, y.middleRows(r0, m), d, d);
  };
  return backward_panels(top, need_dx, param_grads, dx_first_col);
}

void MlpTrunk::bind_params(ParamStore& store) {
  for (Linear& l : lin_) l.bind_params(store);
}

double MlpTrunk::gemm_flops_per_sample(bool need_dx) const {
  double f = 0.0;
  for (std::size_t l = 0; l < lin_.size(); ++l) {
    const double kn = 2.0 * lin_[l].in_dim() * lin_[l].out_dim();
    f += kn * ((l > 0 || need_dx) ? 3.0 : 2.0);
  }
  return f;
}

std::string MlpTrunk::architecture() const {
  return "mlp_trunk(in=" + std::to_string(settings_.in_dim) + ",hidden=" +
         std::to_string(settings_.hidden) + ",layers=" + std::to_string(settings_.layers) +
         ",act=" + act_name(settings_.activation) + ")";
}

}  // namespace cavg::nn
