// The parts of the off-policy learner (ddpg.hpp): the two deterministic actors (DDPG's joint one,
// MADDPG's shared one) and the centralised critic (the learner that trains them: ddpg.cpp).
#include <memory>
#include <random>
#include <string>

#include "cavg/rl/offpolicy/ddpg.hpp"

namespace cavg::rl {

namespace {

using nn::Mat;

constexpr float kActorOutGain = 0.1f;

nn::MlpTrunkSettings trunk_settings(int in_dim, int hidden) {
  nn::MlpTrunkSettings t;
  t.in_dim = in_dim;
  t.hidden = hidden;
  t.layers = 2;
  t.activation = nn::Activation::kRelu;
  return t;
}

// y = x W + b of the actor's output layer without a copy of x (the trunk's output, which stays
// valid until the trunk's next forward): bias written first unless there is one output column.
void out_forward(const Mat& x, const nn::Param& w, const nn::Param& b, Mat& y) {
  y.resize(x.rows(), w.value.cols());
  if (y.cols() == 1) {
    y.noalias() = x * w.value;
    y.array() += b.value(0, 0);
  } else {
    y.rowwise() = b.value.row(0);
    y.noalias() += x * w.value;
  }
}

// Backward of out_forward at input x: adds dW and db (dx = dy W^T is left to the caller).
void out_param_grads(const Mat& x, const Mat& dy, nn::Param& w, nn::Param& b) {
  w.grad.noalias() += x.transpose() * dy;
  b.grad += dy.colwise().sum();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Actors

namespace {

// DDPG's joint actor: one network on [obs (A*D), alive (A)] with one output per slot.
class JointActor final : public OffPolicyActor {
 public:
  JointActor(nn::ParamStore& store, const std::string& prefix, const OffPolicySettings& s,
             std::mt19937_64& rng)
      : agents_(s.max_agents),
        obs_dim_(s.obs_dim),
        trunk_(store, prefix + ".trunk",
               trunk_settings(s.max_agents * s.obs_dim + s.max_agents, s.hidden), rng),
        out_(store, prefix + ".out", s.hidden, s.max_agents, rng, kActorOutGain) {}

  const Mat& forward(const Eigen::Ref<const Mat>& obs,
                     const Eigen::Ref<const Mat>& alive) override {
    const int b = static_cast<int>(obs.rows()), a = agents_, d = obs_dim_;
    alive_ = alive;
    in_.resize(b, a * d + a);
    in_.leftCols(a * d) = obs;
    in_.rightCols(a) = alive;
    h_ = &trunk_.forward(in_);
    out_forward(*h_, out_.weight(), out_.bias(), pre_);
    t_ = pre_.array().tanh();  // (B x A)
    u_ = t_.cwiseProduct(alive_);
    return u_;
  }
  const Mat& infer(const Eigen::Ref<const Mat>& obs, const Eigen::Ref<const Mat>& alive) override {
    return forward(obs, alive);
  }
  void backward(const Eigen::Ref<const Mat>& du) override {
    dpre_ = du.cwiseProduct(alive_).cwiseProduct((1.0f - t_.array().square()).matrix());
    out_param_grads(*h_, dpre_, out_.weight(), out_.bias());
    dh_.resize(dpre_.rows(), out_.weight().value.rows());
    dh_.noalias() = dpre_ * out_.weight().value.transpose();
    trunk_.backward(dh_, false);
  }
  void bind_params(nn::ParamStore& store) override {
    trunk_.bind_params(store);
    out_.bind_params(store);
  }

 private:
  int agents_, obs_dim_;
  nn::MlpTrunk trunk_;
  nn::Linear out_;  // parameter holder; forward/backward run without copying the trunk output
  const Mat* h_ = nullptr;  // trunk output of the last forward
  Mat in_, pre_, t_, u_, alive_, dpre_, dh_;
};

// MADDPG's shared actor: one network on o_i (D), run on every slot (row r * A + i).
class SharedActor final : public OffPolicyActor {
 public:
  SharedActor(nn::ParamStore& store, const std::string& prefix, const OffPolicySettings& s,
              std::mt19937_64& rng)
      : agents_(s.max_agents),
        obs_dim_(s.obs_dim),
        trunk_(store, prefix + ".trunk", trunk_settings(s.obs_dim, s.hidden), rng),
        out_(store, prefix + ".out", s.hidden, 1, rng, kActorOutGain) {}

  const Mat& forward(const Eigen::Ref<const Mat>& obs,
                     const Eigen::Ref<const Mat>& alive) override {
    alive_ = alive;
    shared_input(obs);
    h_ = &trunk_.forward(in_);
    out_forward(*h_, out_.weight(), out_.bias(), pre_);
    shared_output();
    return u_;
  }
  // The trunk's activations stay in panel scratch: no backward() may follow.
  const Mat& infer(const Eigen::Ref<const Mat>& obs, const Eigen::Ref<const Mat>& alive) override {
    alive_ = alive;
    shared_input(obs);
    h_ = nullptr;
    trunk_.infer_linear1(in_, out_.weight().value, out_.bias().value, pre_);
    shared_output();
    return u_;
  }
  void backward(const Eigen::Ref<const Mat>& du) override {
    const int b = static_cast<int>(du.rows()), a = agents_;
    dpre_.resize(b * a, 1);
    for (int r = 0; r < b; ++r) {
      for (int i = 0; i < a; ++i) {
        const float t = t_(r * a + i, 0);
        dpre_(r * a + i, 0) = du(r, i) * alive_(r, i) * (1.0f - t * t);
      }
    }
    out_param_grads(*h_, dpre_, out_.weight(), out_.bias());
    // dh = dpre w^T is formed panel by panel in the trunk.
    trunk_.backward_rank1(dpre_, out_.weight().value, false);
  }
  void bind_params(nn::ParamStore& store) override {
    trunk_.bind_params(store);
    out_.bind_params(store);
  }

 private:
  // One row per (frame, slot) of obs (B x A*D) into in_ (B*A x D).
  void shared_input(const Eigen::Ref<const Mat>& obs) {
    const int b = static_cast<int>(obs.rows()), a = agents_, d = obs_dim_;
    in_.resize(b * a, d);
    for (int r = 0; r < b; ++r) {
      for (int i = 0; i < a; ++i) in_.row(r * a + i) = obs.block(r, i * d, 1, d);
    }
  }
  // u (B x A) = tanh(pre_) on alive slots, from pre_ (B*A x 1).
  void shared_output() {
    const int b = static_cast<int>(alive_.rows()), a = agents_;
    t_ = pre_.array().tanh();  // (B*A x 1)
    u_.resize(b, a);
    for (int r = 0; r < b; ++r) {
      for (int i = 0; i < a; ++i) u_(r, i) = t_(r * a + i, 0) * alive_(r, i);
    }
  }

  int agents_, obs_dim_;
  nn::MlpTrunk trunk_;
  nn::Linear out_;
  const Mat* h_ = nullptr;
  Mat in_, pre_, t_, u_, alive_, dpre_;
};

}  // namespace

std::unique_ptr<OffPolicyActor> make_joint_actor(nn::ParamStore& store, const std::string& prefix,
                                                 const OffPolicySettings& s,
                                                 std::mt19937_64& rng) {
  return std::make_unique<JointActor>(store, prefix, s, rng);
}

std::unique_ptr<OffPolicyActor> make_shared_actor(nn::ParamStore& store, const std::string& prefix,
                                                  const OffPolicySettings& s,
                                                  std::mt19937_64& rng) {
  return std::make_unique<SharedActor>(store, prefix, s, rng);
}

// ---------------------------------------------------------------------------------------------
// Critic

CentralCritic::CentralCritic(nn::ParamStore& store, const std::string& prefix,
                             const OffPolicySettings& s, std::mt19937_64& rng)
    : agents_(s.max_agents),
      obs_dim_(s.obs_dim),
      trunk_(store, prefix + ".trunk",
             trunk_settings(s.max_agents * s.obs_dim + 2 * s.max_agents, s.hidden), rng),
      out_(store, prefix + ".out", s.hidden, 1, rng) {}

const Mat& CentralCritic::forward(const Eigen::Ref<const Mat>& obs,
                                  const Eigen::Ref<const Mat>& alive,
                                  const Eigen::Ref<const Mat>& u) {
  const int b = static_cast<int>(obs.rows()), a = agents_, d = obs_dim_;
  alive_ = alive;
  in_.resize(b, a * d + 2 * a);
  in_.leftCols(a * d) = obs;
  in_.middleCols(a * d, a) = alive;
  in_.rightCols(a) = u.cwiseProduct(alive);
  const Mat& h = trunk_.forward(in_);
  return out_.forward(h);
}

const Mat& CentralCritic::backward(const Eigen::Ref<const Mat>& dq, bool need_du,
                                   bool param_grads) {
  const int a = agents_;
  if (param_grads) out_.backward(dq, /*need_dx=*/false);  // dW, db of the output layer
  // dL/du needs the input gradient of the action columns only: from the kernel-width multiple
  // at or below the first of them (the same entries as the full input gradient's).
  const Eigen::Index mult = nn::MlpTrunk::dx_col_multiple();
  const Eigen::Index first = need_du ? (a * obs_dim_ + a) / mult * mult : 0;
  const Mat& dx = trunk_.backward_rank1(dq, out_.weight().value, need_du, param_grads, first);
  if (!need_du) {
    du_.resize(0, 0);
    return du_;
  }
  du_ = dx.rightCols(a).cwiseProduct(alive_);
  return du_;
}

}  // namespace cavg::rl
