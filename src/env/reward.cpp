#include "cavg/env/reward.hpp"

#include <algorithm>
#include <cmath>

#include "cavg/scenario/registry.hpp"

namespace cavg::env {

RewardParams RewardParams::from(const Config& cfg) {
  scenario::ScenarioFacts facts;
  scenario::scenario_entry(cfg).facts(cfg, facts);
  return from(cfg.env, facts);
}

RewardParams RewardParams::from(const EnvConfig& env, const scenario::ScenarioFacts& facts) {
  return {.merge = facts.merge_reward,
          .w_v = env.w_v,
          .w_a = env.w_a,
          .w_h = env.w_h,
          .target_speed_mps = env.target_speed_mps,
          .accel_threshold_mps2 = env.accel_threshold_mps2,
          .t_min_s = env.t_min_s,
          .waiting_at_zero = env.reward_waiting_at_zero};
}

double closed_reward(const RewardParams& p, double v_bar_mps, double a_bar_mps2) {
  return -p.w_v * (p.target_speed_mps - v_bar_mps) + p.w_a * (p.accel_threshold_mps2 - a_bar_mps2);
}

double merge_reward(const RewardParams& p, double v_bar_mps, double h_bar_s, bool has_headway) {
  const double h_term = has_headway ? std::min((h_bar_s - p.t_min_s) / p.t_min_s, 0.0) : 0.0;
  return -p.w_v * (p.target_speed_mps - v_bar_mps) + p.w_h * h_term;
}

void per_step_reward_bounds(const RewardParams& p, double v_cap_mps, double a_abs_max_mps2,
                            double& lo, double& hi) {
  const double v_lo = -std::abs(p.w_v) * p.target_speed_mps;  // v_bar = 0
  const double v_hi = std::abs(p.w_v) * (v_cap_mps - p.target_speed_mps);
  if (p.merge) {
    lo = v_lo - std::abs(p.w_h);
    hi = v_hi;
  } else {
    lo = v_lo + std::abs(p.w_a) * (p.accel_threshold_mps2 - a_abs_max_mps2);
    hi = v_hi + std::abs(p.w_a) * p.accel_threshold_mps2;
  }
  lo = std::min(lo, hi);
}

double default_collision_penalty(const RewardParams& p, int horizon, double v_cap_mps,
                                 double a_abs_max_mps2) {
  double lo = 0.0, hi = 0.0;
  per_step_reward_bounds(p, v_cap_mps, a_abs_max_mps2, lo, hi);
  return -(static_cast<double>(horizon) * (std::abs(lo) + std::max(hi, 0.0)) + 1.0);
}

}  // namespace cavg::env
