// GCC 12.2 false positive (-Wmaybe-uninitialized on _mm512_undefined_ps inside Eigen's AVX-512
// kernels, fixed in GCC 12.3). It must be silenced before Eigen is included.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include "cavg/nn/layers.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>


namespace cavg::nn {

namespace {

void init_weight(Param& p, int fan_in, float gain, std::mt19937_64& rng) {
  fill_uniform(p.value, gain / std::sqrt(static_cast<float>(fan_in)), rng);
}

// Marks valid slots: present row i, index in range, naming a present row. Fills `idx` (invalid
// slots -> -1) and `present` (1/0 per row). Throws std::invalid_argument on an out-of-range index.
void resolve_slots(const Eigen::Ref<const MatI>& nbr_idx, MatI& idx, Eigen::VectorXf& present,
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

void zero_absent_rows(Mat& m, const Eigen::VectorXf& present) {
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    if (present(i) == 0.0f) m.row(i).setZero();
  }
}

}  // namespace

void apply_activation(Activation act, const Eigen::Ref<const Mat>& pre, Eigen::Ref<Mat> out) {
  switch (act) {
    case Activation::kIdentity:
      if (out.data() != pre.data()) out = pre;
      break;
    case Activation::kRelu:
      out = pre.cwiseMax(0.0f);
      break;
    case Activation::kTanh:
      out = pre.array().tanh().matrix();
      break;
  }
}

void activation_backward(Activation act, const Eigen::Ref<const Mat>& out,
                         const Eigen::Ref<const Mat>& dy, Eigen::Ref<Mat> dx) {
  switch (act) {
    case Activation::kIdentity:
      if (dx.data() != dy.data()) dx = dy;
      break;
    case Activation::kRelu:
      dx = (out.array() > 0.0f).select(dy, 0.0f);
      break;
    case Activation::kTanh:
      dx = (dy.array() * (1.0f - out.array().square())).matrix();
      break;
  }
}

// ---------------------------------------------------------------------------------------------
Linear::Linear(ParamStore& store, const std::string& name, int in_dim, int out_dim,
               std::mt19937_64& rng, float init_gain)
    : in_dim_(in_dim),
      out_dim_(out_dim),
      w_(&store.add(name + ".w", in_dim, out_dim)),
      b_(&store.add(name + ".b", 1, out_dim)) {
  init_weight(*w_, in_dim, init_gain, rng);
}

const Mat& Linear::forward(const Eigen::Ref<const Mat>& x) {
  eigen_assert(x.cols() == in_dim_);
  x_ = x;
  y_.resize(x.rows(), out_dim_);
  y_.noalias() = x_ * w_->value;
  y_.rowwise() += b_->value.row(0);
  return y_;
}

const Mat& Linear::backward(const Eigen::Ref<const Mat>& dy, bool need_dx) {
  eigen_assert(dy.rows() == x_.rows() && dy.cols() == out_dim_);
  w_->grad.noalias() += x_.transpose() * dy;
  b_->grad += dy.colwise().sum();
  if (need_dx) {
    dx_.resize(dy.rows(), in_dim_);
    dx_.noalias() = dy * w_->value.transpose();
  } else {
    dx_.resize(0, in_dim_);
  }
  return dx_;
}

// ---------------------------------------------------------------------------------------------
const Mat& ActivationLayer::forward(const Eigen::Ref<const Mat>& x) {
  y_.resize(x.rows(), x.cols());
  apply_activation(act_, x, y_);
  return y_;
}

const Mat& ActivationLayer::backward(const Eigen::Ref<const Mat>& dy) {
  dx_.resize(dy.rows(), dy.cols());
  activation_backward(act_, y_, dy, dx_);
  return dx_;
}

// ---------------------------------------------------------------------------------------------
GraphConv::GraphConv(ParamStore& store, const std::string& name, int in_dim, int out_dim,
                     Activation act, std::mt19937_64& rng)
    : in_dim_(in_dim),
      out_dim_(out_dim),
      act_(act),
      w_(&store.add(name + ".w", 2 * in_dim, out_dim)),
      b_(&store.add(name + ".b", 1, out_dim)) {
  init_weight(*w_, 2 * in_dim, 1.0f, rng);
}

const Mat& GraphConv::forward(const Eigen::Ref<const Mat>& h, const Eigen::Ref<const MatI>& nbr_idx,
                              const Eigen::Ref<const Mat>& nbr_w) {
  const Eigen::Index n = h.rows(), kk = nbr_idx.cols(), d = in_dim_;
  if (h.cols() != d || nbr_idx.rows() != n || nbr_w.rows() != n || nbr_w.cols() != kk) {
    throw std::invalid_argument("GraphConv::forward: shape mismatch");
  }
  resolve_slots(nbr_idx, idx_, present_, "GraphConv::forward");
  w_slot_.resize(n, kk);
  for (Eigen::Index k = 0; k < kk; ++k) {
    for (Eigen::Index i = 0; i < n; ++i) w_slot_(i, k) = idx_(i, k) >= 0 ? nbr_w(i, k) : 0.0f;
  }
  inv_deg_.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const float deg = w_slot_.row(i).sum();
    inv_deg_(i) = std::abs(deg) > 1e-12f ? 1.0f / deg : 0.0f;
  }
  hr_ = h;
  z_.resize(n, 2 * d);
  for (Eigen::Index i = 0; i < n; ++i) {
    float* zi = z_.data() + i * 2 * d;
    for (Eigen::Index t = 0; t < d; ++t) zi[t] = 0.0f;
    for (Eigen::Index k = 0; k < kk; ++k) {
      const int j = idx_(i, k);
      if (j < 0) continue;
      const float w = w_slot_(i, k);
      const float* hj = hr_.data() + j * d;
      for (Eigen::Index t = 0; t < d; ++t) zi[t] += w * hj[t];
    }
    const float inv = inv_deg_(i);
    for (Eigen::Index t = 0; t < d; ++t) zi[d + t] = zi[t] * inv;
  }
  out_.resize(n, out_dim_);
  out_.noalias() = z_ * w_->value;
  out_.rowwise() += b_->value.row(0);
  apply_activation(act_, out_, out_);
  zero_absent_rows(out_, present_);
  return out_;
}

const Mat& GraphConv::backward(const Eigen::Ref<const Mat>& dy, bool need_dh) {
  const Eigen::Index n = out_.rows(), kk = idx_.cols(), d = in_dim_;
  eigen_assert(dy.rows() == n && dy.cols() == out_dim_);
  dpre_.resize(n, out_dim_);
  activation_backward(act_, out_, dy, dpre_);
  zero_absent_rows(dpre_, present_);
  w_->grad.noalias() += z_.transpose() * dpre_;
  b_->grad += dpre_.colwise().sum();
  if (!need_dh) {
    dh_.resize(0, d);
    return dh_;
  }
  dz_.resize(n, 2 * d);
  dz_.noalias() = dpre_ * w_->value.transpose();
  dhr_.setZero(n, d);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (present_(i) == 0.0f) continue;
    float* ds = dz_.data() + i * 2 * d;  // first d entries become dS_i
    const float inv = inv_deg_(i);
    for (Eigen::Index t = 0; t < d; ++t) ds[t] += inv * ds[d + t];
    for (Eigen::Index k = 0; k < kk; ++k) {
      const int j = idx_(i, k);
      if (j < 0) continue;
      const float w = w_slot_(i, k);
      float* dhj = dhr_.data() + j * d;
      for (Eigen::Index t = 0; t < d; ++t) dhj[t] += w * ds[t];
    }
  }
  dh_ = dhr_;
  return dh_;
}

// ---------------------------------------------------------------------------------------------
MultiHeadAttention::MultiHeadAttention(ParamStore& store, const std::string& name, int in_dim,
                                       int model_dim, int heads, int out_dim,
                                       std::mt19937_64& rng)
    : in_dim_(in_dim),
      model_dim_(model_dim),
      heads_(heads),
      head_dim_(heads > 0 ? model_dim / heads : 0),
      out_dim_(out_dim) {
  if (heads < 1 || model_dim < 1 || model_dim % heads != 0) {
    throw std::invalid_argument("MultiHeadAttention: need heads >= 1 dividing model_dim (heads=" +
                                std::to_string(heads) + ", model_dim=" +
                                std::to_string(model_dim) + ")");
  }
  wqkv_ = &store.add(name + ".qkv.w", in_dim, 3 * model_dim);
  wo_ = &store.add(name + ".o.w", model_dim, out_dim);
  bo_ = &store.add(name + ".o.b", 1, out_dim);
  init_weight(*wqkv_, in_dim, 1.0f, rng);
  init_weight(*wo_, model_dim, 1.0f, rng);
}

const Mat& MultiHeadAttention::forward(const Eigen::Ref<const Mat>& h,
                                       const Eigen::Ref<const MatI>& nbr_idx) {
  const Eigen::Index n = h.rows(), kk = nbr_idx.cols();
  const Eigen::Index a = model_dim_, nh = heads_, hd = head_dim_, row = 3 * a;
  if (h.cols() != in_dim_ || nbr_idx.rows() != n) {
    throw std::invalid_argument("MultiHeadAttention::forward: shape mismatch");
  }
  resolve_slots(nbr_idx, idx_, present_, "MultiHeadAttention::forward");
  h_ = h;
  qkv_.resize(n, row);
  qkv_.noalias() = h_ * wqkv_->value;
  phi_.setZero(n, kk * nh);
  o_.setZero(n, a);
  tmp_a_.resize(a);
  const float scale = 1.0f / std::sqrt(static_cast<float>(hd));
  float* tmp = tmp_a_.data();
  for (Eigen::Index i = 0; i < n; ++i) {
    if (present_(i) == 0.0f) continue;
    const float* qi = qkv_.data() + i * row;
    float* phi = phi_.data() + i * kk * nh;
    for (Eigen::Index k = 0; k < kk; ++k) {
      const int j = idx_(i, k);
      if (j < 0) continue;
      const float* kj = qkv_.data() + j * row + a;
      for (Eigen::Index t = 0; t < a; ++t) tmp[t] = qi[t] * kj[t];
      for (Eigen::Index hh = 0; hh < nh; ++hh) {
        float s = 0.0f;
        for (Eigen::Index t = 0; t < hd; ++t) s += tmp[hh * hd + t];
        phi[k * nh + hh] = s * scale;
      }
    }
    for (Eigen::Index hh = 0; hh < nh; ++hh) {
      float mx = -std::numeric_limits<float>::infinity();
      for (Eigen::Index k = 0; k < kk; ++k) {
        if (idx_(i, k) >= 0) mx = std::max(mx, phi[k * nh + hh]);
      }
      float sum = 0.0f;
      for (Eigen::Index k = 0; k < kk; ++k) {
        if (idx_(i, k) < 0) continue;
        const float e = std::exp(phi[k * nh + hh] - mx);
        phi[k * nh + hh] = e;
        sum += e;
      }
      const float inv = 1.0f / sum;
      for (Eigen::Index k = 0; k < kk; ++k) {
        if (idx_(i, k) >= 0) phi[k * nh + hh] *= inv;
      }
    }
    float* oi = o_.data() + i * a;
    for (Eigen::Index k = 0; k < kk; ++k) {
      const int j = idx_(i, k);
      if (j < 0) continue;
      const float* vj = qkv_.data() + j * row + 2 * a;
      for (Eigen::Index hh = 0; hh < nh; ++hh) {
        const float p = phi[k * nh + hh];
        for (Eigen::Index t = 0; t < hd; ++t) oi[hh * hd + t] += p * vj[hh * hd + t];
      }
    }
  }
  out_.resize(n, out_dim_);
  out_.noalias() = o_ * wo_->value;
  out_.rowwise() += bo_->value.row(0);
  zero_absent_rows(out_, present_);
  return out_;
}

const Mat& MultiHeadAttention::backward(const Eigen::Ref<const Mat>& dy, bool need_dh) {
  const Eigen::Index n = out_.rows(), kk = idx_.cols();
  const Eigen::Index a = model_dim_, nh = heads_, hd = head_dim_, row = 3 * a;
  eigen_assert(dy.rows() == n && dy.cols() == out_dim_);
  dy_ = dy;
  zero_absent_rows(dy_, present_);
  wo_->grad.noalias() += o_.transpose() * dy_;
  bo_->grad += dy_.colwise().sum();
  do_.resize(n, a);
  do_.noalias() = dy_ * wo_->value.transpose();
  dqkv_.setZero(n, row);
  tmp_a_.resize(a);
  tmp_b_.resize(kk * nh);
  float* tmp = tmp_a_.data();
  float* ds = tmp_b_.data();  // d(loss)/d(phi), then d(loss)/d(score) * scale
  const float scale = 1.0f / std::sqrt(static_cast<float>(hd));
  for (Eigen::Index i = 0; i < n; ++i) {
    if (present_(i) == 0.0f) continue;
    const float* qi = qkv_.data() + i * row;
    const float* doi = do_.data() + i * a;
    const float* phi = phi_.data() + i * kk * nh;
    float* dqi = dqkv_.data() + i * row;
    for (Eigen::Index k = 0; k < kk; ++k) {
      const int j = idx_(i, k);
      if (j < 0) continue;
      const float* vj = qkv_.data() + j * row + 2 * a;
      float* dvj = dqkv_.data() + j * row + 2 * a;
      for (Eigen::Index t = 0; t < a; ++t) tmp[t] = doi[t] * vj[t];
      for (Eigen::Index hh = 0; hh < nh; ++hh) {
        float s = 0.0f;
        for (Eigen::Index t = 0; t < hd; ++t) s += tmp[hh * hd + t];
        ds[k * nh + hh] = s;
        const float p = phi[k * nh + hh];
        for (Eigen::Index t = 0; t < hd; ++t) dvj[hh * hd + t] += p * doi[hh * hd + t];
      }
    }
    for (Eigen::Index hh = 0; hh < nh; ++hh) {
      float c = 0.0f;
      for (Eigen::Index k = 0; k < kk; ++k) {
        if (idx_(i, k) >= 0) c += phi[k * nh + hh] * ds[k * nh + hh];
      }
      for (Eigen::Index k = 0; k < kk; ++k) {
        if (idx_(i, k) >= 0) ds[k * nh + hh] = scale * phi[k * nh + hh] * (ds[k * nh + hh] - c);
      }
    }
    for (Eigen::Index k = 0; k < kk; ++k) {
      const int j = idx_(i, k);
      if (j < 0) continue;
      const float* kj = qkv_.data() + j * row + a;
      float* dkj = dqkv_.data() + j * row + a;
      for (Eigen::Index hh = 0; hh < nh; ++hh) {
        const float g = ds[k * nh + hh];
        for (Eigen::Index t = 0; t < hd; ++t) {
          dqi[hh * hd + t] += g * kj[hh * hd + t];
          dkj[hh * hd + t] += g * qi[hh * hd + t];
        }
      }
    }
  }
  wqkv_->grad.noalias() += h_.transpose() * dqkv_;
  if (need_dh) {
    dh_.resize(n, in_dim_);
    dh_.noalias() = dqkv_ * wqkv_->value.transpose();
  } else {
    dh_.resize(0, in_dim_);
  }
  return dh_;
}

}  // namespace cavg::nn
