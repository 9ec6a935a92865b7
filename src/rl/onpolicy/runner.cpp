#include "rl/onpolicy/runner.hpp"

#include <chrono>

#include "cavg/common/seeds.hpp"

namespace cavg::rl {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
}  // namespace

OnPolicyRunner::OnPolicyRunner(const Config& cfg, env::MultiAgentEnv& env, int rank)
    : cfg_(cfg),
      env_(env),
      rank_(rank),
      act_rng_(derive_seed(cfg.seed, SeedStream::kPolicy, 0, static_cast<std::uint64_t>(rank))) {
  const env::EnvDims& dims = env.dims();
  policy_ = make_policy(cfg, dims, derive_seed(cfg.seed, SeedStream::kInit, 0));
  policy_->noise().set_rho(cfg.train.noise_anticorrelation);
  const int rows_per_frame = policy_->units_per_frame() == 1 ? 1 : dims.max_agents;
  learner_ = std::make_unique<PpoLearner>(
      *policy_, ppo_settings_from_config(cfg.train, cfg.train.ppo, rows_per_frame),
      derive_seed(cfg.seed, SeedStream::kMinibatch, 0, static_cast<std::uint64_t>(rank)));
  const int capacity = std::max(1, cfg.train.episodes_per_update) * std::max(1, dims.horizon);
  buffer_ = std::make_unique<RolloutBuffer>(dims, policy_->units_per_frame(), capacity);
  const int units = policy_->units_per_frame();
  umask_.setZero(units);
  next_mask_.setZero(units);
  nv_.setZero(units);
  applied_.setZero(dims.max_agents);
}

std::vector<run::EpisodeMetrics> OnPolicyRunner::collect(int first_episode, int count,
                                                         int max_steps) {
  const env::EnvDims& dims = env_.dims();
  const double step_s = cfg_.env.sim_step_s * cfg_.env.sims_per_step;
  buffer_->clear();
  std::vector<run::EpisodeMetrics> metrics;
  run::EpisodeAccumulator acc;
  for (int e = first_episode; e < first_episode + count; ++e) {
    const std::uint64_t seed = derive_seed(cfg_.seed, SeedStream::kTrainEpisodes, e,
                                            static_cast<std::uint64_t>(rank_));
    Clock::time_point t0 = Clock::now();
    cur_ = env_.reset(seed);
    policy_->noise().reset();
    const double reset_time = seconds_since(t0);
    sim_s += reset_time;
    reset_s += reset_time;
    acc.begin(seed);
    int ep_steps = 0;
    for (;;) {
      t0 = Clock::now();
      policy_->act(cur_, &act_rng_, act_);
      inference_s += seconds_since(t0);
      policy_->unit_mask(cur_.alive, umask_);
      samples += static_cast<std::int64_t>(umask_.sum());
      const int frame = buffer_->add(cur_, act_, umask_);
      // The sample is clipped to the bounds before it is applied; the buffer keeps it unclipped.
      applied_ = act_.actions.cwiseMax(dims.action_min).cwiseMin(dims.action_max);
      const double busy0 = env_.sim_busy_s();
      t0 = Clock::now();
      const env::EnvOutput& nx = env_.step(applied_);
      sim_s += seconds_since(t0);
      sumo_s += env_.sim_busy_s() - busy0;
      acc.add(nx);
      ++ep_steps;
      ++steps;
      const bool end =
          nx.done || ep_steps >= dims.horizon || (max_steps > 0 && ep_steps >= max_steps);
      const bool terminal = nx.done && nx.collided;
      policy_->unit_mask(nx.alive, next_mask_);
      next_values(nx, terminal);
      buffer_->set_outcome(frame, nx.reward * static_cast<float>(cfg_.train.reward_scale), end, nv_, next_mask_);
      if (end) break;
      cur_ = nx;
    }
    metrics.push_back(acc.finish(step_s));
  }
  return metrics;
}

// V(s_(t+1)) into nv_ (0 after a terminal step), with the graph of s_t held fixed: agents present
// at both steps only. A view: s_(t+1)'s observations with s_t's graph, nothing copied but the
// alive mask.
void OnPolicyRunner::next_values(const env::EnvOutput& nx, bool terminal) {
  if (terminal) {
    nv_.setZero();
    return;
  }
  const Clock::time_point t0 = Clock::now();
  next_alive_ = cur_.alive.cwiseProduct(nx.alive);
  FrameInputs next_in = FrameInputs::of(nx);
  next_in.alive = &next_alive_;
  next_in.nbr_idx = &cur_.nbr_idx;
  next_in.nbr_w = &cur_.nbr_w;
  policy_->values(next_in, nv_);
  inference_s += seconds_since(t0);
}

PpoStats OnPolicyRunner::update(int update_index) {
  const Clock::time_point t0 = Clock::now();
  PpoStats s = learner_->update(*buffer_, update_index);
  update_s += seconds_since(t0);
  return s;
}

}  // namespace cavg::rl
