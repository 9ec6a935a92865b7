// Pieces of cavg bench (split from cmd_bench.cpp).
#pragma once

#include <string>

#include "cavg/common/json.hpp"
#include "cavg/common/spread.hpp"

namespace cavg::cli {

/// {median, min, max, n} of a spread.
JsonObject spread_json(const Spread& s);

/// The off-policy training figure on ring-v2: per repetition, MARL-CAVG's on-policy training
/// (2 updates of one 1000-step episode, updates included) and then MADDPG and DDPG with one
/// gradient step per env step (one 1000-step episode timed after the warm start), each on a
/// fresh env of the same generated network in `work`; the cost of an off-policy env step as a
/// multiple of the on-policy one, taken within each repetition. Printed unless `json`.
JsonObject bench_offpolicy_figure(const std::string& work, bool json, int reps);

}  // namespace cavg::cli
