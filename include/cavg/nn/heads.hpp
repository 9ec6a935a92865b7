// Output heads: the Gaussian policy head (state-independent log-std) and the value head.
#pragma once

#include <random>
#include <string>

#include "cavg/nn/layers.hpp"
#include "cavg/nn/noise.hpp"

namespace cavg::nn {

struct GaussianHeadSettings {
  int action_dim = 1;
  float action_min = -1.0f;  // lower action bound (same for every dimension), e.g. a_dec (m/s^2)
  float action_max = 1.0f;   // upper action bound, e.g. a_acc (m/s^2); > action_min
  float init_log_std = 0.0f; // initial value of every log-std entry
  float mean_init_gain = 0.01f;  // gain of the mean layer's weight init (small: near-centre mean)
};

/// mean = scale * tanh(x W + b) + offset with scale = (max - min) / 2, offset = (max + min) / 2,
/// so the mean lies in [action_min, action_max]; log_std is a state-independent parameter
/// "<name>.log_std" (1 x action_dim). Other parameters "<name>.mean.w", "<name>.mean.b".
/// log_prob and entropy are summed over action dimensions (diagonal Gaussian, unclipped sample).
class GaussianHead {
 public:
  GaussianHead(ParamStore& store, const std::string& name, int in_dim,
               const GaussianHeadSettings& settings, std::mt19937_64& rng);
  /// x (N x in_dim) -> mean (N x action_dim).
  const Mat& forward(const Eigen::Ref<const Mat>& x);
  /// Mean of the last forward.
  const Mat& mean() const { return mean_; }
  /// Current log-std (1 x action_dim) and std.
  RowVec log_std() const { return log_std_->value.row(0); }
  /// log N(actions | mean, std^2), per row: actions (N x action_dim) -> log_prob (N x 1). With
  /// `mask` (N x action_dim), the sum runs over the dimensions whose mask is >= 0.5 only (a
  /// centralised policy's dimensions are agent slots, of which only the alive ones count).
  void log_prob(const Eigen::Ref<const Mat>& actions, Eigen::Ref<Mat> log_prob,
                const Mat* mask = nullptr) const;
  /// Entropy of one row's distribution (the same for every row): sum_d (0.5 log(2 pi e) + log_std_d).
  float entropy() const;
  /// The masked entropy, per row: sum_d mask(i, d) * (0.5 log(2 pi e) + log_std_d) (N x 1).
  void masked_entropy(const Eigen::Ref<const Mat>& mask, Eigen::Ref<Mat> entropy) const;
  /// Draws actions = mean + std * z, z ~ N(0, 1) from `rng` (row-major draw order), unclipped;
  /// with `noise`, z is its next draw of entry (row * action_dim + d) (anti-correlated in time).
  /// log_prob() stays the per-step Gaussian's: the noise process is exogenous to the policy.
  void sample(std::mt19937_64& rng, Eigen::Ref<Mat> actions, TemporalNoise* noise = nullptr) const;
  /// Backward from d(loss)/d(log_prob) (N x 1, at the given actions) and d(loss)/d(entropy)
  /// summed over rows (a scalar; e.g. -c_ent for a loss -c_ent * mean_i(entropy_i) gives
  /// d_entropy_sum = -c_ent). Adds gradients of W, b and log_std; returns dx (N x in_dim).
  const Mat& backward(const Eigen::Ref<const Mat>& actions, const Eigen::Ref<const Mat>& d_log_prob,
                      float d_entropy_sum, bool need_dx = true);
  /// Backward of the masked log_prob() and masked_entropy() from d(loss)/d(log_prob) and
  /// d(loss)/d(entropy), both per row (N x 1): a masked dimension receives no gradient. Adds
  /// gradients of W, b and log_std; returns dx.
  const Mat& masked_backward(const Eigen::Ref<const Mat>& actions, const Eigen::Ref<const Mat>& mask,
                             const Eigen::Ref<const Mat>& d_log_prob,
                             const Eigen::Ref<const Mat>& d_entropy, bool need_dx = true);
  /// Lower-level backward from d(loss)/d(mean) (N x action_dim); returns dx.
  const Mat& backward_mean(const Eigen::Ref<const Mat>& d_mean, bool need_dx = true);
  /// Adds d(loss)/d(log_std) (1 x action_dim) to the log_std gradient.
  void add_log_std_grad(const Eigen::Ref<const RowVec>& d_log_std);
  int action_dim() const { return settings_.action_dim; }
  /// Re-points the head at the same-named parameters of `store` (see Linear::bind_params).
  void bind_params(ParamStore& store) {
    lin_.bind_params(store);
    log_std_ = &store.same_as(*log_std_);
  }

 private:
  GaussianHeadSettings settings_;
  float scale_, offset_;
  Linear lin_;
  Param* log_std_;
  Mat t_;     // tanh(x W + b)
  Mat mean_, d_mean_, d_pre_;
};

/// V(x) = x W + b, (N x in_dim) -> (N x 1). Parameters "<name>.w", "<name>.b".
class ValueHead {
 public:
  ValueHead(ParamStore& store, const std::string& name, int in_dim, std::mt19937_64& rng,
            float init_gain = 1.0f);
  const Mat& forward(const Eigen::Ref<const Mat>& x) { return lin_.forward(x); }
  /// dv (N x 1) -> dx (N x in_dim).
  const Mat& backward(const Eigen::Ref<const Mat>& dv, bool need_dx = true) {
    return lin_.backward(dv, need_dx);
  }
  /// Re-points the head at the same-named parameters of `store` (see Linear::bind_params).
  void bind_params(ParamStore& store) { lin_.bind_params(store); }

 private:
  Linear lin_;
};

}  // namespace cavg::nn
