// Flow's intelligent driver model (scenarios.md section 1), computed by the project each step and
// applied as a next-speed command. Pure functions: no SUMO.
#pragma once

#include <cstdint>
#include <random>

#include "cavg/common/config.hpp"

namespace cavg::sim {

struct IdmParams {
  double v0_mps = 30.0;
  double time_headway_s = 1.0;  ///< T
  double a_max_mps2 = 1.0;
  double b_mps2 = 1.5;
  double delta = 4.0;
  double s0_m = 2.0;
  double noise_std_mps2 = 0.2;
  NoiseScaling noise_scaling = NoiseScaling::kPerStep;
  static IdmParams from(const HumanConfig& h);
};

/// Noise-free IDM acceleration (m/s^2):
/// a = a_max [1 - (v/v0)^delta - (s*/s)^2], s* = s0 + max(0, v T + v (v - v_lead) / (2 sqrt(a_max b)))
/// with s = max(gap_m, 1e-3) the bumper-to-bumper gap. Without a leader (has_leader false) s* = 0,
/// so only the free-road term remains.
double idm_accel(const IdmParams& p, double v_mps, double v_lead_mps, double gap_m, bool has_leader);

/// Standard deviation of the additive Gaussian acceleration noise for one step of `dt_s`:
/// per_step: noise_std; sqrt_dt: sqrt(dt) * noise_std (Flow's later form).
double idm_noise_std(const IdmParams& p, double dt_s);

/// The speed command of one step: max(v + a dt, 0).
inline double next_speed(double v_mps, double a_mps2, double dt_s) {
  const double v = v_mps + a_mps2 * dt_s;
  return v > 0.0 ? v : 0.0;
}

// The uniform-flow equilibrium speed: scenario::idm_equilibrium_speed() (the scenario layer's
// ring summary reads it, below sim).

/// Random streams of one episode, all derived from the episode seed with cavg::mix64 (splitmix64):
///   stream_seed(seed, s) = mix64(mix64(seed) ^ s)
///   SUMO --seed       = stream_seed(seed, kSumo) % 2^31   (SUMO takes a non-negative int)
///   IDM noise RNG     = std::mt19937_64(stream_seed(seed, kNoise))
///   ring length draw  = std::mt19937_64(stream_seed(seed, kRingLength))
enum class EpisodeStream : std::uint64_t { kSumo = 1, kNoise = 2, kRingLength = 3 };
std::uint64_t stream_seed(std::uint64_t episode_seed, EpisodeStream stream);

}  // namespace cavg::sim
