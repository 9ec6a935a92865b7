#include "cavg/nn/heads.hpp"

#include <cmath>
#include <stdexcept>


namespace cavg::nn {

namespace {
constexpr float kHalfLog2Pi = 0.91893853320467274f;  // 0.5 * log(2 pi)
}

GaussianHead::GaussianHead(ParamStore& store, const std::string& name, int in_dim,
                           const GaussianHeadSettings& settings, std::mt19937_64& rng)
    : settings_(settings),
      scale_(0.5f * (settings.action_max - settings.action_min)),
      offset_(0.5f * (settings.action_max + settings.action_min)),
      lin_(store, name + ".mean", in_dim, settings.action_dim, rng, settings.mean_init_gain),
      log_std_(&store.add(name + ".log_std", 1, settings.action_dim)) {
  if (!(settings.action_max > settings.action_min)) {
    throw std::invalid_argument("GaussianHead: action_max must exceed action_min");
  }
  log_std_->value.setConstant(settings.init_log_std);
}

const Mat& GaussianHead::forward(const Eigen::Ref<const Mat>& x) {
  const Mat& pre = lin_.forward(x);
  t_.resize(pre.rows(), pre.cols());
  t_ = pre.array().tanh().matrix();
  mean_.resize(pre.rows(), pre.cols());
  mean_ = (scale_ * t_.array() + offset_).matrix();
  return mean_;
}

void GaussianHead::log_prob(const Eigen::Ref<const Mat>& actions, Eigen::Ref<Mat> log_prob,
                            const Mat* mask) const {
  eigen_assert(actions.rows() == mean_.rows() && actions.cols() == mean_.cols());
  eigen_assert(log_prob.rows() == mean_.rows() && log_prob.cols() == 1);
  const Eigen::Index ad = mean_.cols();
  for (Eigen::Index i = 0; i < mean_.rows(); ++i) log_prob(i, 0) = 0.0f;
  for (Eigen::Index d = 0; d < ad; ++d) {
    const float ls = log_std_->value(0, d);
    const float inv_std = std::exp(-ls);
    for (Eigen::Index i = 0; i < mean_.rows(); ++i) {
      if (mask != nullptr && (*mask)(i, d) < 0.5f) continue;
      const float z = (actions(i, d) - mean_(i, d)) * inv_std;
      log_prob(i, 0) += -0.5f * z * z - ls - kHalfLog2Pi;
    }
  }
}

float GaussianHead::entropy() const {
  return static_cast<float>(log_std_->value.size()) * (0.5f + kHalfLog2Pi) +
         log_std_->value.sum();
}

void GaussianHead::sample(std::mt19937_64& rng, Eigen::Ref<Mat> actions,
                          TemporalNoise* noise) const {
  eigen_assert(actions.rows() == mean_.rows() && actions.cols() == mean_.cols());
  const Eigen::Index ad = mean_.cols();
  for (Eigen::Index i = 0; i < mean_.rows(); ++i) {
    for (Eigen::Index d = 0; d < ad; ++d) {
      const float z = noise != nullptr ? noise->next(rng, static_cast<std::size_t>(i * ad + d))
                                       : standard_normal(rng);
      actions(i, d) = mean_(i, d) + std::exp(log_std_->value(0, d)) * z;
    }
  }
}

void GaussianHead::masked_entropy(const Eigen::Ref<const Mat>& mask,
                                  Eigen::Ref<Mat> entropy) const {
  for (Eigen::Index i = 0; i < mask.rows(); ++i) {
    float h = 0.0f;
    for (Eigen::Index d = 0; d < mask.cols(); ++d)
      h += mask(i, d) * (0.5f + kHalfLog2Pi + log_std_->value(0, d));
    entropy(i, 0) = h;
  }
}

const Mat& GaussianHead::masked_backward(const Eigen::Ref<const Mat>& actions,
                                         const Eigen::Ref<const Mat>& mask,
                                         const Eigen::Ref<const Mat>& d_log_prob,
                                         const Eigen::Ref<const Mat>& d_entropy, bool need_dx) {
  const Eigen::Index n = mean_.rows(), ad = mean_.cols();
  eigen_assert(actions.rows() == n && mask.rows() == n && d_log_prob.rows() == n);
  d_mean_.resize(n, ad);
  RowVec d_ls = RowVec::Zero(ad);
  for (Eigen::Index d = 0; d < ad; ++d) {
    const float inv_var = std::exp(-2.0f * log_std_->value(0, d));
    for (Eigen::Index i = 0; i < n; ++i) {
      const float m = mask(i, d);
      const float diff = actions(i, d) - mean_(i, d);
      d_mean_(i, d) = m * d_log_prob(i, 0) * diff * inv_var;
      d_ls(d) += m * (d_log_prob(i, 0) * (diff * diff * inv_var - 1.0f) + d_entropy(i, 0));
    }
  }
  add_log_std_grad(d_ls);
  return backward_mean(d_mean_, need_dx);
}

const Mat& GaussianHead::backward(const Eigen::Ref<const Mat>& actions,
                                  const Eigen::Ref<const Mat>& d_log_prob, float d_entropy_sum,
                                  bool need_dx) {
  const Eigen::Index n = mean_.rows(), ad = mean_.cols();
  eigen_assert(actions.rows() == n && actions.cols() == ad && d_log_prob.rows() == n);
  d_mean_.resize(n, ad);
  RowVec d_ls(ad);
  for (Eigen::Index d = 0; d < ad; ++d) {
    const float inv_var = std::exp(-2.0f * log_std_->value(0, d));
    double acc = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const float diff = actions(i, d) - mean_(i, d);
      const float g = d_log_prob(i, 0);
      d_mean_(i, d) = g * diff * inv_var;                    // d logp / d mean = diff / var
      acc += static_cast<double>(g) * (diff * diff * inv_var - 1.0f);  // d logp / d log_std
    }
    d_ls(d) = static_cast<float>(acc) + d_entropy_sum;  // d entropy / d log_std = 1
  }
  add_log_std_grad(d_ls);
  return backward_mean(d_mean_, need_dx);
}

const Mat& GaussianHead::backward_mean(const Eigen::Ref<const Mat>& d_mean, bool need_dx) {
  d_pre_.resize(d_mean.rows(), d_mean.cols());
  d_pre_ = (d_mean.array() * scale_ * (1.0f - t_.array().square())).matrix();
  return lin_.backward(d_pre_, need_dx);
}

void GaussianHead::add_log_std_grad(const Eigen::Ref<const RowVec>& d_log_std) {
  log_std_->grad.row(0) += d_log_std;
}

ValueHead::ValueHead(ParamStore& store, const std::string& name, int in_dim,
                     std::mt19937_64& rng, float init_gain)
    : lin_(store, name, in_dim, 1, rng, init_gain) {}

}  // namespace cavg::nn
