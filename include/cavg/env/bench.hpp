// Env step benchmark (interface.md `cavg bench`): the env step of ring-v2 against a bare libsumo
// step of the same network.
#pragma once

#include <string>

namespace cavg::env {

struct EnvBenchResult {
  int steps = 0;                 ///< timed steps of each run
  double env_step_us = 0.0;      ///< SumoMultiAgentEnv::step, mean wall time (microseconds)
  double sumo_step_us = 0.0;     ///< bare Simulation::step with SUMO's own IDM driving everyone
  double ratio = 0.0;            ///< env_step_us / sumo_step_us
  double env_steps_per_s = 0.0;  ///< 1e6 / env_step_us
  std::string sumo_version;
};

/// Measures, in one call and one process (the session is closed between the two runs):
///  1. ring-v2 env: ring 230 m, 22 vehicles, 17 CAVs obeying zero actions, humans under the
///     project's IDM with noise 0.2, observations, adjacency and reward computed every step;
///  2. bare SUMO: the same generated network and initial vehicles, no commands, SUMO's IDM vType
///     drives everything, only Simulation::step is timed. Every 50 steps (untimed) each vehicle
///     gets the loop route of its current edge, so all 22 stay on the ring for the whole run (the
///     routes themselves end after two laps).
/// Each run does `warmup_steps` untimed steps first, then `steps` timed steps. Network files go
/// to `work_dir`. Requires that no other libsumo session is alive in the process.
EnvBenchResult run_env_bench(const std::string& work_dir, int steps = 3000, int warmup_steps = 300,
                             const std::string& netconvert = "netconvert");

}  // namespace cavg::env
