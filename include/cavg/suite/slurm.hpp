// SLURM job arrays for sweeps: `cavg sweep --slurm` submits every missing run of a suite as one
// array task; each task is `cavg sweep --config SUITE --out DIR --run NAME`, which runs that run
// under the same lock, skip-complete and index.csv rules as local workers (run_sweep with
// SweepOptions::only and shared_index). The sweep directory must be on a file system that every
// node sees (as the suite, its configs and the cavg binary).
#pragma once

#include <string>
#include <vector>

#include "cavg/suite/sweep.hpp"

namespace cavg::suite {

struct SlurmOptions {
  std::string sbatch = "sbatch";        ///< the submission program: a path or a name on PATH
  std::vector<std::string> extra_args;  ///< given to sbatch before the script (--slurm-args)
  int max_parallel = 0;                 ///< array throttle (`--array=0-N%P`); 0 = SLURM's limit
  bool wait = false;                    ///< `sbatch --wait`: return when every task has ended
  std::string executable;               ///< the cavg binary the tasks run; "" = this one
  std::string suite_path;               ///< the suite file, as given to `cavg sweep --config`
};

struct SlurmSubmission {
  int tasks = 0;           ///< runs submitted (0: nothing missing, nothing submitted)
  std::string job_id;      ///< the array's job id ("" when nothing was submitted)
  std::string dir;         ///< <out>/slurm/<stamp>/: the script, the task list, the tasks' logs
  std::string script;      ///< the batch script
  std::string task_list;   ///< one run name per line; array task i runs line i + 1
  std::string sbatch_output;  ///< what sbatch printed
};

/// The runs of `runs` that are not complete in `out_dir` (in suite order).
std::vector<RunSpec> missing_runs(const Suite& suite, const std::vector<RunSpec>& runs,
                                  const std::string& out_dir);

/// The text of the array's batch script: reads line SLURM_ARRAY_TASK_ID + 1 of `task_list` and
/// execs `exe sweep --config SUITE --out OUT --run NAME`.
std::string slurm_array_script(const std::string& exe, const std::string& suite_path,
                               const std::string& out_dir, const std::string& task_list);

/// Writes index.csv, then submits the missing runs as one job array (nothing when none is
/// missing). RuntimeError naming sbatch and its message if the submission fails. With
/// `opt.wait`, returns after the array has ended (a failed task is not an error here: its run is
/// marked failed in index.csv; call refresh_index() for the counts).
SlurmSubmission submit_slurm(const Suite& suite, const std::vector<RunSpec>& runs,
                             const std::string& out_dir, const SlurmOptions& opt);

/// Single-quotes `s` for a POSIX shell.
std::string shell_quote(const std::string& s);

}  // namespace cavg::suite
