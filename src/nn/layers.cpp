// Linear, ActivationLayer and GraphConv (MultiHeadAttention: attention.cpp).
#include "cavg/nn/layers.hpp"

#include <cmath>
#include <stdexcept>

#include "nn/layer_kernels.hpp"

namespace cavg::nn {

using namespace kernels;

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

void Linear::bind_params(ParamStore& store) {
  w_ = &store.same_as(*w_);
  b_ = &store.same_as(*b_);
}

const Mat& Linear::forward(const Eigen::Ref<const Mat>& x) {
  eigen_assert(x.cols() == in_dim_);
  x_ = x;
  y_.resize(x.rows(), out_dim_);
  gemm_rows_bias(y_, x_, w_->value, b_->value);
  return y_;
}

const Mat& Linear::backward(const Eigen::Ref<const Mat>& dy, bool need_dx) {
  eigen_assert(dy.rows() == x_.rows() && dy.cols() == out_dim_);
  gemm_at_b_acc(w_->grad, x_, dy);
  b_->grad += dy.colwise().sum();
  if (need_dx) {
    dx_.resize(dy.rows(), in_dim_);
    gemm_rows(dx_, dy, w_->value.transpose(), false);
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

void GraphConv::bind_params(ParamStore& store) {
  w_ = &store.same_as(*w_);
  b_ = &store.same_as(*b_);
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
  gemm_rows_bias(out_, z_, w_->value, b_->value);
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
  gemm_at_b_acc(w_->grad, z_, dpre_);
  b_->grad += dpre_.colwise().sum();
  if (!need_dh) {
    dh_.resize(0, d);
    return dh_;
  }
  dz_.resize(n, 2 * d);
  gemm_rows(dz_, dpre_, w_->value.transpose(), false);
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

}  // namespace cavg::nn
