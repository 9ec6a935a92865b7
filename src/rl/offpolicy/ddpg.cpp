#include "cavg/rl/offpolicy/ddpg.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "cavg/common/error.hpp"
#include "cavg/rl/methods.hpp"
#include "cavg/rl/onpolicy/ppo.hpp"

namespace cavg::rl {

namespace {

using nn::Mat;

void require_finite(double v, const char* what) {
  if (!std::isfinite(v)) {
    throw RuntimeError(std::string("off-policy training: non-finite ") + what +
                       " (diverged; lower train.lr or check the rewards)");
  }
}

}  // namespace

OffPolicySettings off_policy_settings_from_config(const Config& cfg, const env::EnvDims& dims) {
  const MethodEntry& m = method_entry(cfg);
  if (!m.off_policy.actor) {
    std::string names;
    for (const MethodEntry* e : registered_methods())
      if (e->off_policy.actor) names += (names.empty() ? "" : ", ") + e->config.name;
    throw ConfigError(cfg.source, "method.name",
                      cfg.method.name + " is not an off-policy method (" + names + ")");
  }
  OffPolicySettings s;
  s.name = cfg.method.name;
  s.actor = m.off_policy.actor;
  s.max_agents = dims.max_agents;
  s.obs_dim = dims.obs_dim;
  s.hidden = cfg.model.hidden;
  s.action_min = dims.action_min;
  s.action_max = dims.action_max;
  s.gamma = cfg.train.gamma;
  s.tau = cfg.train.off_policy.tau;
  s.lr = cfg.train.lr;
  s.max_grad_norm = cfg.train.max_grad_norm;
  return s;
}

// ---------------------------------------------------------------------------------------------
// Stats

void OffPolicyStats::accumulate(const OffPolicyStats& s) {
  const int n = grad_steps + 1;
  auto upd = [n](double& mean, double v) { mean += (v - mean) / n; };
  upd(critic_loss, s.critic_loss);
  upd(actor_loss, s.actor_loss);
  upd(q_mean, s.q_mean);
  upd(target_mean, s.target_mean);
  upd(critic_grad_norm, s.critic_grad_norm);
  upd(actor_grad_norm, s.actor_grad_norm);
  grad_steps = n;
}

// ---------------------------------------------------------------------------------------------
// Learner

OffPolicyLearner::OffPolicyLearner(const OffPolicySettings& settings, std::uint64_t init_seed)
    : settings_(settings) {
  if (!(settings.tau > 0.0 && settings.tau <= 1.0)) {
    throw std::invalid_argument("OffPolicyLearner: tau must lie in (0, 1]");
  }
  std::mt19937_64 rng(init_seed);
  if (!settings.actor) throw std::invalid_argument("OffPolicyLearner: no actor part");
  actor_ = settings.actor(actor_store_, "actor", settings, rng);
  critic_ = std::make_unique<CentralCritic>(critic_store_, "critic", settings, rng);
  std::mt19937_64 unused(0);  // target initial values are copied below
  actor_targ_ = settings.actor(actor_targ_store_, "actor", settings, unused);
  critic_targ_ = std::make_unique<CentralCritic>(critic_targ_store_, "critic", settings, unused);
  act_actor_ = settings.actor(act_scratch_store_, "actor", settings, unused);
  act_actor_->bind_params(actor_store_);
  actor_targ_store_.copy_values_from(actor_store_);
  critic_targ_store_.copy_values_from(critic_store_);
  nn::AdamSettings adam;
  adam.lr = static_cast<float>(settings.lr);
  actor_adam_ = std::make_unique<nn::Adam>(actor_store_, adam);
  critic_adam_ = std::make_unique<nn::Adam>(critic_store_, adam);
}

void OffPolicyLearner::act(const env::EnvOutput& out, Eigen::VectorXf& u) {
  const int a = settings_.max_agents, d = settings_.obs_dim;
  obs1_.resize(1, a * d);
  alive1_.resize(1, a);
  for (int i = 0; i < a; ++i) {
    obs1_.block(0, i * d, 1, d) = out.obs.row(i);
    alive1_(0, i) = out.alive(i) >= 0.5f ? 1.0f : 0.0f;
  }
  const Mat& um = act_actor_->forward(obs1_, alive1_);
  u = um.row(0).transpose();
}

double OffPolicyLearner::critic_loss_grad(const ReplayBatch& batch, OffPolicyStats* stats) {
  const int b = batch.rows();
  const Mat& u_next = actor_targ_->infer(batch.next_obs, batch.next_alive);
  const Mat& q_next = critic_targ_->forward(batch.next_obs, batch.next_alive, u_next);
  const float gamma = static_cast<float>(settings_.gamma);
  target_ = batch.reward.array() + gamma * (1.0f - batch.terminal.array()) * q_next.array();
  critic_store_.zero_grad();
  const Mat& q = critic_->forward(batch.obs, batch.alive, batch.actions);
  dq_ = (2.0f / b) * (q - target_);
  const double loss = (q - target_).squaredNorm() / b;
  if (stats != nullptr) {
    stats->q_mean = q.mean();
    stats->target_mean = target_.mean();
  }
  critic_->backward(dq_, false);
  return loss;
}

double OffPolicyLearner::actor_loss_grad(const ReplayBatch& batch) {
  const int b = batch.rows();
  actor_store_.zero_grad();
  const Mat& u = actor_->forward(batch.obs, batch.alive);
  const Mat& q = critic_->forward(batch.obs, batch.alive, u);
  const double loss = -static_cast<double>(q.mean());
  dq_.setConstant(b, 1, -1.0f / b);
  // Only dL/du is needed: the critic's parameter gradients of this pass would be discarded.
  const Mat& du = critic_->backward(dq_, true, /*param_grads=*/false);
  actor_->backward(du);
  return loss;
}

void OffPolicyLearner::soft_update_targets() {
  const float tau = static_cast<float>(settings_.tau);
  actor_targ_store_.lerp_values_from(actor_store_, tau);
  critic_targ_store_.lerp_values_from(critic_store_, tau);
}

OffPolicyStats OffPolicyLearner::update(const ReplayBatch& batch, bool participate) {
  OffPolicyStats s;
  if (!reducer_ && !participate) return s;  // a single process without data: no step
  if (participate) s.critic_loss = critic_loss_grad(batch, &s);
  if (reducer_) {  // data-parallel: the participating workers' averaged gradient and statistics
    std::vector<double> st = {s.critic_loss, s.q_mean, s.target_mean};
    // The same count on every worker, so either all of them step or none does.
    if (average_gradients(*reducer_, critic_store_, st, participate) == 0) return OffPolicyStats{};
    s.critic_loss = st[0];
    s.q_mean = st[1];
    s.target_mean = st[2];
  }
  require_finite(s.critic_loss, "critic loss");
  if (std::fabs(s.critic_loss) > kMaxValueLoss) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "off-policy training: critic loss %.3g exceeds %.0e: training diverged (lower "
                  "train.lr or train.reward_scale)",
                  s.critic_loss, kMaxValueLoss);
    throw RuntimeError(buf);
  }
  s.critic_grad_norm = settings_.max_grad_norm > 0
                           ? critic_store_.clip_grad_norm(settings_.max_grad_norm)
                           : critic_store_.grad_norm();
  require_finite(s.critic_grad_norm, "critic gradient");
  critic_adam_->step();

  if (participate) s.actor_loss = actor_loss_grad(batch);
  if (reducer_) {
    std::vector<double> st = {s.actor_loss};
    average_gradients(*reducer_, actor_store_, st, participate);
    s.actor_loss = st[0];
  }
  require_finite(s.actor_loss, "actor loss");
  s.actor_grad_norm = settings_.max_grad_norm > 0
                          ? actor_store_.clip_grad_norm(settings_.max_grad_norm)
                          : actor_store_.grad_norm();
  require_finite(s.actor_grad_norm, "actor gradient");
  actor_adam_->step();

  soft_update_targets();
  s.grad_steps = 1;
  return s;
}

std::string OffPolicyLearner::architecture() const {
  std::ostringstream os;
  os << settings_.name << "(agents=" << settings_.max_agents << ",obs=" << settings_.obs_dim
     << ",hidden=" << settings_.hidden << ",a=[" << settings_.action_min << ","
     << settings_.action_max << "])+targets+adam2";
  return os.str();
}

std::vector<nn::StateTensors> OffPolicyLearner::tensors() {
  return {{"actor", &actor_store_, actor_adam_.get()},
          {"critic", &critic_store_, critic_adam_.get()},
          {"target_actor", &actor_targ_store_, nullptr},
          {"target_critic", &critic_targ_store_, nullptr}};
}

void OffPolicyLearner::save(const std::string& file, const std::string& blob) {
  nn::save_state_checkpoint(file, tensors(), architecture(), blob);
}

std::string OffPolicyLearner::load(const std::string& file) {
  return nn::load_state_checkpoint(file, tensors(), architecture(), "an off-policy");
}

}  // namespace cavg::rl
