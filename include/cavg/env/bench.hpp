// Env step benchmark (interface.md `cavg bench`): the env step of ring-v2 against a bare libsumo
// step of the same network.
#pragma once

#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/common/spread.hpp"

namespace cavg::env {

struct EnvBenchResult {
  int steps = 0;                 ///< timed steps of each block
  int reps = 0;                  ///< env blocks and bare-SUMO blocks, interleaved
  double env_step_us = 0.0;      ///< SumoMultiAgentEnv::step, median over blocks (microseconds)
  double sumo_step_us = 0.0;     ///< bare Simulation::step with SUMO's own IDM driving everyone
  double ratio = 0.0;            ///< median of the per-repetition ratios env / bare
  double env_steps_per_s = 0.0;  ///< 1e6 / env_step_us
  Spread env_us, sumo_us, ratios, steps_per_s;  ///< median with min-max of each figure
  std::vector<double> env_us_reps, sumo_us_reps;  ///< per block, in run order
  std::string sumo_version;
};

/// Measures, in one call and one process, `reps` repetitions of an env block and a bare-SUMO
/// block, interleaved (env first in even repetitions, bare first in odd ones, so that a drift of
/// the machine's speed weighs on both); each block starts its own session and closes it:
///  1. ring-v2 env: ring 230 m, 22 vehicles, 17 CAVs obeying zero actions, humans under the
///     project's IDM with noise 0.2, observations, adjacency and reward computed every step;
///  2. bare SUMO: the same generated network and initial vehicles, no commands, SUMO's IDM vType
///     drives everything, only Simulation::step is timed. Every 50 steps (untimed) each vehicle
///     gets the loop route of its current edge, so all 22 stay on the ring for the whole run (the
///     routes themselves end after two laps).
/// Each block does `warmup_steps` untimed steps first, then `steps` timed steps. A repetition's
/// ratio divides its env block by its bare block. Network files go to `work_dir`. Requires that no
/// other libsumo session is alive in the process. std::invalid_argument if reps < 1 or steps < 1.
EnvBenchResult run_env_bench(const std::string& work_dir, int steps = 3000, int warmup_steps = 300,
                             const std::string& netconvert = "netconvert", int reps = 7);

/// The same interleaved comparison on the open network of `cfg` (`cavg bench --scenario`): the
/// env of cfg (its method's CAV control with zero actions, its human model, observations,
/// adjacency and reward) against bare libsumo stepping the same files with the same arguments,
/// SUMO driving every vehicle. Both blocks run cfg's warm-up untimed, then `steps` timed steps.
/// The network is compiled once into `work_dir`. std::invalid_argument if reps < 1 or steps < 1;
/// ConfigError naming scenario.name for a closed network (its vehicles are inserted by the env).
EnvBenchResult run_scenario_env_bench(const Config& cfg, const std::string& work_dir, int steps,
                                      int reps);

}  // namespace cavg::env
