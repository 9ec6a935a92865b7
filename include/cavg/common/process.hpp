// Child processes: the one place that forks and execs (sweep workers, SLURM submission, the
// benchmark's child runs, mpirun).
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace cavg {

/// The absolute path of this process's executable (/proc/self/exe). RuntimeError if unknown.
std::string own_executable();

/// Before launching `jobs` training children at once (a sweep, a suite's probes): with more
/// than one, each child's update runs on one thread (CAVG_THREADS=1, nn/lanes.hpp), so the
/// children do not oversubscribe the cores; a CAVG_THREADS the user set is kept.
void children_share_cores(int jobs);

/// Starts `exe` with `args` (argv[1..]) as a child: stdin from /dev/null, stdout and stderr
/// appended to `log_path` (created if missing), after a first line "$ exe args..." written to the
/// log. `keep_fd` (>= 0) is inherited across exec; every other descriptor of ours is close-on-exec.
/// Returns the child's pid. RuntimeError if the log cannot be opened or fork fails.
pid_t spawn_logged(const std::string& exe, const std::vector<std::string>& args,
                   const std::string& log_path, int keep_fd = -1);

/// Runs `argv` (argv[0] a path) to completion with our stdin, stdout and stderr. Returns its exit
/// code, or 128 + the signal that killed it. RuntimeError if fork fails.
int run_inheriting(const std::vector<std::string>& argv);

/// How a child ended: "" for exit 0, else "exit N" or "killed by signal N".
std::string describe_wait_status(int status);

/// The result of run_captured().
struct CapturedRun {
  int status = 0;          ///< waitpid status
  bool ok = false;         ///< exited with 0
  bool timed_out = false;  ///< still running at the timeout, then killed
  bool not_started = false;  ///< exec failed (exit status 127 and no output of the program)
  std::string output;      ///< stdout and stderr, interleaved as written
  std::string why;         ///< "" when ok; else describe_wait_status(), "timed out after N s" or
                           ///< "cannot run EXE"
};

/// Runs `exe args...` to completion, capturing stdout+stderr (stdin from /dev/null). `exe` is a
/// path or a name looked up on PATH. The child runs in `workdir` ("" = ours); with `timeout_s`
/// > 0 it is killed (SIGKILL) once that many seconds have passed, including a child that closed
/// its output but hangs. Never throws for the child's failure; `why` says it. RuntimeError if
/// the pipe or fork fails.
CapturedRun run_captured(const std::string& exe, const std::vector<std::string>& args,
                         const std::string& workdir = "", double timeout_s = 0.0);

}  // namespace cavg
