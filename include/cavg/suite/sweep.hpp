// Sweeps: a suite file (YAML) expands into runs of methods x scenarios x seeds (x one swept key),
// which run as child processes of the cavg binary, N at a time, and are recorded in index.csv.
// The suite format is documented at the top of src/suite/sweep.cpp and in experiments/paper/README.md.
//
// Robustness contract:
// - A run is complete when every output file it is expected to produce exists (each is written
//   atomically, so existence means complete): <run>/eval/summary.json for trained methods,
//   <run>/summary.json for idm, plus <run>/eval_<v>/summary.json per extra evaluation.
// - Complete runs are skipped. An incomplete run is redone from scratch: its directory is removed
//   first (an incomplete extra evaluation only removes that eval_<v>/ directory).
// - Each run is guarded by an exclusive flock on <out>/.locks/<run>.lock, held by the sweep and
//   inherited by the run's child. If the sweep is killed (even kill -9) its running children carry
//   on as orphans and finish their run; a rerun of the sweep waits for such a run's lock instead
//   of starting it a second time, then sees it complete. Two sweeps on one directory cooperate.
// - A failed run (non-zero exit or signal) is recorded as failed in index.csv; the others go on,
//   and run_sweep() reports the failure count (cavg sweep then exits 1).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace cavg::suite {

/// One base scenario of a suite.
struct SuiteScenario {
  std::string label;        ///< name used in run names and tables (the suite's key)
  std::string config_path;  ///< absolute path of the base config
  std::vector<std::string> sets;  ///< "key=value" overrides for this scenario only
};

/// A parsed suite file.
struct Suite {
  std::string source;  ///< the suite file (for messages)
  std::string name;
  std::vector<SuiteScenario> scenarios;
  std::vector<std::string> methods;  ///< method.name values, in order
  std::vector<std::uint64_t> seeds;
  std::vector<std::string> sets;     ///< "key=value" overrides for every run
  std::string sweep_key;             ///< "" = no swept key
  std::vector<std::string> sweep_values;
  std::string eval_key;              ///< "" = no extra evaluations
  std::vector<std::string> eval_values;
  std::vector<std::string> eval_sets;  ///< "key=value" overrides of every extra evaluation
};

/// One child process of a run.
struct RunStep {
  std::vector<std::string> argv;  ///< arguments after the executable, e.g. {"train", "--config", ...}
  std::string output;             ///< absolute path of the file whose existence marks it done
  std::string remove_before;      ///< directory removed before the step runs ("" = none)
};

/// One expanded run.
struct RunSpec {
  std::string name;         ///< directory name, deterministic: scenario__method[__key-value]__sSEED
  std::string scenario;     ///< the suite's scenario label
  std::string method;
  std::string sweep_value;  ///< "" when the suite has no swept key
  std::uint64_t seed = 0;
  std::string config_path;  ///< absolute path of the base config
  std::vector<std::string> sets;  ///< every override given to the run, in order
  std::vector<std::string> eval_values;  ///< extra evaluations (values of the suite's eval key)
};

/// Parses a suite file; scenario config paths are resolved relative to the suite file's
/// directory. ConfigError naming the suite file and key on any malformed or unknown entry,
/// InputError if the file or a scenario config is missing.
Suite load_suite(const std::string& path);

/// As load_suite() from text; relative config paths resolve against `base_dir`.
Suite parse_suite(const std::string& yaml_text, const std::string& source,
                  const std::string& base_dir);

/// Expands scenarios x methods x swept values x seeds, in that nesting order. Overrides of each
/// run, in order: suite `set`, the scenario's `set`, method.name=M, SWEPT_KEY=V, seed=S.
/// ConfigError if two runs would share a directory name. When `validate` is set every run's config
/// is loaded (load_config) so that a bad key fails before anything starts.
std::vector<RunSpec> expand_suite(const Suite& suite, bool validate);

/// Directory-name form of a value: characters other than [A-Za-z0-9._+-] become '_'.
std::string sanitize_name(const std::string& value);

/// The child processes of `run` inside the sweep directory `out_dir` (absolute), in order:
/// `train --config F --out RUN --set ...` (or `simulate` for idm), then per extra evaluation
/// `eval --run RUN --out RUN/eval_V --set EVAL_SETS --set EVAL_KEY=V` (idm: `simulate` of the
/// base config with the run's overrides plus those).
std::vector<RunStep> run_steps(const Suite& suite, const RunSpec& run, const std::string& out_dir);

/// The path, relative to the run directory, of the run's main summary.json.
std::string summary_relpath(const RunSpec& run);

enum class RunStatus { kPending, kComplete, kFailed };
const char* to_string(RunStatus s);

struct RunOutcome {
  RunStatus status = RunStatus::kPending;
  bool skipped = false;  ///< complete before this invocation (or finished by another process)
  double wall_s = 0.0;   ///< time spent running it: in this invocation, or for a skipped run
                         ///< the time its finishing invocation recorded (0: not recorded)
  std::string note;      ///< failure cause ("exit 1", "signal 9", "no output ...")
};

struct SweepOptions {
  std::string executable;  ///< program run for each step; "" = this process's own binary
  int jobs = 0;            ///< parallel runs; 0 = the number of cores
  double poll_s = 0.02;    ///< child polling interval
  /// Progress lines ("" = silent); default prints to stderr.
  std::function<void(const std::string&)> log;
  /// Names of the runs this invocation may start (empty = all); the others only appear in
  /// index.csv. A SLURM array task runs one run this way.
  std::vector<std::string> only;
  /// index.csv is shared with other processes (SLURM array tasks): every write holds an flock on
  /// <out>/.locks/index.lock, and the rows of runs this invocation has not finished come from the
  /// disk (the run's outputs and <out>/.outcomes/<run>, which every finished run writes).
  bool shared_index = false;
};

struct SweepResult {
  std::vector<RunSpec> runs;
  std::vector<RunOutcome> outcomes;  ///< parallel to runs
  int complete = 0, failed = 0, skipped = 0;
};

/// Runs every incomplete run of `runs` into `out_dir` (created if missing) and keeps
/// `out_dir`/index.csv current (rewritten atomically after each run finishes). Returns the
/// outcomes; never throws for a failed run (only for setup failures such as an unwritable out_dir).
SweepResult run_sweep(const Suite& suite, const std::vector<RunSpec>& runs,
                      const std::string& out_dir, const SweepOptions& opt);

/// Rewrites <out_dir>/index.csv (under the index lock) from the disk alone: complete when every
/// output exists, failed when the run's last finish failed and its outputs are missing, pending
/// otherwise. Returns the counts.
SweepResult refresh_index(const Suite& suite, const std::vector<RunSpec>& runs,
                          const std::string& out_dir);

/// index.csv header: run,scenario,method,sweep_key,sweep_value,seed,status,wall_s,summary,
/// eval_key,eval_values,note (eval_values separated by ';'; summary relative to the sweep dir).
extern const char* const kIndexHeader;

/// index.csv text of the current state.
std::string index_csv(const Suite& suite, const std::vector<RunSpec>& runs,
                      const std::vector<RunOutcome>& outcomes);

}  // namespace cavg::suite
