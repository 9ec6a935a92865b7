// The owner of a run directory's state: who may write into it, what it may be reused for, and the
// record of what a resume changed.
//
// Every command that writes a run directory (simulate, eval, train) claims it first. A claim
//   - takes an exclusive lock (flock on <dir>/.cavg.lock) held until the RunDir is destroyed, so
//     two processes never write into one directory: the second one is refused (InputError) and
//     touches nothing;
//   - applies one rule to what the directory already holds (inspect_run_dir()):
//
//       directory holds            results (simulate/eval)   train --out      train --resume
//       nothing / does not exist   write                     start            refused
//       simulate/eval results      overwrite                 refused          refused
//       a train run, no checkpoint refused                   start afresh     restart at update 0
//       a train run, a checkpoint  refused                   refused          resume
//
//     so simulate and eval never overwrite a training run's config.yaml or sumo.txt, and a
//     training run killed before its first checkpoint can be resumed or started again;
//   - removes the *.partial files that a killed process left behind (no process is writing them:
//     the lock is ours).
// A resume may change only the keys of key_may_change_on_resume(); every resume is recorded in
// <dir>/resume.log (the update it continues from and each changed key, old -> new), and a changed
// key is written into config.yaml.
#pragma once

#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/common/run_layout.hpp"

namespace cavg::run {

/// What a directory holds, judged by the files the commands write into it.
enum class DirState {
  kMissing,            ///< does not exist
  kEmpty,              ///< exists and holds none of the files below (other files are left alone)
  kResults,            ///< the results of simulate or eval (summary.json, spacetime.csv, sumo.txt)
  kTrainNoCheckpoint,  ///< a training run that never wrote a checkpoint (config.yaml, metrics.csv,
                       ///< seeds.csv or checkpoints/ without checkpoints/latest.ckpt)
  kTrain,              ///< a training run with checkpoints/latest.ckpt
};
const char* to_string(DirState s);

/// Inspects `dir` without changing it.
DirState inspect_run_dir(const std::string& dir);

/// What the claiming command writes.
enum class DirUse {
  kResults,  ///< simulate / eval: summary.json, spacetime.csv, sumo.txt, config.yaml
  kTrain,    ///< train --config F --out DIR
  kResume,   ///< train --resume DIR
};

/// Where a claimed training directory starts.
enum class TrainStart {
  kFresh,           ///< update 0 with the given config
  kFromCheckpoint,  ///< continue from checkpoints/latest.ckpt
  kFromUpdateZero,  ///< --resume of a run without a checkpoint: update 0 with its config.yaml
};

/// The lock file inside every claimed directory.
constexpr const char* kLockFile = run_files::kLock.name;
/// The record of resumes inside a training run directory.
constexpr const char* kResumeLog = run_files::kResumeLog.name;

/// The config a trained run's policy runs under elsewhere: `cfg` (another scenario, env or eval
/// settings) with the run's method and model keys, which define the policy and its networks, read
/// from <run_dir>/config.yaml. InputError "<run_dir>: not a run directory (no config.yaml)" when
/// it holds none. Used by eval --config, replay --config and the Python module's Policy.
Config policy_config(const std::string& run_dir, Config cfg);

/// The config of evaluating run `run_dir` (eval, replay): its own config.yaml with `sets`, or,
/// when `config` is given, that file with `sets` under the run's policy (policy_config()).
Config eval_config(const std::string& run_dir, const std::string& config,
                   const std::vector<std::string>& sets);

/// Keys a resume may change (they do not change the training already done): train.episodes,
/// train.checkpoint_every, eval.*, sumo.*.
bool key_may_change_on_resume(const std::string& key);

class RunDir {
 public:
  /// Claims `dir` for `use`; `flag` names where the path came from in errors ("--out",
  /// "--resume"). Creates the directory when it is missing (not for kResume). Errors, each
  /// before anything is written: UsageError when the path or one of its parents is a file;
  /// InputError when the directory cannot be created, another process holds its lock, or the rule
  /// above refuses it. A directory this claim created is removed again if the claim fails.
  static RunDir claim(const std::string& dir, DirUse use, const std::string& flag);

  /// The path and rule checks of claim() without creating, locking or changing anything
  /// (--dry-run): the same errors, and where training would start.
  static TrainStart check(const std::string& dir, DirUse use, const std::string& flag);

  /// --dry-run: check(), then that the directory can be created and written exactly as claim()
  /// would (a probe directory and file are created at the nearest existing ancestor and removed
  /// again). InputError naming the path and the system's reason otherwise.
  static TrainStart check_writable(const std::string& dir, DirUse use, const std::string& flag);

  /// simulate / eval: InputError when `dir` is (or is inside) the eval/, checkpoints/ or network/
  /// entry of a run directory (a training run or results), or is `evaluated_run` itself; the
  /// message names a free place instead. Changes nothing.
  static void check_results_place(const std::string& dir, const std::string& flag,
                                  const std::string& evaluated_run = "");

  RunDir(RunDir&& other) noexcept;
  RunDir& operator=(RunDir&&) = delete;
  RunDir(const RunDir&) = delete;
  /// Releases the lock. A directory this claim created that still holds nothing but the lock file
  /// is removed.
  ~RunDir();

  const std::string& path() const { return path_; }
  /// path()/name.
  std::string file(const std::string& name) const;
  /// What the directory held when it was claimed.
  DirState state() const { return state_; }
  /// For kTrain / kResume claims.
  TrainStart train_start() const { return start_; }

  /// config.yaml: the resolved config, written atomically.
  void write_config(const Config& cfg) const;

  /// A resume's config changes against the run's config.yaml: ConfigError (source "--set", the
  /// key named) for the first changed key that key_may_change_on_resume() refuses.
  static void check_resume_changes(const Config& stored, const Config& requested);

  /// Records a resume: one line in resume.log (UTC time, `from` — e.g. "update 3 of
  /// checkpoints/latest.ckpt" — and every changed key "key: old -> new"); when any key changed,
  /// config.yaml is rewritten with `requested`.
  void record_resume(const Config& stored, const Config& requested, const std::string& from) const;

 private:
  RunDir(std::string path, int fd, bool created, DirState state, TrainStart start)
      : path_(std::move(path)), fd_(fd), created_(created), state_(state), start_(start) {}
  void release();

  std::string path_;
  int fd_ = -1;
  bool created_ = false;
  DirState state_ = DirState::kMissing;
  TrainStart start_ = TrainStart::kFresh;
};

}  // namespace cavg::run
