// The uniform-flow equilibrium of Flow's IDM on a closed lane (scenarios.md section 2): the speed
// at which n identical human vehicles, evenly spaced, neither speed up nor slow down. Pure maths
// of the human driver's parameters; here, below sim, so that the scenario registry (the ring's
// summary field) and the sim tests use the one implementation.
#pragma once

#include "cavg/common/config.hpp"

namespace cavg::scenario {

/// The equilibrium speed (m/s) of `n` vehicles of length `veh_length_m` on a closed lane of
/// `length_m`: solves s = (s0 + v T) / sqrt(1 - (v/v0)^delta) with s = L/n - length, by 200
/// bisection steps on [0, v0]. 0 when the gap s is at most s0.
double idm_equilibrium_speed(const HumanConfig& h, double length_m, int n, double veh_length_m);

}  // namespace cavg::scenario
