#include "cavg/rl/onpolicy/ppo.hpp"


#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>

#include "cavg/common/error.hpp"

namespace cavg::rl {

PpoSettings ppo_settings_from_config(const TrainConfig& train, const PpoConfig& ppo,
                                     int rows_per_frame) {
  PpoSettings s;
  s.epochs = ppo.epochs;
  s.minibatches = ppo.minibatches;
  s.minibatch_frames = std::max(1, static_cast<int>(std::lround(static_cast<double>(ppo.minibatch) /
                                                                std::max(1, rows_per_frame))));
  s.clip = ppo.clip;
  s.vf_coef = ppo.vf_coef;
  s.ent_coef = ppo.ent_coef;
  s.max_grad_norm = train.max_grad_norm;
  s.normalize_advantages = ppo.normalize_advantages;
  s.lr = train.lr;
  s.gamma = train.gamma;
  s.gae_lambda = ppo.gae_lambda;
  return s;
}

std::vector<std::string> PpoStats::names() {
  return {"policy_loss", "value_loss",         "entropy",   "approx_kl",
          "clip_frac",   "explained_variance", "grad_norm", "lr",
          "adam_steps"};
}

std::vector<double> PpoStats::values() const {
  return {policy_loss, value_loss,         entropy,   approx_kl,
          clip_frac,   explained_variance, grad_norm, lr,
          static_cast<double>(minibatches)};
}

PpoLoss ppo_loss(const PpoLossInputs& in, const PpoSettings& s, PpoLossGrads& grads) {
  const auto& log_prob = in.log_prob;
  const auto& old_log_prob = in.old_log_prob;
  const auto& advantages = in.advantages;
  const auto& value = in.value;
  const auto& returns = in.returns;
  const auto& entropy = in.entropy;
  const auto& mask = in.mask;
  Eigen::VectorXf& d_log_prob = grads.d_log_prob;
  Eigen::VectorXf& d_value = grads.d_value;
  Eigen::VectorXf& d_entropy = grads.d_entropy;
  const Eigen::Index n = log_prob.size();
  d_log_prob.setZero(n);
  d_value.setZero(n);
  d_entropy.setZero(n);
  PpoLoss out;
  double count = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) count += mask(i) > 0.5f ? 1.0 : 0.0;
  if (count == 0.0) return out;
  const double inv_n = 1.0 / count, lo = 1.0 - s.clip, hi = 1.0 + s.clip;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (mask(i) < 0.5f) continue;
    const double log_ratio = static_cast<double>(log_prob(i)) - old_log_prob(i);
    const double ratio = std::exp(log_ratio);
    const double adv = advantages(i);
    const double clipped = std::clamp(ratio, lo, hi);
    const double unclipped_term = ratio * adv, clipped_term = clipped * adv;
    if (unclipped_term <= clipped_term) {
      out.policy_loss -= unclipped_term * inv_n;
      // d(-ratio * adv / n)/d log_prob = -ratio * adv / n
      d_log_prob(i) = static_cast<float>(-ratio * adv * inv_n);
    } else {
      out.policy_loss -= clipped_term * inv_n;  // constant in log_prob: zero gradient
    }
    const double err = static_cast<double>(value(i)) - returns(i);
    out.value_loss += 0.5 * err * err * inv_n;
    d_value(i) = static_cast<float>(s.vf_coef * err * inv_n);
    out.entropy += entropy(i) * inv_n;
    d_entropy(i) = static_cast<float>(-s.ent_coef * inv_n);
    out.approx_kl += ((ratio - 1.0) - log_ratio) * inv_n;
    if (std::abs(ratio - 1.0) > s.clip) out.clip_frac += inv_n;
  }
  out.loss = out.policy_loss + s.vf_coef * out.value_loss - s.ent_coef * out.entropy;
  return out;
}

double explained_variance(const Eigen::Ref<const RowMatXf>& values,
                          const Eigen::Ref<const RowMatXf>& returns,
                          const Eigen::Ref<const RowMatXf>& mask, int rows) {
  double n = 0, sr = 0, srr = 0, sd = 0, sdd = 0;
  for (int t = 0; t < rows; ++t) {
    for (Eigen::Index u = 0; u < values.cols(); ++u) {
      if (mask(t, u) < 0.5f) continue;
      const double r = returns(t, u), d = r - values(t, u);
      n += 1;
      sr += r;
      srr += r * r;
      sd += d;
      sdd += d * d;
    }
  }
  if (n < 2) return 0.0;
  const double var_r = srr / n - (sr / n) * (sr / n);
  const double var_d = sdd / n - (sd / n) * (sd / n);
  if (!(var_r > 1e-12)) return 0.0;
  return 1.0 - var_d / var_r;
}

PpoLearner::PpoLearner(ActorCritic& policy, const PpoSettings& settings,
                       std::uint64_t minibatch_seed)
    : policy_(policy),
      settings_(settings),
      adam_(policy.params(), nn::AdamSettings{static_cast<float>(settings.lr)}),
      rng_(minibatch_seed) {}

namespace {

void check_finite(double v, int update, const char* what) {
  if (!std::isfinite(v)) {
    throw RuntimeError("update " + std::to_string(update) + ": non-finite " + what + " (" +
                       std::to_string(v) + ")");
  }
}

// A value loss this large means the critic diverged (or the returns are on an absurd scale):
// training fails before the optimiser step, like a non-finite loss.
void check_value_loss(double v, int update) {
  check_finite(v, update, "value_loss");
  if (std::fabs(v) > kMaxValueLoss) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "update %d: value_loss %.3g exceeds %.0e: training diverged (lower train.lr or "
                  "train.reward_scale)",
                  update, v, kMaxValueLoss);
    throw RuntimeError(buf);
  }
}

// Which inputs of a non-finite policy loss are non-finite, counted over the present samples
// (for the error message: a NaN from the env, the acting pass or the current policy).
std::string nonfinite_inputs(const PpoLossInputs& in) {
  int lp = 0, old = 0, adv = 0, present = 0;
  for (Eigen::Index i = 0; i < in.log_prob.size(); ++i) {
    if (in.mask(i) < 0.5f) continue;
    ++present;
    lp += !std::isfinite(in.log_prob(i));
    old += !std::isfinite(in.old_log_prob(i));
    adv += !std::isfinite(in.advantages(i));
  }
  return "; of the minibatch's " + std::to_string(present) + " samples, " + std::to_string(lp) +
         " have a non-finite log-probability under the current policy, " + std::to_string(old) +
         " under the acting policy, " + std::to_string(adv) + " a non-finite advantage";
}

}  // namespace

void PpoLearner::minibatch_step(int update_index, PpoStats& stats) {
  nn::ParamStore& params = policy_.params();
  const bool have_data = mask_.sum() >= 0.5f;  // some agent present in these frames
  if (!have_data && !reducer_) return;
  PpoLoss loss;
  if (have_data) {
    policy_.evaluate(batch_, eval_);
    loss = ppo_loss({eval_.log_prob, old_lp_, adv_, eval_.value, ret_, eval_.entropy, mask_},
                    settings_, grads_);
    stats.gemm_flops += policy_.gemm_flops(batch_);
    if (!std::isfinite(loss.policy_loss))
      throw RuntimeError("update " + std::to_string(update_index) + ": non-finite policy_loss (" +
                         std::to_string(loss.policy_loss) + ")" +
                         nonfinite_inputs({eval_.log_prob, old_lp_, adv_, eval_.value, ret_,
                                           eval_.entropy, mask_}));
  }
  if (reducer_) {
    // Every worker backpropagates its own minibatch, then all average the gradients and the loss
    // statistics (over the workers that had data): the clipping, the finiteness checks and the
    // Adam step below all see the same averaged values, so parameters stay bit-identical.
    params.zero_grad();
    if (have_data) policy_.backward(batch_, grads_.d_log_prob, grads_.d_value, grads_.d_entropy);
    std::vector<double> ls = {loss.policy_loss, loss.value_loss, loss.entropy, loss.approx_kl,
                              loss.clip_frac};
    if (average_gradients(*reducer_, params, ls, have_data) == 0) return;
    loss.policy_loss = ls[0];
    loss.value_loss = ls[1];
    loss.entropy = ls[2];
    loss.approx_kl = ls[3];
    loss.clip_frac = ls[4];
  }
  check_finite(loss.policy_loss, update_index, "policy_loss");
  check_value_loss(loss.value_loss, update_index);
  check_finite(loss.entropy, update_index, "entropy");
  if (!reducer_) {
    params.zero_grad();
    policy_.backward(batch_, grads_.d_log_prob, grads_.d_value, grads_.d_entropy);
  }
  const double gnorm = settings_.max_grad_norm > 0 ? params.clip_grad_norm(settings_.max_grad_norm)
                                                   : params.grad_norm();
  check_finite(gnorm, update_index, "grad_norm");
  adam_.step();

  stats.policy_loss += loss.policy_loss;
  stats.value_loss += loss.value_loss;
  stats.entropy += loss.entropy;
  stats.approx_kl += loss.approx_kl;
  stats.clip_frac += loss.clip_frac;
  stats.grad_norm += gnorm;
  ++stats.minibatches;
}

// Normalises the advantages of the masked units to mean 0 and std 1 over the whole rollout (of
// every worker, with a reducer); unmasked units get 0.
void PpoLearner::normalize_advantages(RolloutBuffer& buffer, int frames) {
  RowMatXf& adv = buffer.advantages();
  const RowMatXf& mask = buffer.mask();
  double n = 0, s = 0, ss = 0;
  for (int t = 0; t < frames; ++t) {
    for (Eigen::Index u = 0; u < adv.cols(); ++u) {
      if (mask(t, u) < 0.5f) continue;
      n += 1;
      s += adv(t, u);
      ss += static_cast<double>(adv(t, u)) * adv(t, u);
    }
  }
  if (reducer_) {  // statistics of all workers' rollouts
    std::vector<double> sums = {n, s, ss};
    reducer_->sum(sums);
    n = sums[0];
    s = sums[1];
    ss = sums[2];
  }
  if (n > 0) {
    const double mean = s / n;
    const double stddev = std::sqrt(std::max(0.0, ss / n - mean * mean));
    for (int t = 0; t < frames; ++t) {
      for (Eigen::Index u = 0; u < adv.cols(); ++u) {
        adv(t, u) =
            mask(t, u) > 0.5f ? static_cast<float>((adv(t, u) - mean) / (stddev + 1e-8)) : 0.0f;
      }
    }
  }
}

// Minibatches per epoch of a rollout of `frames` frames: train.minibatches (at most one per
// frame), else ceil(frames / minibatch_frames); with a reducer the most any worker needs (a
// worker with fewer frames gets smaller minibatches), so the collectives pair up.
int PpoLearner::minibatch_count(int frames) {
  int n_mb = settings_.minibatches > 0
                 ? std::min(frames, settings_.minibatches)
                 : (frames + settings_.minibatch_frames - 1) / settings_.minibatch_frames;
  if (reducer_) {
    std::vector<double> counts(reducer_->size(), 0.0);
    counts[reducer_->rank()] = n_mb;
    reducer_->sum(counts);
    for (double c : counts) n_mb = std::max(n_mb, static_cast<int>(c));
  }
  return n_mb;
}

// One epoch: the frames shuffled, then `n_mb` minibatches of (nearly) equal size, each padded
// with empty frames to exactly ceil(frames / n_mb) frames, so that every minibatch has the same
// row count and the layers never reallocate within an update.
void PpoLearner::run_epoch(RolloutBuffer& buffer, int n_mb, int update_index, PpoStats& stats) {
  const int frames = buffer.frames();
  const int per = (frames + n_mb - 1) / n_mb;
  std::iota(order_.begin(), order_.end(), 0);
  // Fisher-Yates with a portable index draw.
  for (int i = frames - 1; i > 0; --i) {
    const int j = static_cast<int>(rng_() % static_cast<std::uint64_t>(i + 1));
    std::swap(order_[i], order_[j]);
  }
  for (int j = 0; j < n_mb; ++j) {
    const int start = static_cast<int>(static_cast<std::int64_t>(j) * frames / n_mb);
    const int end = static_cast<int>(static_cast<std::int64_t>(j + 1) * frames / n_mb);
    ids_.assign(order_.begin() + start, order_.begin() + end);
    ids_.resize(per, -1);
    buffer.gather(ids_, batch_);
    buffer.gather_units(buffer.log_prob(), ids_, old_lp_);
    buffer.gather_units(buffer.advantages(), ids_, adv_);
    buffer.gather_units(buffer.returns(), ids_, ret_);
    buffer.gather_units(buffer.mask(), ids_, mask_);
    minibatch_step(update_index, stats);
  }
}

PpoStats PpoLearner::update(RolloutBuffer& buffer, int update_index) {
  PpoStats stats;
  stats.lr = settings_.lr;
  const int frames = buffer.frames();
  if (frames == 0 && !reducer_) return stats;  // (a worker's empty rollout still joins in)
  buffer.compute_advantages(settings_.gamma, settings_.gae_lambda);
  stats.explained_variance =
      explained_variance(buffer.value(), buffer.returns(), buffer.mask(), frames);
  if (reducer_) {  // mean over the workers
    std::vector<double> ev = {stats.explained_variance};
    reducer_->sum(ev);
    stats.explained_variance = ev[0] / reducer_->size();
  }
  if (settings_.normalize_advantages) normalize_advantages(buffer, frames);

  order_.resize(frames);
  const int n_mb = minibatch_count(frames);
  if (n_mb == 0) return stats;  // every worker's rollout is empty
  for (int epoch = 0; epoch < settings_.epochs; ++epoch)
    run_epoch(buffer, n_mb, update_index, stats);
  if (stats.minibatches > 0) {
    const double k = 1.0 / stats.minibatches;
    stats.policy_loss *= k;
    stats.value_loss *= k;
    stats.entropy *= k;
    stats.approx_kl *= k;
    stats.clip_frac *= k;
    stats.grad_norm *= k;
  }
  return stats;
}

}  // namespace cavg::rl
