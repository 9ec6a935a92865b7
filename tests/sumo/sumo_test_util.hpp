// Helpers of the real-SUMO tests: configs built in code and a scratch directory per test.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "cavg/common/config.hpp"

namespace cavg::testing {

/// A fresh directory under the system temp dir, named after the running test.
inline std::string scratch_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path p = std::filesystem::temp_directory_path() /
                                  ("cavg_sumo_" + std::string(info->test_suite_name()) + "_" +
                                   info->name() + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

/// Ring of `length_m` with 22 vehicles, `n_cav` CAVs, noise `noise_std`.
inline Config ring_config(double length_m, int n_cav, double noise_std) {
  Config c;
  c.scenario.name = "ring";
  c.scenario.ring.length_min_m = c.scenario.ring.length_max_m = length_m;
  c.traffic.vehicles = 22;
  c.traffic.penetration = n_cav / 22.0;
  c.traffic.max_agents = 22;
  c.human.noise_std = noise_std;
  c.env.warmup_steps = 0;
  c.env.horizon = 100;
  c.env.action_min_mps2 = -1.0;
  c.env.action_max_mps2 = 1.0;
  return c;
}

/// The scenario's config with its defaults (scenario-dependent keys of config.cpp, e.g. the
/// calibrated human vTypes of scenarios.md section 7), as a config file naming only the scenario
/// gets them.
inline Config scenario_defaults(const char* name) {
  return parse_config(std::string("scenario: {name: ") + name + "}\n", "test");
}

inline Config eight_config() {
  Config c = scenario_defaults("figure_eight");
  c.traffic.vehicles = 14;
  c.traffic.penetration = 0.5;
  c.traffic.max_agents = 14;
  c.env.warmup_steps = 0;
  c.env.horizon = 100;
  c.env.action_min_mps2 = -3.0;
  c.env.action_max_mps2 = 3.0;
  c.env.target_speed_mps = 25.0 / 3.6;
  return c;
}

inline Config merge_config(double inflow_vph, double penetration) {
  Config c = scenario_defaults("merge");
  c.scenario.merge.inflow_vph = inflow_vph;
  c.traffic.penetration = penetration;
  c.traffic.max_agents = 20;
  c.env.warmup_steps = 1200;
  c.env.horizon = 100;
  c.env.action_min_mps2 = -1.5;
  c.env.action_max_mps2 = 1.5;
  c.env.w_v = 1.0;
  return c;
}

}  // namespace cavg::testing
