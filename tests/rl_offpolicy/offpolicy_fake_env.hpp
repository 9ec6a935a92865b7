// A small deterministic MultiAgentEnv for the off-policy tests. Slot i has a fixed target c_i
// (settings.targets, repeated); the shared reward is -mean_i (clip(a_i) - c_i)^2 over the alive
// slots (absolute error with `abs_reward`). With churn, slots appear and leave during an episode
// (a vacated slot never revives). Observation of slot i: [c_i, step / horizon, i / max_agents].
// Applied actions of alive slots are recorded for the exploration tests.
#pragma once


#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/env/multi_agent_env.hpp"

namespace cavg::rl::offtest {

struct FakeSettings {
  int max_agents = 4;
  int obs_dim = 3;
  int horizon = 6;
  float action_min = -1.0f, action_max = 1.0f;
  bool churn = true;
  bool abs_reward = false;
  std::vector<float> targets = {-0.5f, -0.2f, 0.1f, 0.4f};
  int collide_at_step = -1;  ///< >= 1: episodes with an even seed end by collision at this step
  float collision_penalty = -5.0f;
  int nan_after_resets = -1;  ///< >= 0: rewards are NaN in every episode after this many resets
};

class FakeEnv final : public env::MultiAgentEnv {
 public:
  explicit FakeEnv(const FakeSettings& s) : s_(s) {
    dims_.max_agents = s.max_agents;
    dims_.obs_dim = s.obs_dim;
    dims_.max_neighbors = 1;
    dims_.action_min = s.action_min;
    dims_.action_max = s.action_max;
    dims_.horizon = s.horizon;
    const int a = s.max_agents;
    out_.obs.setZero(a, s.obs_dim);
    out_.central_obs.setZero(1, dims_.central_obs_dim());
    out_.alive.setZero(a);
    out_.nbr_idx.setConstant(a, 2, -1);
    out_.nbr_w.setZero(a, 2);
  }
  const env::EnvDims& dims() const override { return dims_; }
  const env::EnvOutput& output() const override { return out_; }
  const std::vector<env::VehicleRecord>& vehicles() const override { return vehicles_; }
  int vehicle_count() const override { return 0; }
  void set_cav_control(bool) override {}

  float target(int i) const { return s_.targets[i % s_.targets.size()]; }
  int resets() const { return resets_; }
  /// Every applied (clipped) action of an alive slot, in order.
  const std::vector<float>& applied() const { return applied_; }

  const env::EnvOutput& reset(std::uint64_t seed) override {
    seed_ = seed;
    ++resets_;
    step_ = 0;
    out_.reward = 0.0f;
    out_.done = out_.collided = false;
    out_.info = env::StepInfo{};
    publish();
    return out_;
  }

  const env::EnvOutput& step(const Eigen::Ref<const Eigen::VectorXf>& actions) override {
    double err = 0.0, acc = 0.0;
    int n = 0;
    for (int i = 0; i < s_.max_agents; ++i) {
      if (out_.alive(i) < 0.5f) continue;
      const float a = std::clamp(actions(i), s_.action_min, s_.action_max);
      applied_.push_back(a);
      const double d = a - target(i);
      err += s_.abs_reward ? std::abs(d) : d * d;
      acc += std::abs(a);
      ++n;
    }
    ++step_;
    float r = n > 0 ? static_cast<float>(-err / n) : 0.0f;
    out_.collided = s_.collide_at_step > 0 && step_ == s_.collide_at_step && seed_ % 2 == 0;
    if (out_.collided) r += s_.collision_penalty;
    if (s_.nan_after_resets >= 0 && resets_ > s_.nan_after_resets) {
      r = std::numeric_limits<float>::quiet_NaN();
    }
    out_.reward = r;
    out_.done = out_.collided || step_ >= s_.horizon;
    out_.info.mean_speed_mps = 10.0 + r;
    out_.info.cav_accel_abs_mps2 = n > 0 ? acc / n : 0.0;
    out_.info.collisions = out_.collided ? 1 : 0;
    out_.info.cavs = n;
    out_.info.vehicles = n;
    out_.info.time_s = 0.1 * step_;
    publish();
    return out_;
  }

  /// Slot i's presence at decision step k of the current episode.
  bool alive_at(int i, int k) const {
    if (!s_.churn) return true;
    const int h = s_.horizon;
    switch (i % 4) {
      case 0: return true;
      case 1: return k < h - 2;  // leaves
      case 2: return k >= 2;     // appears
      default: return k >= 1 && k < 3 + static_cast<int>(seed_ % 3);  // appears, then leaves
    }
  }

 private:
  void publish() {
    const int a = s_.max_agents, od = s_.obs_dim;
    out_.step = step_;
    out_.obs.setZero();
    out_.nbr_idx.setConstant(-1);
    out_.nbr_w.setZero();
    for (int i = 0; i < a; ++i) {
      out_.alive(i) = alive_at(i, step_) ? 1.0f : 0.0f;
      if (out_.alive(i) < 0.5f) continue;
      out_.obs(i, 0) = target(i);
      if (od > 1) out_.obs(i, 1) = static_cast<float>(step_) / s_.horizon;
      if (od > 2) out_.obs(i, 2) = static_cast<float>(i) / a;
      out_.nbr_idx(i, 0) = i;
      out_.nbr_w(i, 0) = 1.0f;
    }
    for (int i = 0; i < a; ++i) {
      out_.central_obs.block(0, i * od, 1, od) = out_.obs.row(i);
      out_.central_obs(0, a * od + i) = out_.alive(i);
    }
  }

  FakeSettings s_;
  env::EnvDims dims_;
  env::EnvOutput out_;
  std::vector<env::VehicleRecord> vehicles_;
  std::vector<float> applied_;
  std::uint64_t seed_ = 0;
  int step_ = 0;
  int resets_ = 0;
};

/// A small off-policy config for the fake env.
inline Config small_config(MethodName method) {
  Config cfg;
  cfg.source = "offpolicy_test.yaml";
  cfg.seed = 11;
  cfg.method.name = method;
  cfg.model.hidden = 16;
  cfg.train.episodes = 6;
  cfg.train.lr = 3e-3;
  cfg.train.gamma = 0.9;
  cfg.train.tau = 0.05;
  cfg.train.batch_size = 8;
  cfg.train.replay_size = 20;
  cfg.train.exploration_std = 0.2;
  cfg.train.warm_start_steps = 10;
  cfg.train.update_every_steps = 1;  // a gradient step per env step (the tests count them)
  cfg.train.max_grad_norm = 1.0;
  cfg.train.checkpoint_every = 2;
  cfg.train.reward_scale = 1.0;  // the fake rewards are O(1) already
  cfg.env.sim_step_s = 0.1;
  cfg.env.sims_per_step = 1;
  return cfg;
}

}  // namespace cavg::rl::offtest
