// The one fake MultiAgentEnv of the tests (rl, rl_offpolicy, mpi): small and deterministic. Slot i
// has a target c_i; the shared reward is -mean_i |clip(a_i) - c_i| (or the squared error) over the
// alive slots, plus a collision penalty. With churn, slots appear and leave during an episode (a
// vacated slot never revives). Observation of slot i: [c_i, step / horizon, scale * i /
// max_agents]. Neighbours: the slot itself, then the other alive slots nearest in target with
// weights depending on the target difference (so neighbour counts vary), or the slot alone.
// Applied (clipped) actions of alive slots are recorded for the exploration tests.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/env/multi_agent_env.hpp"

namespace cavg::rl::test {

struct FakeEnvSettings {
  int max_agents = 4;
  int obs_dim = 3;
  int max_neighbors = 2;
  int horizon = 6;
  float action_min = -1.0f, action_max = 1.0f;
  bool churn = true;  ///< slots appear and leave (see alive_at())
  /// Slot i's target is targets[i % size()]; empty: drawn per episode from its seed in
  /// [-0.6, 0.6).
  std::vector<float> targets;
  bool squared_error = false;       ///< reward from (a - c)^2 rather than |a - c|
  bool nearest_neighbors = true;    ///< false: every slot's only neighbour is itself
  float slot_feature_scale = 0.5f;  ///< obs(i, 2) = scale * i / max_agents
  bool seed_delays_entry = true;    ///< with churn, slots 3 mod 4 enter at step 1 + seed % 2
  int collide_at_step = -1;  ///< >= 1: episodes with an even seed end by collision at this step
  float collision_penalty = -5.0f;
  int nan_after_resets = -1;  ///< >= 0: rewards are NaN in every episode after this many resets
};

/// The fake the off-policy tests were written for: four fixed targets, the squared error, one
/// neighbour slot (the slot itself), and the fourth slot entering at step 1.
inline FakeEnvSettings offpolicy_settings() {
  FakeEnvSettings s;
  s.max_neighbors = 1;
  s.targets = {-0.5f, -0.2f, 0.1f, 0.4f};
  s.squared_error = true;
  s.nearest_neighbors = false;
  s.slot_feature_scale = 1.0f;
  s.seed_delays_entry = false;
  return s;
}

class FakeEnv final : public env::MultiAgentEnv {
 public:
  explicit FakeEnv(const FakeEnvSettings& s) : s_(s) {
    dims_.max_agents = s.max_agents;
    dims_.obs_dim = s.obs_dim;
    dims_.max_neighbors = s.max_neighbors;
    dims_.action_min = s.action_min;
    dims_.action_max = s.action_max;
    dims_.horizon = s.horizon;
    const int a = s.max_agents, k = dims_.neighbor_slots();
    out_.obs.setZero(a, s.obs_dim);
    out_.central_obs.setZero(1, dims_.central_obs_dim());
    out_.alive.setZero(a);
    out_.nbr_idx.setConstant(a, k, -1);
    out_.nbr_w.setZero(a, k);
    target_.setZero(a);
    if (!s.targets.empty())
      for (int i = 0; i < a; ++i) target_(i) = s.targets[i % s.targets.size()];
  }
  const env::EnvDims& dims() const override { return dims_; }
  const env::EnvOutput& output() const override { return out_; }
  const std::vector<env::VehicleRecord>& vehicles() const override { return vehicles_; }
  int vehicle_count() const override { return 0; }
  void set_cav_control(bool) override {}

  /// Slot i's target in the current episode.
  float target(int i) const { return target_(i); }
  int resets() const { return resets_; }
  /// Every applied (clipped) action of an alive slot, in order.
  const std::vector<float>& applied() const { return applied_; }

  const env::EnvOutput& reset(std::uint64_t seed) override {
    seed_ = seed;
    ++resets_;
    if (s_.targets.empty()) {
      std::mt19937_64 rng(seed);
      for (int i = 0; i < s_.max_agents; ++i) {
        const double u = static_cast<double>(rng() >> 11) / 9007199254740992.0;
        target_(i) = static_cast<float>(-0.6 + 1.2 * u);
      }
    }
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
      const double d = a - target_(i);
      err += s_.squared_error ? d * d : std::abs(d);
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
      case 0:
        return true;
      case 1:
        return k < h - 2;  // leaves
      case 2:
        return k >= 2;  // appears
      default:  // appears, then leaves
        return k >= 1 + (s_.seed_delays_entry ? static_cast<int>(seed_ % 2) : 0) &&
               k < 3 + static_cast<int>(seed_ % 3);
    }
  }

 private:
  void publish() {
    const int a = s_.max_agents, od = s_.obs_dim, k = dims_.neighbor_slots();
    out_.step = step_;
    out_.obs.setZero();
    out_.nbr_idx.setConstant(-1);
    out_.nbr_w.setZero();
    for (int i = 0; i < a; ++i) out_.alive(i) = alive_at(i, step_) ? 1.0f : 0.0f;
    for (int i = 0; i < a; ++i) {
      if (out_.alive(i) < 0.5f) continue;
      out_.obs(i, 0) = target_(i);
      if (od > 1) out_.obs(i, 1) = static_cast<float>(step_) / s_.horizon;
      if (od > 2) out_.obs(i, 2) = s_.slot_feature_scale * static_cast<float>(i) / a;
      out_.nbr_idx(i, 0) = i;
      out_.nbr_w(i, 0) = 1.0f;
      if (!s_.nearest_neighbors) continue;
      std::vector<std::pair<float, int>> near;
      for (int j = 0; j < a; ++j) {
        if (j != i && out_.alive(j) > 0.5f) near.push_back({std::abs(target_(i) - target_(j)), j});
      }
      std::sort(near.begin(), near.end());
      for (int c = 0; c + 1 < k && c < static_cast<int>(near.size()); ++c) {
        const float d = near[c].first;
        out_.nbr_idx(i, c + 1) = near[c].second;
        out_.nbr_w(i, c + 1) = std::exp(-d * d / 0.5f) * (1.0f + d);
      }
    }
    for (int i = 0; i < a; ++i) {
      out_.central_obs.block(0, i * od, 1, od) = out_.obs.row(i);
      out_.central_obs(0, a * od + i) = out_.alive(i);
    }
  }

  FakeEnvSettings s_;
  env::EnvDims dims_;
  env::EnvOutput out_;
  std::vector<env::VehicleRecord> vehicles_;
  std::vector<float> applied_;
  Eigen::VectorXf target_;
  std::uint64_t seed_ = 0;
  int step_ = 0;
  int resets_ = 0;
};

}  // namespace cavg::rl::test
