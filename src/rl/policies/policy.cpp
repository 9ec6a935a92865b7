#include "cavg/rl/policies/policy.hpp"

#include <cmath>

#include "cavg/common/error.hpp"
#include "cavg/nn/heads.hpp"
#include "cavg/nn/lanes.hpp"
#include "cavg/nn/trunks.hpp"
#include "cavg/rl/methods.hpp"
#include "rl/policies/policies.hpp"

namespace cavg::rl {

namespace {

using namespace policies;
using Eigen::VectorXf;
using nn::Mat;
using nn::MatI;

/// Policies with one unit per agent slot (marl_cavg, mappo): shared head and per-row bookkeeping.
class MultiAgentBase : public ActorCritic {
 public:
  explicit MultiAgentBase(const env::EnvDims& dims) : dims_(dims) {}
  const env::EnvDims& dims() const override { return dims_; }
  int units_per_frame() const override { return dims_.max_agents; }
  void unit_mask(const Eigen::Ref<const VectorXf>& alive,
                 Eigen::Ref<VectorXf> mask) const override {
    mask = alive;
  }
  nn::ParamStore& params() override { return store_; }
  float log_std_mean() const override { return pi_->log_std().mean(); }

  using ActorCritic::values;

  void sample_actions(const env::EnvOutput& out, std::mt19937_64* rng,
                      ActOutput& result) override {
    const int n = dims_.max_agents;
    load_frame(FrameInputs::of(out), kActorInputs);
    const Mat& mean = pi_frame_->forward(actor_forward(kFrame));
    act_.resize(n, 1);
    if (rng != nullptr) {
      pi_frame_->sample(*rng, act_, &noise_);
    } else {
      act_ = mean;
    }
    lp_frame_.resize(n, 1);
    pi_frame_->log_prob(act_, lp_frame_);
    result.actions = act_.col(0);
    result.log_prob.resize(n);
    for (int i = 0; i < n; ++i) result.log_prob(i) = out.alive(i) > 0.5f ? lp_frame_(i, 0) : 0.0f;
  }

  void values(const FrameInputs& in, VectorXf& value) override {
    load_frame(in, kCriticInputs);  // the actor's inputs stay as they are (see policy.hpp)
    const Mat& v = critic_forward(kFrame);
    value.resize(dims_.max_agents);
    for (int i = 0; i < dims_.max_agents; ++i) value(i) = (*in.alive)(i) > 0.5f ? v(i, 0) : 0.0f;
  }

  void evaluate(const FrameBatch& b, EvalOutput& result) override {
    const Eigen::Index n = b.obs.rows();
    load_batch(b);
    nn::lanes(
        [&] {
          const Mat& h = actor_forward(kBatch);
          pi_->forward(h);
          lp_.resize(n, 1);
          pi_->log_prob(b.actions, lp_);
          result.log_prob = lp_.col(0);
          result.entropy.setConstant(n, pi_->entropy());
        },
        [&] { result.value = critic_forward(kBatch).col(0); });
  }

  void backward(const FrameBatch& b, const Eigen::Ref<const VectorXf>& d_log_prob,
                const Eigen::Ref<const VectorXf>& d_value,
                const Eigen::Ref<const VectorXf>& d_entropy) override {
    nn::lanes(
        [&] {
          d_lp_ = d_log_prob;
          actor_backward(pi_->backward(b.actions, d_lp_, d_entropy.sum(), true));
        },
        [&] {
          d_v_ = d_value;
          critic_backward(vhead_->backward(d_v_, true));
        });
  }

 protected:
  /// Which layer objects run: the minibatch ones (evaluate/backward) or the single-frame ones
  /// (act/values), which share the parameters but keep their own buffers.
  enum Pass { kBatch = 0, kFrame = 1 };
  /// The single-frame passes' inputs: the actor's and the critic's are kept apart, so that a
  /// critic pass (values()) may run on another thread beside an actor pass (act()).
  enum Inputs { kActorInputs = 0, kCriticInputs = 1 };
  /// Fills the per-row inputs of `which` from one env frame.
  virtual void load_frame(const FrameInputs& in, Inputs which) = 0;
  virtual void load_batch(const FrameBatch& b) = 0;
  virtual const Mat& actor_forward(Pass pass) = 0;
  virtual void actor_backward(const Mat& dx) = 0;
  /// Critic trunk + value head forward on the loaded inputs.
  virtual const Mat& critic_forward(Pass pass) = 0;
  virtual void critic_backward(const Mat& dx) = 0;

  /// Builds the single-frame copies of the actor and critic trunks and heads in a scratch store
  /// (their initial values are discarded) and binds them to the parameters in store_.
  template <class Trunk, class Settings>
  void make_frame_copies(const ModelConfig& model, const Settings& actor_settings,
                         const Settings& critic_settings, std::unique_ptr<Trunk>& actor_frame,
                         std::unique_ptr<Trunk>& critic_frame) {
    nn::ParamStore scratch;
    std::mt19937_64 scratch_rng(0);
    actor_frame = std::make_unique<Trunk>(scratch, "actor", actor_settings, scratch_rng);
    pi_frame_ = std::make_unique<nn::GaussianHead>(scratch, "actor.pi", actor_frame->out_dim(),
                                                   head_settings(model, dims_, 1), scratch_rng);
    critic_frame = std::make_unique<Trunk>(scratch, "critic", critic_settings, scratch_rng);
    vhead_frame_ = std::make_unique<nn::ValueHead>(scratch, "critic.v", critic_frame->out_dim(),
                                                   scratch_rng);
    actor_frame->bind_params(store_);
    pi_frame_->bind_params(store_);
    critic_frame->bind_params(store_);
    vhead_frame_->bind_params(store_);
  }

  env::EnvDims dims_;
  nn::ParamStore store_;
  std::unique_ptr<nn::GaussianHead> pi_, pi_frame_;
  std::unique_ptr<nn::ValueHead> vhead_, vhead_frame_;
  Mat act_, lp_, lp_frame_, d_lp_, d_v_;
};

class CavgPolicy final : public MultiAgentBase {
 public:
  CavgPolicy(const ModelConfig& model, const env::EnvDims& dims, std::uint64_t seed)
      : MultiAgentBase(dims) {
    std::mt19937_64 rng(seed);
    nn::CavgTrunkSettings ts;
    ts.obs_dim = dims.obs_dim;
    ts.encoder_hidden = ts.encoder_out = ts.gcn_out = model.hidden;
    ts.heads = model.heads;
    ts.attention_dim = model.heads > 0 ? model.heads * model.head_dim : model.hidden;
    ts.attention_out = model.hidden;
    actor_ = std::make_unique<nn::CavgTrunk>(store_, "actor", ts, rng);
    pi_ = std::make_unique<nn::GaussianHead>(store_, "actor.pi", actor_->out_dim(),
                                             head_settings(model, dims, 1), rng);
    critic_ = std::make_unique<nn::CavgTrunk>(store_, "critic", ts, rng);
    vhead_ = std::make_unique<nn::ValueHead>(store_, "critic.v", critic_->out_dim(), rng);
    make_frame_copies(model, ts, ts, actor_frame_, critic_frame_);
  }
  double gemm_flops(const FrameBatch& b) const override {
    double rows = 0.0;
    for (Eigen::Index i = 0; i < b.nbr_idx.rows(); ++i) rows += b.nbr_idx(i, 0) >= 0 ? 1.0 : 0.0;
    const double heads = 2.0 * 3.0 * (actor_->out_dim() + critic_->out_dim());
    return rows * (actor_->gemm_flops_per_sample() + critic_->gemm_flops_per_sample() + heads);
  }
  std::string architecture() const override {
    // The CAVG parameters do not depend on the number of agents, neighbour slots or action
    // bounds, so a policy evaluates on other penetrations and scenarios with the same features.
    return "marl_cavg(obs=" + std::to_string(dims_.obs_dim) + ")|actor:" + actor_->architecture() +
           "|critic:" + critic_->architecture();
  }

 protected:
  void load_frame(const FrameInputs& in, Inputs which) override {
    const int n = dims_.max_agents, k = dims_.neighbor_slots();
    FrameRows& f = frame_[which];
    f.obs.resize(n, dims_.obs_dim);
    f.obs = *in.obs;
    f.idx.resize(n, k);
    f.w.resize(n, k);
    slots_to_rows(*in.alive, *in.nbr_idx, *in.nbr_w, 0, f.idx, f.w);
  }
  void load_batch(const FrameBatch& b) override {
    src_obs_ = &b.obs;
    src_idx_ = &b.nbr_idx;
    src_w_ = &b.nbr_w;
  }
  const Mat& actor_forward(Pass pass) override {
    if (pass == kFrame) {
      const FrameRows& f = frame_[kActorInputs];
      return actor_frame_->forward(f.obs, f.idx, f.w);
    }
    return actor_->forward(*src_obs_, *src_idx_, *src_w_);
  }
  void actor_backward(const Mat& dx) override { actor_->backward(dx); }
  const Mat& critic_forward(Pass pass) override {
    if (pass == kFrame) {
      const FrameRows& f = frame_[kCriticInputs];
      return vhead_frame_->forward(critic_frame_->forward(f.obs, f.idx, f.w));
    }
    return vhead_->forward(critic_->forward(*src_obs_, *src_idx_, *src_w_));
  }
  void critic_backward(const Mat& dx) override { critic_->backward(dx); }

 private:
  std::unique_ptr<nn::CavgTrunk> actor_, critic_, actor_frame_, critic_frame_;
  struct FrameRows {
    Mat obs, w;
    MatI idx;
  };
  FrameRows frame_[2];  // by Inputs
  const Mat* src_obs_ = nullptr;  // the minibatch's (load_batch)
  const MatI* src_idx_ = nullptr;
  const Mat* src_w_ = nullptr;
};

class MappoPolicy final : public MultiAgentBase {
 public:
  MappoPolicy(const ModelConfig& model, const env::EnvDims& dims, std::uint64_t seed)
      : MultiAgentBase(dims) {
    std::mt19937_64 rng(seed);
    nn::MlpTrunkSettings as;
    as.in_dim = dims.obs_dim;
    as.hidden = model.hidden;
    as.layers = 2;
    actor_ = std::make_unique<nn::MlpTrunk>(store_, "actor", as, rng);
    pi_ = std::make_unique<nn::GaussianHead>(store_, "actor.pi", actor_->out_dim(),
                                             head_settings(model, dims, 1), rng);
    nn::MlpTrunkSettings cs = as;
    cs.in_dim = dims.obs_dim + dims.central_obs_dim();
    critic_ = std::make_unique<nn::MlpTrunk>(store_, "critic", cs, rng);
    vhead_ = std::make_unique<nn::ValueHead>(store_, "critic.v", critic_->out_dim(), rng);
    make_frame_copies(model, as, cs, actor_frame_, critic_frame_);
  }
  double gemm_flops(const FrameBatch& b) const override {
    const double rows = b.alive.sum();
    const double heads = 2.0 * 3.0 * (actor_->out_dim() + critic_->out_dim());
    return rows * (actor_->gemm_flops_per_sample() + critic_->gemm_flops_per_sample() + heads);
  }
  std::string architecture() const override {
    return dims_string("mappo", dims_) + "|actor:" + actor_->architecture() +
           "|critic:" + critic_->architecture();
  }

 protected:
  void load_frame(const FrameInputs& in, Inputs which) override {
    const int n = dims_.max_agents, od = dims_.obs_dim, cd = dims_.central_obs_dim();
    if (which == kActorInputs) {
      obs_.resize(n, od);
      obs_ = *in.obs;
      return;
    }
    cin_frame_.resize(n, od + cd);
    cin_frame_.leftCols(od) = *in.obs;
    for (int i = 0; i < n; ++i) cin_frame_.block(i, od, 1, cd) = in.central_obs->row(0);
  }
  void load_batch(const FrameBatch& b) override {
    const int n = static_cast<int>(b.obs.rows()), od = dims_.obs_dim, cd = dims_.central_obs_dim(),
              a = dims_.max_agents;
    cin_.resize(n, od + cd);
    cin_.leftCols(od) = b.obs;
    for (int i = 0; i < n; ++i) cin_.block(i, od, 1, cd) = b.central_obs.row(i / a);
    src_obs_ = &b.obs;
  }
  const Mat& actor_forward(Pass pass) override {
    return pass == kFrame ? actor_frame_->forward(obs_) : actor_->forward(*src_obs_);
  }
  void actor_backward(const Mat& dx) override { actor_->backward(dx, false); }
  const Mat& critic_forward(Pass pass) override {
    if (pass == kFrame) return vhead_frame_->forward(critic_frame_->forward(cin_frame_));
    return vhead_->forward(critic_->forward(cin_));
  }
  void critic_backward(const Mat& dx) override { critic_->backward(dx, false); }

 private:
  std::unique_ptr<nn::MlpTrunk> actor_, critic_, actor_frame_, critic_frame_;
  Mat obs_, cin_, cin_frame_;
  const Mat* src_obs_ = nullptr;
};

}  // namespace

void FrameBatch::resize(const env::EnvDims& dims, int n_frames) {
  frames = n_frames;
  max_agents = dims.max_agents;
  const int rows = n_frames * dims.max_agents;
  obs.resize(rows, dims.obs_dim);
  nbr_idx.resize(rows, dims.neighbor_slots());
  nbr_w.resize(rows, dims.neighbor_slots());
  central_obs.resize(n_frames, dims.central_obs_dim());
  alive.resize(rows, 1);
  actions.resize(rows, 1);
}

void slots_to_rows(const Eigen::Ref<const Eigen::VectorXf>& alive,
                   const Eigen::Ref<const env::RowMatXi>& nbr_slots,
                   const Eigen::Ref<const env::RowMatXf>& nbr_w, int row_offset,
                   Eigen::Ref<nn::MatI> idx_out, Eigen::Ref<nn::Mat> w_out) {
  const Eigen::Index n = nbr_slots.rows(), k = nbr_slots.cols();
  for (Eigen::Index i = 0; i < n; ++i) {
    const bool row_alive = alive(i) > 0.5f && nbr_slots(i, 0) >= 0;
    for (Eigen::Index c = 0; c < k; ++c) {
      const int slot = nbr_slots(i, c);
      const bool ok = row_alive && slot >= 0 && slot < n && alive(slot) > 0.5f;
      idx_out(i, c) = ok ? row_offset + slot : -1;
      w_out(i, c) = ok ? nbr_w(i, c) : 0.0f;
    }
  }
}

namespace policies {

std::unique_ptr<ActorCritic> make_cavg_policy(const ModelConfig& model, const env::EnvDims& dims,
                                              std::uint64_t seed) {
  return std::make_unique<CavgPolicy>(model, dims, seed);
}

std::unique_ptr<ActorCritic> make_mappo_policy(const ModelConfig& model, const env::EnvDims& dims,
                                               std::uint64_t seed) {
  return std::make_unique<MappoPolicy>(model, dims, seed);
}

}  // namespace policies

std::unique_ptr<ActorCritic> make_policy(const Config& cfg, const env::EnvDims& dims,
                                         std::uint64_t init_seed) {
  const MethodEntry& m = method_entry(cfg);
  if (!m.config.trains)
    throw ConfigError(cfg.source, "method.name",
                      "'" + cfg.method.name +
                          "' is a fixed controller and cannot be trained (use `cavg simulate`)");
  if (!m.policy) {
    std::string names;
    for (const MethodEntry* e : registered_methods())
      if (e->policy) names += (names.empty() ? "" : ", ") + e->config.name;
    throw ConfigError(cfg.source, "method.name",
                      "'" + cfg.method.name +
                          "' is not an on-policy method; the PPO trainer handles " + names);
  }
  return m.policy(cfg.model, dims, init_seed);
}

}  // namespace cavg::rl
