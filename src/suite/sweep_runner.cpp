// run_sweep(): runs every incomplete run of a suite as child processes, N at a time, under each
// run's lock, keeping index.csv current (the robustness contract is in cavg/suite/sweep.hpp).
#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>
#include <thread>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/process.hpp"
#include "cavg/suite/sweep.hpp"
#include "suite/index.hpp"

namespace fs = std::filesystem;

namespace cavg::suite {

using namespace detail;

namespace {

double now_s() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

// A running run: its lock, remaining steps, current child.
struct Job {
  std::size_t run = 0;
  int lock_fd = -1;
  std::vector<RunStep> steps;  // remaining, front first
  std::size_t next = 0;
  pid_t pid = -1;
  double start_s = 0;
  std::string log_path;
};

pid_t spawn(const std::string& exe, const RunStep& step, const std::string& log_path,
            int lock_fd) {
  return spawn_logged(exe, step.argv, log_path, lock_fd);
}

// One invocation of run_sweep(): the runs it may start, the children it runs, index.csv.
class SweepRunner {
 public:
  SweepRunner(const Suite& suite, const std::vector<RunSpec>& runs, const std::string& out_dir,
              const SweepOptions& opt)
      : suite_(suite),
        runs_(runs),
        out_dir_(fs::absolute(fs::path(out_dir)).lexically_normal().string()),
        lock_dir_(path_join(out_dir_, ".locks")),
        opt_(opt),
        only_(opt.only.begin(), opt.only.end()),
        mine_(runs.size(), false) {
    make_dirs(lock_dir_);
    exe_ = opt.executable.empty() ? own_executable() : opt.executable;
    jobs_ = opt.jobs > 0 ? opt.jobs : static_cast<int>(std::thread::hardware_concurrency());
    if (jobs_ < 1) jobs_ = 1;
    children_share_cores(jobs_);
    res_.runs = runs;
    res_.outcomes.assign(runs.size(), RunOutcome{});
  }

  SweepResult run() {
    remove_stale_index_temps(out_dir_);
    fast_pass();
    write_index();
    if (only_.empty())
      log("sweep " + suite_.name + ": " + std::to_string(runs_.size()) + " runs, " +
          std::to_string(already_complete()) + " already complete, " + std::to_string(jobs_) +
          " jobs");
    const auto poll = std::chrono::duration<double>(opt_.poll_s);
    while (!pending_.empty() || !running_.empty()) {
      const bool started = start_free_slots();
      const bool reaped = reap();
      if (!started && !reaped) std::this_thread::sleep_for(poll);
    }
    count_outcomes(res_);
    write_index();
    return res_;
  }

 private:
  void log(const std::string& line) const {
    if (opt_.log) opt_.log(line);
    else std::fprintf(stderr, "%s\n", line.c_str());
  }

  int already_complete() const {
    int n = 0;
    for (const RunOutcome& o : res_.outcomes) n += o.status == RunStatus::kComplete;
    return n;
  }

  // In a shared index the rows of runs this invocation has not decided come from the disk.
  void write_index() {
    const std::string index_path = path_join(out_dir_, "index.csv");
    if (!opt_.shared_index) {
      write_index_atomic(index_path, index_csv(suite_, runs_, res_.outcomes));
      return;
    }
    IndexLock lock(out_dir_);
    std::vector<RunOutcome> rows = res_.outcomes;
    for (std::size_t i = 0; i < runs_.size(); ++i)
      if (!mine_[i]) rows[i] = outcome_from_disk(suite_, runs_[i], out_dir_);
    write_index_atomic(index_path, index_csv(suite_, runs_, rows));
  }

  // Runs already complete need no lock (complete runs are never modified).
  void fast_pass() {
    for (std::size_t i = 0; i < runs_.size(); ++i) {
      if (!only_.empty() && !only_.count(runs_[i].name)) continue;
      if (all_outputs_exist(run_steps(suite_, runs_[i], out_dir_))) {
        res_.outcomes[i] = outcome_from_disk(suite_, runs_[i], out_dir_);  // its wall time
        mine_[i] = !opt_.shared_index;  // a shared index shows who finished it
        if (res_.outcomes[i].status == RunStatus::kFailed) {  // results that are not the run's
          mine_[i] = true;
          log("CORRUPT " + runs_[i].name + " (" + res_.outcomes[i].note + ")");
          continue;
        }
        res_.outcomes[i].status = RunStatus::kComplete;
        res_.outcomes[i].skipped = true;
      } else {
        pending_.push_back(i);
      }
    }
  }

  // Launches the job's next step whose output is missing; false when none is left.
  bool launch_next(Job& j) {
    while (j.next < j.steps.size() && path_exists(j.steps[j.next].output)) ++j.next;
    if (j.next >= j.steps.size()) return false;
    const RunStep& st = j.steps[j.next];
    if (!st.remove_before.empty()) {
      std::error_code ec;
      fs::remove_all(st.remove_before, ec);
      if (ec) throw RuntimeError("cannot remove " + st.remove_before + ": " + ec.message());
    }
    make_dirs(path_join(out_dir_, runs_[j.run].name));
    j.pid = spawn(exe_, st, j.log_path, j.lock_fd);
    return true;
  }

  void finish(Job& j, RunStatus status, const std::string& note) {
    RunOutcome& o = res_.outcomes[j.run];
    o.status = status;
    o.note = note;
    o.wall_s = now_s() - j.start_s;
    mine_[j.run] = true;
    write_outcome(out_dir_, runs_[j.run].name, o);
    close(j.lock_fd);
    j.lock_fd = -1;
    write_index();
    log(std::string(status == RunStatus::kComplete ? "done   " : "FAILED ") + runs_[j.run].name +
        (note.empty() ? "" : " (" + note + ")"));
  }

  // Starts runs while slots are free; a run locked by another process is left for later.
  bool start_free_slots() {
    bool started_any = false;
    for (auto it = pending_.begin();
         it != pending_.end() && static_cast<int>(running_.size()) < jobs_;) {
      const std::size_t i = *it;
      const std::string lock_path = path_join(lock_dir_, runs_[i].name + ".lock");
      const int fd = open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
      if (fd < 0) throw RuntimeError("cannot open " + lock_path + ": " + std::strerror(errno));
      if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
        close(fd);  // another process runs it; look again later
        ++it;
        continue;
      }
      it = pending_.erase(it);
      Job j;
      j.run = i;
      j.lock_fd = fd;
      j.steps = run_steps(suite_, runs_[i], out_dir_);
      j.start_s = now_s();
      j.log_path = path_join(path_join(out_dir_, runs_[i].name), "log.txt");
      if (all_outputs_exist(j.steps)) {  // finished by another process meanwhile
        res_.outcomes[i] = outcome_from_disk(suite_, runs_[i], out_dir_);
        if (res_.outcomes[i].status != RunStatus::kFailed) {
          res_.outcomes[i].status = RunStatus::kComplete;
          res_.outcomes[i].skipped = true;
        }
        mine_[i] = true;
        close(fd);
        write_index();
        continue;
      }
      std::error_code ec;
      fs::remove(outcome_path(out_dir_, runs_[i].name), ec);  // an earlier failure is redone
      log("start  " + runs_[i].name);
      launch_next(j);
      running_.push_back(std::move(j));
      started_any = true;
    }
    return started_any;
  }

  // Reaps finished children: the next step of a run, or its end.
  bool reap() {
    bool reaped_any = false;
    for (auto it = running_.begin(); it != running_.end();) {
      int st = 0;
      const pid_t r = waitpid(it->pid, &st, WNOHANG);
      if (r == 0) {
        ++it;
        continue;
      }
      reaped_any = true;
      std::string note;
      if (r < 0) note = std::string("waitpid: ") + std::strerror(errno);
      else note = describe_wait_status(st);
      if (note.empty() && !path_exists(it->steps[it->next].output))
        note = "exited 0 without writing " + it->steps[it->next].output;
      if (!note.empty()) {
        finish(*it, RunStatus::kFailed, note + "; see " + it->log_path);
        it = running_.erase(it);
        continue;
      }
      ++it->next;
      if (launch_next(*it)) {
        ++it;
      } else {
        const std::string why = invalid_results(suite_, runs_[it->run], out_dir_);
        if (why.empty())
          finish(*it, RunStatus::kComplete, "");
        else
          finish(*it, RunStatus::kFailed,
                 corrupt_note(why, path_join(out_dir_, runs_[it->run].name)));
        it = running_.erase(it);
      }
    }
    return reaped_any;
  }

  const Suite& suite_;
  const std::vector<RunSpec>& runs_;
  const std::string out_dir_, lock_dir_;
  const SweepOptions& opt_;
  const std::set<std::string> only_;
  std::string exe_;
  int jobs_ = 1;
  SweepResult res_;
  std::vector<bool> mine_;  // runs whose outcome this invocation decided
  std::vector<std::size_t> pending_;
  std::vector<Job> running_;
};

}  // namespace

SweepResult run_sweep(const Suite& suite, const std::vector<RunSpec>& runs,
                      const std::string& out_dir, const SweepOptions& opt) {
  return SweepRunner(suite, runs, out_dir, opt).run();
}

}  // namespace cavg::suite
