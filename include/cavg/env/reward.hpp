// Shared rewards (method.md section 1) and the default collision penalty. Pure functions.
#pragma once

#include "cavg/common/config.hpp"

namespace cavg::scenario {
struct ScenarioFacts;  // cavg/scenario/compiled.hpp
}

namespace cavg::env {

struct RewardParams {
  bool merge = false;  ///< merge form (headway term) instead of ring / figure-eight form
  /// From cfg and the reward form of its scenario's registry entry (ScenarioFacts::merge_reward).
  double w_v = 2.0, w_a = 4.0, w_h = 0.1;
  double target_speed_mps = 30.0 / 3.6;  ///< v_T
  double accel_threshold_mps2 = 0.0;     ///< a_hat
  double t_min_s = 1.0;
  bool waiting_at_zero = false;  ///< merge: v_bar with the waiting vehicles at 0 m/s
  static RewardParams from(const Config& cfg);
  /// The same from the env's section and the scenario's facts (its merge_reward).
  static RewardParams from(const EnvConfig& env, const scenario::ScenarioFacts& facts);
};

/// Ring / figure eight: -w_v (v_T - v_bar) + w_a (a_hat - a_bar).
double closed_reward(const RewardParams& p, double v_bar_mps, double a_bar_mps2);
/// Merge: -w_v (v_T - v_bar) + w_h min((h_bar - t_min) / t_min, 0); without any CAV headway
/// sample (has_headway false) the headway term is 0.
double merge_reward(const RewardParams& p, double v_bar_mps, double h_bar_s, bool has_headway);

/// Bounds of one step's reward given that every speed lies in [0, v_cap] and every commanded |a|
/// in [0, a_abs_max]; the merge headway term lies in [-w_h, 0] because h_bar >= 0.
void per_step_reward_bounds(const RewardParams& p, double v_cap_mps, double a_abs_max_mps2,
                            double& lo, double& hi);

/// Default collision penalty P = -(H * (|lo| + max(hi, 0)) + 1) with lo, hi from
/// per_step_reward_bounds. Any episode that crashes at step k <= H returns at most
/// k * max(hi, 0) + P < H * min(lo, 0) <= the return of any full episode, so crashing is always
/// worse than driving on to the horizon.
double default_collision_penalty(const RewardParams& p, int horizon, double v_cap_mps,
                                 double a_abs_max_mps2);

}  // namespace cavg::env
