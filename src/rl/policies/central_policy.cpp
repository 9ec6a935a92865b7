// The centralised single-agent PPO policy (method ppo): one MLP actor and critic over the
// flattened observations of every slot.
#include <cmath>
#include <memory>

#include "cavg/nn/heads.hpp"
#include "cavg/nn/lanes.hpp"
#include "cavg/nn/trunks.hpp"
#include "rl/policies/policies.hpp"

namespace cavg::rl {

namespace {

using namespace policies;
using Eigen::VectorXf;
using nn::Mat;

/// Centralised single-agent PPO: one unit per frame, action_dim = max_agents.
class CentralPolicy final : public ActorCritic {
 public:
  CentralPolicy(const ModelConfig& model, const env::EnvDims& dims, std::uint64_t seed)
      : dims_(dims) {
    std::mt19937_64 rng(seed);
    nn::MlpTrunkSettings s;
    s.in_dim = dims.central_obs_dim();
    s.hidden = model.hidden;
    s.layers = 2;
    actor_ = std::make_unique<nn::MlpTrunk>(store_, "actor", s, rng);
    pi_ = std::make_unique<nn::GaussianHead>(store_, "actor.pi", actor_->out_dim(),
                                             head_settings(model, dims, dims.max_agents), rng);
    critic_ = std::make_unique<nn::MlpTrunk>(store_, "critic", s, rng);
    vhead_ = std::make_unique<nn::ValueHead>(store_, "critic.v", critic_->out_dim(), rng);
  }
  const env::EnvDims& dims() const override { return dims_; }
  int units_per_frame() const override { return 1; }
  void unit_mask(const Eigen::Ref<const VectorXf>& alive,
                 Eigen::Ref<VectorXf> mask) const override {
    mask(0) = alive.maxCoeff() > 0.5f ? 1.0f : 0.0f;
  }
  nn::ParamStore& params() override { return store_; }
  float log_std_mean() const override { return pi_->log_std().mean(); }
  double gemm_flops(const FrameBatch& b) const override {
    const int a = dims_.max_agents;
    double frames = 0.0;
    for (int f = 0; f < b.frames; ++f) frames += b.alive.middleRows(f * a, a).maxCoeff() > 0.5f;
    const double heads = 2.0 * 3.0 * (actor_->out_dim() * a + critic_->out_dim());
    return frames * (actor_->gemm_flops_per_sample() + critic_->gemm_flops_per_sample() + heads);
  }
  std::string architecture() const override {
    return dims_string("ppo_central", dims_) + "|actor:" + actor_->architecture() +
           "|critic:" + critic_->architecture();
  }

  void sample_actions(const env::EnvOutput& out, std::mt19937_64* rng,
                      ActOutput& result) override {
    const int a = dims_.max_agents;
    x_.resize(1, dims_.central_obs_dim());
    x_ = out.central_obs;
    const Mat& mean = pi_->forward(actor_->forward(x_));
    act_.resize(1, a);
    if (rng != nullptr) {
      pi_->sample(*rng, act_, &noise_);
    } else {
      act_ = mean;
    }
    alive_.resize(1, a);
    alive_ = out.alive.transpose();
    result.actions = act_.row(0).transpose();
    lp_.resize(1, 1);
    pi_->log_prob(act_, lp_, &alive_);
    result.log_prob = lp_.col(0);
  }

  using ActorCritic::values;

  void values(const FrameInputs& in, VectorXf& value) override {
    xv_.resize(1, dims_.central_obs_dim());  // not act()'s x_: values() may run beside act()
    xv_ = *in.central_obs;
    const Mat& v = vhead_->forward(critic_->forward(xv_));
    value.resize(1);
    value(0) = v(0, 0);
  }

  void evaluate(const FrameBatch& b, EvalOutput& result) override {
    nn::lanes([&] { actor_evaluate(b, result); },
              [&] { result.value = vhead_->forward(critic_->forward(b.central_obs)).col(0); });
  }

  void backward(const FrameBatch& b, const Eigen::Ref<const VectorXf>& d_log_prob,
                const Eigen::Ref<const VectorXf>& d_value,
                const Eigen::Ref<const VectorXf>& d_entropy) override {
    (void)b;
    nn::lanes(
        [&] { actor_->backward(pi_->masked_backward(act_, alive_, d_log_prob, d_entropy, true), false); },
        [&] {
          d_v_ = d_value;
          critic_->backward(vhead_->backward(d_v_, true), false);
        });
  }

 private:
  void actor_evaluate(const FrameBatch& b, EvalOutput& result) {
    const int f = b.frames, a = dims_.max_agents;
    pi_->forward(actor_->forward(b.central_obs));
    act_.resize(f, a);
    alive_.resize(f, a);
    for (int i = 0; i < f; ++i) {
      for (int s = 0; s < a; ++s) {
        act_(i, s) = b.actions(i * a + s, 0);
        alive_(i, s) = b.alive(i * a + s, 0);
      }
    }
    lp_.resize(f, 1);
    pi_->log_prob(act_, lp_, &alive_);
    result.log_prob = lp_.col(0);
    lp_.resize(f, 1);
    pi_->masked_entropy(alive_, lp_);
    result.entropy = lp_.col(0);
  }

  env::EnvDims dims_;
  nn::ParamStore store_;
  std::unique_ptr<nn::MlpTrunk> actor_, critic_;
  std::unique_ptr<nn::GaussianHead> pi_;
  std::unique_ptr<nn::ValueHead> vhead_;
  Mat x_, xv_, act_, alive_, lp_, d_v_;
};

}  // namespace

std::unique_ptr<ActorCritic> policies::make_central_policy(const ModelConfig& model,
                                                           const env::EnvDims& dims,
                                                           std::uint64_t seed) {
  return std::make_unique<CentralPolicy>(model, dims, seed);
}

}  // namespace cavg::rl
