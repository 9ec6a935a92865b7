#include "cavg/sim/idm.hpp"

#include <algorithm>
#include <cmath>

#include "cavg/common/seeds.hpp"

namespace cavg::sim {

IdmParams IdmParams::from(const HumanConfig& h) {
  IdmParams p;
  p.v0_mps = h.v0_mps;
  p.time_headway_s = h.time_headway_s;
  p.a_max_mps2 = h.a_max_mps2;
  p.b_mps2 = h.b_mps2;
  p.delta = h.delta;
  p.s0_m = h.s0_m;
  p.noise_std_mps2 = h.noise_std;
  p.noise_scaling = h.noise_scaling;
  return p;
}

double idm_accel(const IdmParams& p, double v_mps, double v_lead_mps, double gap_m,
                 bool has_leader) {
  const double r = v_mps / p.v0_mps;
  const double free_term = 1.0 - (p.delta == 4.0 ? (r * r) * (r * r) : std::pow(r, p.delta));
  if (!has_leader) return p.a_max_mps2 * free_term;
  const double s = std::max(gap_m, 1e-3);
  const double dyn = v_mps * p.time_headway_s +
                     v_mps * (v_mps - v_lead_mps) / (2.0 * std::sqrt(p.a_max_mps2 * p.b_mps2));
  const double s_star = p.s0_m + std::max(0.0, dyn);
  const double ratio = s_star / s;
  return p.a_max_mps2 * (free_term - ratio * ratio);
}

double idm_noise_std(const IdmParams& p, double dt_s) {
  return p.noise_scaling == NoiseScaling::kSqrtDt ? std::sqrt(dt_s) * p.noise_std_mps2
                                                  : p.noise_std_mps2;
}

std::uint64_t stream_seed(std::uint64_t episode_seed, EpisodeStream stream) {
  return mix64(mix64(episode_seed) ^ static_cast<std::uint64_t>(stream));
}

}  // namespace cavg::sim
