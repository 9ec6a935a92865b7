// Pieces of cavg bench (split from cmd_bench.cpp).
#pragma once

#include <string>

#include "cavg/common/config.hpp"
#include "cavg/common/json.hpp"
#include "cavg/common/spread.hpp"
#include "cavg/env/bench.hpp"
#include "cavg/rl/bench.hpp"
#include "cavg/scenario/compiled.hpp"

namespace cavg::cli {

/// ring-v2 (22 vehicles, 17 CAVs) trained by `method` in 1000-step episodes after a 100-step
/// warm-up, one episode per update; the off-policy methods (maddpg, ddpg) warm up for one
/// episode and then take a gradient step at every env step.
Config ring_v2_bench_config(const std::string& method);
/// The merge training benchmark's config: MARL-CAVG on merge-v2 (experiments/merge-v2.yaml:
/// highway 2000 veh/h, 25 % CAVs, 24 agent slots), its 1200-step warm-up and 600-step horizon,
/// one episode per update.
Config merge_train_bench_config();

/// One run of the training benchmark (rl::bench_training, 2 updates of one episode) on a fresh
/// env of `scenario`, which closes before the function returns.
rl::TrainBenchResult train_bench_run(const Config& cfg,
                                     const scenario::CompiledScenario& scenario);

/// --only threads: the training benchmark of ring-v2 and merge-v2 in this process, alternately
/// on 1 and 2 update threads (nn/lanes.hpp) for `reps` pairs, and per pair the ratios (2 over 1)
/// of env steps/s, of the update's and of the acting pass's time per env step. Leaves the
/// thread count as it found it. Printed unless `json`.
JsonObject bench_threads_figure(const std::string& work, bool json, int reps);

/// {median, min, max, n} of a spread.
JsonObject spread_json(const Spread& s);
/// `j` with an env-against-bare-SUMO comparison's figures (steps, reps, the medians, the ratio,
/// env steps/s and the three spreads), in that order.
JsonObject env_bench_fields(JsonObject j, const env::EnvBenchResult& r);

/// The off-policy training figure on ring-v2: per repetition, MARL-CAVG's on-policy training
/// (2 updates of one 1000-step episode, updates included) and then MADDPG and DDPG with one
/// gradient step per env step (one 1000-step episode timed after the warm start), each on a
/// fresh env of the same generated network in `work`; the cost of an off-policy env step as a
/// multiple of the on-policy one, taken within each repetition. Printed unless `json`.
JsonObject bench_offpolicy_figure(const std::string& work, bool json, int reps);

/// --backend NAME: sets the process's GEMM backend ("" keeps eigen); UsageError for an unknown
/// name or xsmm in a build without libxsmm.
void use_bench_backend(const std::string& name);

/// The core's fp32 FMA peak (nn::measure_fma_peak) and the GEMM backend in use; the peak's
/// GFLOP/s go to `peak_gflops`. Printed unless `json`.
JsonObject bench_peak_figure(bool json, double& peak_gflops);

/// The nn figure: the CAVG actor-critic's forward+backward at minibatch 4096 against a plain Eigen
/// GEMM, each also as a fraction of `peak` GFLOP/s. Printed unless `json`.
JsonObject bench_nn_figure(bool json, int reps, double peak);

/// --scenario CONFIG: the env step on that open network against bare SUMO on the same files
/// (env::run_scenario_env_bench, 1000 steps, 7 interleaved blocks unless `reps` > 0). Printed
/// unless `json`.
JsonObject bench_scenario_figure(const std::string& config, const std::string& work, bool json,
                                 int reps);
struct Args;
/// bench --scenario: that figure, printed (or as {"scenario": ...} with --json); returns 0.
int bench_scenario_command(const Args& a, const std::string& work);

}  // namespace cavg::cli
