// The PPO update of method.md section 3: advantage normalisation, epochs of shuffled minibatches of
// whole frames, clipped surrogate, value loss, entropy bonus, Adam, global gradient clipping.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/nn/adam.hpp"
#include "cavg/rl/parallel/grad_reducer.hpp"
#include "cavg/rl/policies/policy.hpp"
#include "cavg/rl/onpolicy/rollout.hpp"

namespace cavg::rl {

/// A value (critic) loss above this fails training like a non-finite one (RuntimeError naming the
/// update): the critic has diverged; nothing of that update is written.
constexpr double kMaxValueLoss = 1e12;


struct PpoSettings {
  int epochs = 4;
  /// Frames per minibatch (train.minibatch / rows per frame, >= 1). An epoch splits the shuffled
  /// frames into ceil(frames / minibatch_frames) minibatches of nearly equal size, each padded
  /// with empty frames to the same size.
  int minibatch_frames = 1;
  /// > 0: an epoch splits the shuffled frames into min(frames, minibatches) minibatches instead,
  /// whatever the agent count, so every method makes epochs * minibatches Adam steps per update
  /// (train.minibatches; minibatch_frames is then unused).
  int minibatches = 0;
  double clip = 0.2;  ///< epsilon
  double vf_coef = 0.5;
  double ent_coef = 0.0;
  double max_grad_norm = 0.5;  ///< <= 0: no clipping
  bool normalize_advantages = true;
  double lr = 3e-4;
  double gamma = 0.99;
  double gae_lambda = 0.95;
};

/// From the settings every method shares (lr, gamma, max_grad_norm) and the PPO section; minibatch
/// frames = max(1, round(train.minibatch / rows_per_frame)) with rows_per_frame = max_agents for
/// multi-agent policies (the matrix rows a frame occupies) and 1 for the centralised policy.
PpoSettings ppo_settings_from_config(const TrainConfig& train, const PpoConfig& ppo,
                                     int rows_per_frame);

/// Statistics of one update, averaged over every minibatch of every epoch (explained_variance is
/// of the rollout's values against its returns, before the update; lr is the rate used).
struct PpoStats {
  double policy_loss = 0, value_loss = 0, entropy = 0, approx_kl = 0, clip_frac = 0;
  double explained_variance = 0, grad_norm = 0, lr = 0;
  int minibatches = 0;  ///< Adam steps of the update (metrics.csv column adam_steps)
  /// GEMM FLOPs of the update's forward and backward passes (ActorCritic::gemm_flops summed over
  /// the minibatches; a benchmark figure, not a metrics.csv column).
  double gemm_flops = 0;
  /// Column names in metrics.csv order and the matching values.
  static std::vector<std::string> names();
  std::vector<double> values() const;
};

/// The loss of one minibatch over masked samples (n = sum(mask) > 0):
///   ratio = exp(log_prob - old_log_prob)
///   policy_loss = -(1/n) sum mask * min(ratio * adv, clip(ratio, 1-eps, 1+eps) * adv)
///   value_loss  = (1/n) sum mask * 0.5 * (value - returns)^2      (no value clipping)
///   entropy     = (1/n) sum mask * entropy_unit
///   loss = policy_loss + vf_coef * value_loss - ent_coef * entropy
/// d_* receive the gradient of `loss` w.r.t. log_prob, value, entropy (zero where mask = 0; the
/// surrogate's gradient is zero where the clipped term is the smaller, i.e. ratio > 1+eps with
/// adv > 0 or ratio < 1-eps with adv < 0). approx_kl = (1/n) sum mask ((ratio-1) - log ratio);
/// clip_frac = share of masked samples with |ratio - 1| > eps.
struct PpoLoss {
  double loss = 0, policy_loss = 0, value_loss = 0, entropy = 0, approx_kl = 0, clip_frac = 0;
};
/// The per-sample inputs of ppo_loss(), all of one length.
struct PpoLossInputs {
  Eigen::Ref<const Eigen::VectorXf> log_prob, old_log_prob, advantages, value, returns, entropy,
      mask;
};
/// The gradients ppo_loss() writes (resized to the inputs' length).
struct PpoLossGrads {
  Eigen::VectorXf d_log_prob, d_value, d_entropy;
};
PpoLoss ppo_loss(const PpoLossInputs& in, const PpoSettings& settings, PpoLossGrads& grads);

/// 1 - Var(returns - values) / Var(returns) over masked entries (0 when Var(returns) = 0).
double explained_variance(const Eigen::Ref<const RowMatXf>& values,
                          const Eigen::Ref<const RowMatXf>& returns,
                          const Eigen::Ref<const RowMatXf>& mask, int rows);

/// Owns the optimiser and the minibatch RNG of one policy.
class PpoLearner {
 public:
  /// `minibatch_seed` seeds the shuffling RNG (derive_seed(seed, kMinibatch, 0) in the trainer).
  PpoLearner(ActorCritic& policy, const PpoSettings& settings, std::uint64_t minibatch_seed);
  /// Computes advantages (GAE) in `buffer`, normalises them (mean/std over masked units of the
  /// whole rollout, when enabled) and runs the epochs. Throws cavg::RuntimeError "update <k>:
  /// non-finite <statistic>" when the loss or the gradient norm is NaN/Inf (before that minibatch's
  /// optimiser step). `update_index` (1-based) only names the update in messages.
  PpoStats update(RolloutBuffer& buffer, int update_index);

  /// Data-parallel training: with a reducer (not owned; nullptr = single process, the default),
  /// update() becomes a collective of the reducer's workers, each on its own rollout. The
  /// advantage normalisation uses the mean/std over all workers' samples; every worker runs the
  /// same number of minibatch steps (the largest per-worker count); before each Adam step the
  /// minibatch gradients and loss statistics are averaged over the workers that had samples
  /// (average_gradients), and clipping, finiteness checks and statistics use that average, so the
  /// workers' parameters stay bit-identical; explained_variance is the workers' mean. With one
  /// worker the result equals the reducer-less update bit for bit.
  void set_reducer(GradientReducer* reducer) { reducer_ = reducer; }

  nn::Adam& adam() { return adam_; }
  std::mt19937_64& rng() { return rng_; }
  const PpoSettings& settings() const { return settings_; }

 private:
  /// Loss, backward, (averaging,) clipping and Adam step of the minibatch gathered in batch_ and
  /// the *_ vectors; adds its statistics to `stats`.
  void minibatch_step(int update_index, PpoStats& stats);
  /// Normalises the rollout's advantages (update(), when settings().normalize_advantages).
  void normalize_advantages(RolloutBuffer& buffer, int frames);
  /// Minibatches per epoch of a rollout of `frames` frames (a collective with a reducer).
  int minibatch_count(int frames);
  /// One epoch of `n_mb` minibatch steps over the shuffled frames of `buffer`.
  void run_epoch(RolloutBuffer& buffer, int n_mb, int update_index, PpoStats& stats);

  ActorCritic& policy_;
  GradientReducer* reducer_ = nullptr;
  PpoSettings settings_;
  nn::Adam adam_;
  std::mt19937_64 rng_;
  FrameBatch batch_;
  EvalOutput eval_;
  std::vector<int> order_, ids_;
  Eigen::VectorXf old_lp_, adv_, ret_, mask_;
  PpoLossGrads grads_;
};

}  // namespace cavg::rl
