// Pieces shared by the subcommands that run SUMO.
#pragma once

#include <memory>
#include <string>

#include "cavg/common/config.hpp"
#include "cavg/env/make_env.hpp"
#include "cavg/run/episodes.hpp"

namespace cavg::cli {

/// SIGINT/SIGTERM set a flag instead of ending the process (the commands stop at the next step or
/// update and keep what they wrote).
void install_stop_handlers();
bool stop_requested();
/// The exit code of a stopped command: 128 + the signal (130 SIGINT, 143 SIGTERM; 143 when the
/// stop came from another data-parallel worker).
int stop_exit_code();

/// What a SUMO run needs, checked before anything is written: netconvert present (InputError
/// naming it and the key) and sumo.network_dir not a file (ConfigError naming the key).
void check_sumo_inputs(const Config& cfg);

/// Sets the process's GEMM backend to cfg's nn.backend (every command that runs a policy).
void use_nn_backend(const Config& cfg);
/// Sets the update's thread count (nn/lanes.hpp) from CAVG_THREADS or the CPUs this process may
/// use; a bad CAVG_THREADS is a UsageError naming it. use_nn_backend() calls it.
void use_nn_threads();

/// Checks what a SUMO run needs before anything is written (netconvert present -> else
/// InputError naming it), creates `out_dir` and builds the env; generated networks go to
/// cfg.sumo.network_dir or the run layout's <out_dir>/network; data-parallel worker `rank` > 0 uses the
/// subdirectory rank<r> of it, so that the workers' generated files never collide.
std::unique_ptr<env::MultiAgentEnv> make_env(const Config& cfg, const std::string& out_dir,
                                                 int rank = 0);

/// Writes the files of an evaluation into `dir`: spacetime.csv (already recorded by `st`, which is
/// committed here), summary.json and sumo.txt. Returns the summary.
run::Summary write_eval_outputs(const std::string& dir, const Config& cfg,
                                const std::string& method,
                                const std::vector<run::EpisodeMetrics>& eps,
                                const env::MultiAgentEnv& env, run::SpacetimeWriter* st,
                                const run::SummaryIds& ids);

/// <dir>/sumo.txt, the SUMO version and command line of `env` (its one writer: a training run's
/// and every results directory's).
void write_sumo_record(const std::string& dir, const env::MultiAgentEnv& env);

/// Prints a one-line summary of an evaluation.
void print_summary(const std::string& what, const run::Summary& s, const std::string& dir);

}  // namespace cavg::cli
