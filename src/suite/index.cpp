// index.csv and the per-run outcome files of a sweep directory: how run_sweep(), SLURM array
// tasks and refresh_index() record and read each run's state.
#include "suite/index.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "cavg/common/csv.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"

namespace fs = std::filesystem;

namespace cavg::suite {

const char* const kIndexHeader =
    "run,scenario,method,sweep_key,sweep_value,seed,status,wall_s,summary,eval_key,eval_values,"
    "note";

namespace detail {

// Every expected output of `run` exists.
bool all_outputs_exist(const std::vector<RunStep>& steps) {
  for (const auto& s : steps)
    if (!path_exists(s.output)) return false;
  return true;
}

// Writes `path` through a temp file private to this process ("<path>.<pid>.partial"), then renames
// it into place, so that two sweeps on one directory never share a temp file.
void write_index_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + "." + std::to_string(getpid()) + ".partial";
  {
    const int fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw RuntimeError("cannot write " + tmp + ": " + std::strerror(errno));
    std::size_t done = 0;
    int err = 0;
    while (done < text.size()) {
      const ssize_t n = write(fd, text.data() + done, text.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        err = n < 0 ? errno : ENOSPC;
        break;
      }
      done += static_cast<std::size_t>(n);
    }
    if (close(fd) != 0 && err == 0) err = errno;
    if (err != 0) {
      std::remove(tmp.c_str());  // a partial file is never left behind
      throw RuntimeError("cannot write " + tmp + ": " + std::strerror(err));
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw RuntimeError("cannot rename " + tmp + " to " + path + ": " + ec.message());
  }
}

// Removes index temp files left by sweeps that are no longer running (killed mid-write).
void remove_stale_temps(const std::string& dir, const std::string& pre);

// Also the outcome files' temps in <out>/.outcomes ("<run>.<pid>.partial").
void remove_stale_index_temps(const std::string& out_dir) {
  remove_stale_temps(out_dir, "index.csv.");
  std::error_code ec;
  if (fs::is_directory(path_join(out_dir, ".outcomes"), ec))
    remove_stale_temps(path_join(out_dir, ".outcomes"), "");
}

void remove_stale_temps(const std::string& dir, const std::string& pre) {
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    const std::string post = ".partial";
    if (n.size() <= pre.size() + post.size() || n.rfind(pre, 0) != 0 ||
        n.compare(n.size() - post.size(), post.size(), post) != 0)
      continue;
    std::string pid_text = n.substr(pre.size(), n.size() - pre.size() - post.size());
    pid_text = pid_text.substr(pid_text.rfind('.') + 1);  // "<run>.<pid>": the pid
    const long pid = std::strtol(pid_text.c_str(), nullptr, 10);
    if (pid > 0 && kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      std::error_code ec;
      fs::remove(e.path(), ec);
    }
  }
}

// <out>/.outcomes/<run>: "status<TAB>wall_s<TAB>note" of the run's last finish, so that
// processes sharing one sweep directory (SLURM array tasks) see each other's results.
std::string outcome_path(const std::string& out_dir, const std::string& run) {
  return path_join(path_join(out_dir, ".outcomes"), run);
}

void write_outcome(const std::string& out_dir, const std::string& run, const RunOutcome& o) {
  make_dirs(path_join(out_dir, ".outcomes"));
  char wall[32];
  std::snprintf(wall, sizeof wall, "%.3f", o.wall_s);
  std::string note = o.note;
  for (char& c : note)
    if (c == '\t' || c == '\n') c = ' ';
  write_index_atomic(outcome_path(out_dir, run),
                     std::string(to_string(o.status)) + "\t" + wall + "\t" + note + "\n");
}

// The state of `run` as the disk shows it: complete when every output exists (with the wall time
// of the process that finished it, when known), failed when the last finish failed and the
// outputs are missing, pending otherwise.
RunOutcome outcome_from_disk(const Suite& suite, const RunSpec& run, const std::string& out_dir) {
  RunOutcome o;
  const bool outputs = all_outputs_exist(run_steps(suite, run, out_dir));
  const std::string why = outputs ? invalid_results(suite, run, out_dir) : std::string();
  if (!why.empty()) {
    o.status = RunStatus::kFailed;
    o.note = corrupt_note(why, path_join(out_dir, run.name));
    return o;
  }
  const bool complete = outputs;
  std::string status, wall, note;
  if (std::FILE* f = std::fopen(outcome_path(out_dir, run.name).c_str(), "r")) {
    char buf[4096];
    const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
    std::fclose(f);
    std::string text(buf, n);
    if (!text.empty() && text.back() == '\n') text.pop_back();
    const auto t1 = text.find('\t');
    const auto t2 = t1 == std::string::npos ? t1 : text.find('\t', t1 + 1);
    if (t2 != std::string::npos) {
      status = text.substr(0, t1);
      wall = text.substr(t1 + 1, t2 - t1 - 1);
      note = text.substr(t2 + 1);
    }
  }
  if (complete) {
    o.status = RunStatus::kComplete;
    if (status == "complete") o.wall_s = std::strtod(wall.c_str(), nullptr);
    else o.skipped = true;  // complete without a recorded finish (wall time unknown)
  } else if (status == "failed") {
    o.status = RunStatus::kFailed;
    o.wall_s = std::strtod(wall.c_str(), nullptr);
    o.note = note;
  }
  return o;
}

// Holds an exclusive flock on <out>/.locks/index.lock for its lifetime.
IndexLock::IndexLock(const std::string& out_dir) {
  const std::string p = path_join(path_join(out_dir, ".locks"), "index.lock");
  fd_ = open(p.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw RuntimeError("cannot open " + p + ": " + std::strerror(errno));
  while (flock(fd_, LOCK_EX) != 0 && errno == EINTR) {
  }
}

IndexLock::~IndexLock() { close(fd_); }

void count_outcomes(SweepResult& res) {
  res.complete = res.failed = res.skipped = 0;
  for (const auto& o : res.outcomes) {
    res.complete += o.status == RunStatus::kComplete;
    res.failed += o.status == RunStatus::kFailed;
    res.skipped += o.skipped;
  }
}

}  // namespace detail

using namespace detail;

std::string index_csv(const Suite& suite, const std::vector<RunSpec>& runs,
                      const std::vector<RunOutcome>& outcomes) {
  std::string s = std::string(kIndexHeader) + "\n";
  std::string evals;
  for (std::size_t i = 0; i < suite.eval_values.size(); ++i)
    evals += (i ? ";" : "") + sanitize_name(suite.eval_values[i]);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunSpec& r = runs[i];
    const RunOutcome& o = outcomes[i];
    char wall[32];
    std::snprintf(wall, sizeof wall, "%.3f", o.wall_s);
    s += csv_row({r.name, r.scenario, r.method, suite.sweep_key,
                  r.sweep_value.empty() ? std::string() : sanitize_name(r.sweep_value),
                  std::to_string(r.seed), to_string(o.status),
                  o.skipped && !(o.wall_s > 0) ? "" : wall,  // a skipped run keeps its time
                  r.name + "/" + summary_relpath(r), suite.eval_key, evals,
                  o.skipped ? "already complete" : o.note});
  }
  return s;
}

SweepResult refresh_index(const Suite& suite, const std::vector<RunSpec>& runs,
                          const std::string& out_dir_in) {
  const std::string out_dir = fs::absolute(fs::path(out_dir_in)).lexically_normal().string();
  make_dirs(path_join(out_dir, ".locks"));
  SweepResult res;
  res.runs = runs;
  IndexLock lock(out_dir);
  for (const RunSpec& r : runs) res.outcomes.push_back(outcome_from_disk(suite, r, out_dir));
  write_index_atomic(path_join(out_dir, "index.csv"), index_csv(suite, runs, res.outcomes));
  count_outcomes(res);
  return res;
}
}  // namespace cavg::suite
