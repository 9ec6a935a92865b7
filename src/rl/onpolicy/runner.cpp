#include "rl/onpolicy/runner.hpp"

#include <chrono>

#include "cavg/common/seeds.hpp"
#include "cavg/nn/lanes.hpp"

namespace cavg::rl {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// A critic job still running when collect() returns or throws would outlive the frame it writes.
struct WaitOnExit {
  WaitOnExit() = default;
  WaitOnExit(const WaitOnExit&) = delete;
  WaitOnExit& operator=(const WaitOnExit&) = delete;
  ~WaitOnExit() {
    try {
      nn::wait_background();
    } catch (...) {  // the error already propagates, or the caller's wait rethrows it
    }
  }
};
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
  const WaitOnExit wait_on_exit;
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
      policy_->act(cur_, &act_rng_, act_, /*with_value=*/false);  // the critic: start_values()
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
      buffer_->set_outcome(frame, nx.reward * static_cast<float>(cfg_.train.reward_scale), end,
                           next_mask_);
      t0 = Clock::now();
      start_values(frame, nx, terminal);
      inference_s += seconds_since(t0);
      if (end) break;
      cur_ = nx;
    }
    metrics.push_back(acc.finish(step_s));
  }
  const Clock::time_point t0 = Clock::now();
  nn::wait_background();  // the last frame's values
  inference_s += seconds_since(t0);
  return metrics;
}

// The critic's passes of `frame` as a background job (nn/lanes.hpp): V(s_t) and V(s_(t+1)) with
// the graph of s_t held fixed (agents present at both steps only; 0 after a terminal step), into
// the buffer's row. They are not needed for the next action, so with 2 threads they run beside
// the actor and SUMO. The job reads copies of s_t and s_(t+1), taken once the previous job is
// done.
void OnPolicyRunner::start_values(int frame, const env::EnvOutput& nx, bool terminal) {
  nn::wait_background();
  job_cur_.obs = cur_.obs;
  job_cur_.central_obs = cur_.central_obs;
  job_cur_.alive = cur_.alive;
  job_cur_.nbr_idx = cur_.nbr_idx;
  job_cur_.nbr_w = cur_.nbr_w;
  job_next_obs_ = nx.obs;
  job_next_central_ = nx.central_obs;
  next_alive_ = cur_.alive.cwiseProduct(nx.alive);
  nn::run_in_background([this, frame, terminal] {
    policy_->values(FrameInputs::of(job_cur_), value_);
    if (terminal) {
      nv_.setZero(policy_->units_per_frame());
    } else {
      const FrameInputs next{&job_next_obs_, &job_next_central_, &next_alive_, &job_cur_.nbr_idx,
                             &job_cur_.nbr_w};
      policy_->values(next, nv_);
    }
    buffer_->set_values(frame, value_, nv_);
  });
}

PpoStats OnPolicyRunner::update(int update_index) {
  const Clock::time_point t0 = Clock::now();
  PpoStats s = learner_->update(*buffer_, update_index);
  update_s += seconds_since(t0);
  return s;
}

}  // namespace cavg::rl
