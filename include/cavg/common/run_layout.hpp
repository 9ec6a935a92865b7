// The layout of a run directory: the one place that names its files. Every command, layer and tool
// that writes or reads a run directory asks it (tools/run_layout.py reads the names below, so the
// Python tools spell no name of their own).
//
//   <dir>/config.yaml      the resolved config                 writer: run::RunDir
//   <dir>/resume.log       one line per resume                 writer: run::RunDir
//   <dir>/run.json         the run's identity                  writer: common/identity
//   <dir>/metrics.csv      one row per update                  writer: rl (the training loop)
//   <dir>/seeds.csv        the seed of every episode           writer: rl (the training loop)
//   <dir>/checkpoints/     latest.ckpt (and its .partial)      writer: rl (the training loop)
//   <dir>/network/         the compiled network (no sumo.network_dir)  writer: scenario
//   <dir>/sumo.txt         the SUMO version and command line   writer: cli (write_run_results)
//   <dir>/summary.json     an evaluation's or simulation's summary  writer: run (write_summary)
//   <dir>/spacetime.csv    its space-time samples              writer: run (SpacetimeWriter)
//   <dir>/eval/            a training run's final evaluation: a results directory of its own
//                          (summary.json, spacetime.csv, sumo.txt)
//
// It lives in common, not in run: the suite layer (sweeps, reports; common only, no libsumo) reads
// the same files, and so does common/identity.
#pragma once

#include <string>

namespace cavg {

/// One file or folder of a run directory: a stable key (the Python tools' name for it) and its
/// name inside the directory.
struct RunFile {
  const char* key;
  const char* name;
};

// The names, one per line as `inline constexpr RunFile kName{"key", "name"};` (tools/run_layout.py
// parses these lines).
namespace run_files {
inline constexpr RunFile kConfig{"config", "config.yaml"};
inline constexpr RunFile kResumeLog{"resume_log", "resume.log"};
inline constexpr RunFile kIdentity{"identity", "run.json"};
inline constexpr RunFile kMetrics{"metrics", "metrics.csv"};
inline constexpr RunFile kSeeds{"seeds", "seeds.csv"};
inline constexpr RunFile kCheckpoints{"checkpoints", "checkpoints"};
inline constexpr RunFile kLatestCheckpoint{"latest_checkpoint", "checkpoints/latest.ckpt"};
inline constexpr RunFile kNetwork{"network", "network"};
inline constexpr RunFile kSumo{"sumo", "sumo.txt"};
inline constexpr RunFile kSummary{"summary", "summary.json"};
inline constexpr RunFile kSpacetime{"spacetime", "spacetime.csv"};
inline constexpr RunFile kEval{"eval", "eval"};
inline constexpr RunFile kLock{"lock", ".cavg.lock"};
/// Every file and folder above.
inline constexpr RunFile kAll[] = {
    kConfig,  kResumeLog, kIdentity, kMetrics,   kSeeds, kCheckpoints, kLatestCheckpoint,
    kNetwork, kSumo,      kSummary,  kSpacetime, kEval,  kLock};
}  // namespace run_files

/// The paths of one run directory's files (no file system access).
class RunLayout {
 public:
  explicit RunLayout(std::string dir) : dir_(std::move(dir)) {}

  const std::string& dir() const { return dir_; }
  /// dir()/name for a name of run_files::kAll ("" when dir() is empty: the name alone).
  std::string path(const char* name) const;

  std::string config() const { return path(run_files::kConfig.name); }
  std::string resume_log() const { return path(run_files::kResumeLog.name); }
  std::string identity() const { return path(run_files::kIdentity.name); }
  std::string metrics() const { return path(run_files::kMetrics.name); }
  std::string seeds() const { return path(run_files::kSeeds.name); }
  std::string checkpoints() const { return path(run_files::kCheckpoints.name); }
  std::string latest_checkpoint() const { return path(run_files::kLatestCheckpoint.name); }
  std::string network() const { return path(run_files::kNetwork.name); }
  std::string sumo() const { return path(run_files::kSumo.name); }
  std::string summary() const { return path(run_files::kSummary.name); }
  std::string spacetime() const { return path(run_files::kSpacetime.name); }
  std::string lock() const { return path(run_files::kLock.name); }
  /// A training run's final evaluation: a results directory of its own.
  RunLayout eval() const { return RunLayout(path(run_files::kEval.name)); }

 private:
  std::string dir_;
};

}  // namespace cavg
