#include "cavg/scenario/equilibrium.hpp"

#include <algorithm>
#include <cmath>

namespace cavg::scenario {

double idm_equilibrium_speed(const HumanConfig& h, double length_m, int n, double veh_length_m) {
  const double s_gap = length_m / n - veh_length_m;
  if (s_gap <= h.s0_m) return 0.0;
  // The gap a speed needs, (s0 + v T) / sqrt(1 - (v/v0)^delta), increases on [0, v0).
  double lo = 0, hi = h.v0_mps;
  for (int it = 0; it < 200; ++it) {
    const double v = 0.5 * (lo + hi);
    const double need = (h.s0_m + v * h.time_headway_s) /
                        std::sqrt(std::max(1e-12, 1 - std::pow(v / h.v0_mps, h.delta)));
    (need < s_gap ? lo : hi) = v;
  }
  return 0.5 * (lo + hi);
}

}  // namespace cavg::scenario
