// Internal to the suite layer: the sweep directory's index.csv and outcome files.
#pragma once

#include <string>
#include <vector>

#include "cavg/suite/sweep.hpp"

namespace cavg::suite::detail {

/// Every expected output of a run's steps exists.
bool all_outputs_exist(const std::vector<RunStep>& steps);

/// Why the results of a run whose outputs all exist are not the run's ("" when they are): each
/// summary's method and seed, and, for a run with a run.json, config.yaml unedited, the main
/// summary's run_id and config hash and the extra evaluations' policy_run_id (validate.cpp).
std::string invalid_results(const Suite& suite, const RunSpec& run, const std::string& out_dir);

/// The note of a run whose results are invalid.
std::string corrupt_note(const std::string& why, const std::string& run_dir);

/// Writes `path` through a temp file private to this process ("<path>.<pid>.partial"), then
/// renames it into place.
void write_index_atomic(const std::string& path, const std::string& text);

/// Removes index temp files left by sweeps that are no longer running (killed mid-write).
void remove_stale_index_temps(const std::string& out_dir);

/// <out>/.outcomes/<run>: "status<TAB>wall_s<TAB>note" of the run's last finish.
std::string outcome_path(const std::string& out_dir, const std::string& run);
void write_outcome(const std::string& out_dir, const std::string& run, const RunOutcome& o);

/// The state of `run` as the disk shows it (see refresh_index()).
RunOutcome outcome_from_disk(const Suite& suite, const RunSpec& run, const std::string& out_dir);

/// Holds an exclusive flock on <out>/.locks/index.lock for its lifetime.
class IndexLock {
 public:
  explicit IndexLock(const std::string& out_dir);
  ~IndexLock();
  IndexLock(const IndexLock&) = delete;
  IndexLock& operator=(const IndexLock&) = delete;

 private:
  int fd_ = -1;
};

/// Fills res.complete, failed and skipped from res.outcomes.
void count_outcomes(SweepResult& res);

}  // namespace cavg::suite::detail
