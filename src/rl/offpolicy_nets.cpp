// The networks of the off-policy methods (ddpg, maddpg): the deterministic actor and the
// centralised critic (the learner that trains them: ddpg.cpp).
#include <random>
#include <string>

#include "cavg/rl/ddpg.hpp"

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

int actor_in_dim(const OffPolicySettings& s) {
  return s.kind == OffPolicyKind::kDdpg ? s.max_agents * s.obs_dim + s.max_agents : s.obs_dim;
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
// Actor

OffPolicyActor::OffPolicyActor(nn::ParamStore& store, const std::string& prefix,
                               const OffPolicySettings& s, std::mt19937_64& rng)
    : kind_(s.kind),
      agents_(s.max_agents),
      obs_dim_(s.obs_dim),
      trunk_(store, prefix + ".trunk", trunk_settings(actor_in_dim(s), s.hidden), rng),
      out_(store, prefix + ".out", s.hidden, s.kind == OffPolicyKind::kDdpg ? s.max_agents : 1, rng,
           kActorOutGain) {}

const Mat& OffPolicyActor::forward(const Eigen::Ref<const Mat>& obs,
                                   const Eigen::Ref<const Mat>& alive) {
  const int b = static_cast<int>(obs.rows()), a = agents_, d = obs_dim_;
  alive_ = alive;
  if (kind_ == OffPolicyKind::kDdpg) {
    in_.resize(b, a * d + a);
    in_.leftCols(a * d) = obs;
    in_.rightCols(a) = alive;
    h_ = &trunk_.forward(in_);
    out_forward(*h_, out_.weight(), out_.bias(), pre_);
    t_ = pre_.array().tanh();  // (B x A)
    u_ = t_.cwiseProduct(alive_);
  } else {
    shared_input(obs);
    h_ = &trunk_.forward(in_);
    out_forward(*h_, out_.weight(), out_.bias(), pre_);
    shared_output();
  }
  return u_;
}

const Mat& OffPolicyActor::infer(const Eigen::Ref<const Mat>& obs,
                                 const Eigen::Ref<const Mat>& alive) {
  if (kind_ == OffPolicyKind::kDdpg) return forward(obs, alive);
  alive_ = alive;
  shared_input(obs);
  h_ = nullptr;
  trunk_.infer_linear1(in_, out_.weight().value, out_.bias().value, pre_);
  shared_output();
  return u_;
}

// MADDPG: one row per (frame, slot) of obs (B x A*D) into in_ (B*A x D).
void OffPolicyActor::shared_input(const Eigen::Ref<const Mat>& obs) {
  const int b = static_cast<int>(obs.rows()), a = agents_, d = obs_dim_;
  in_.resize(b * a, d);
  for (int r = 0; r < b; ++r) {
    for (int i = 0; i < a; ++i) in_.row(r * a + i) = obs.block(r, i * d, 1, d);
  }
}

// MADDPG: u (B x A) = tanh(pre_) on alive slots, from pre_ (B*A x 1).
void OffPolicyActor::shared_output() {
  const int b = static_cast<int>(alive_.rows()), a = agents_;
  t_ = pre_.array().tanh();  // (B*A x 1)
  u_.resize(b, a);
  for (int r = 0; r < b; ++r) {
    for (int i = 0; i < a; ++i) u_(r, i) = t_(r * a + i, 0) * alive_(r, i);
  }
}

void OffPolicyActor::bind_params(nn::ParamStore& store) {
  trunk_.bind_params(store);
  out_.bind_params(store);
}

void OffPolicyActor::backward(const Eigen::Ref<const Mat>& du) {
  const int b = static_cast<int>(du.rows()), a = agents_;
  if (kind_ == OffPolicyKind::kDdpg) {
    dpre_ = du.cwiseProduct(alive_).cwiseProduct((1.0f - t_.array().square()).matrix());
  } else {
    dpre_.resize(b * a, 1);
    for (int r = 0; r < b; ++r) {
      for (int i = 0; i < a; ++i) {
        const float t = t_(r * a + i, 0);
        dpre_(r * a + i, 0) = du(r, i) * alive_(r, i) * (1.0f - t * t);
      }
    }
  }
  out_param_grads(*h_, dpre_, out_.weight(), out_.bias());
  if (kind_ == OffPolicyKind::kMaddpg) {  // dh = dpre w^T is formed panel by panel in the trunk
    trunk_.backward_rank1(dpre_, out_.weight().value, false);
    return;
  }
  dh_.resize(dpre_.rows(), out_.weight().value.rows());
  dh_.noalias() = dpre_ * out_.weight().value.transpose();
  trunk_.backward(dh_, false);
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
