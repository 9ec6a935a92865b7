#include "cavg/common/process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <thread>

#include "cavg/common/error.hpp"

namespace cavg {

void children_share_cores(int jobs) {
  if (jobs > 1) setenv("CAVG_THREADS", "1", /*overwrite=*/0);
}

namespace {

// argv for execv/execvp; `storage` owns the strings.
std::vector<char*> make_argv(std::vector<std::string>& storage) {
  std::vector<char*> argv;
  for (auto& s : storage) argv.push_back(s.data());
  argv.push_back(nullptr);
  return argv;
}

}  // namespace

std::string own_executable() {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw RuntimeError("cannot resolve /proc/self/exe: " + ec.message());
  return p.string();
}

pid_t spawn_logged(const std::string& exe, const std::vector<std::string>& args,
                   const std::string& log_path, int keep_fd) {
  {
    std::FILE* f = std::fopen(log_path.c_str(), "a");
    if (!f) throw RuntimeError("cannot open " + log_path + ": " + std::strerror(errno));
    std::fprintf(f, "$ %s", exe.c_str());
    for (const auto& a : args) std::fprintf(f, " %s", a.c_str());
    std::fprintf(f, "\n");
    std::fclose(f);
  }
  std::vector<std::string> storage{exe};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv = make_argv(storage);
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw RuntimeError(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    // Child: only async-signal-safe calls until exec.
    const int log_fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    const int null_fd = open("/dev/null", O_RDONLY);
    if (log_fd < 0 || null_fd < 0) _exit(126);
    dup2(null_fd, 0);
    dup2(log_fd, 1);
    dup2(log_fd, 2);
    if (keep_fd >= 0) fcntl(keep_fd, F_SETFD, 0);
    execv(argv[0], argv.data());
    const char msg[] = "cavg: exec failed\n";
    ssize_t ignored = write(2, msg, sizeof msg - 1);
    (void)ignored;
    _exit(127);
  }
  return pid;
}

int run_inheriting(const std::vector<std::string>& args) {
  std::vector<std::string> storage = args;
  std::vector<char*> argv = make_argv(storage);
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw RuntimeError(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    execv(argv[0], argv.data());
    _exit(127);
  }
  int st = 0;
  while (waitpid(pid, &st, 0) < 0)
    if (errno != EINTR) throw RuntimeError(std::string("waitpid failed: ") + std::strerror(errno));
  if (WIFSIGNALED(st)) return 128 + WTERMSIG(st);
  return WEXITSTATUS(st);
}

std::string describe_wait_status(int status) {
  if (WIFSIGNALED(status)) return "killed by signal " + std::to_string(WTERMSIG(status));
  if (WIFEXITED(status) && WEXITSTATUS(status) != 0)
    return "exit " + std::to_string(WEXITSTATUS(status));
  return "";
}

namespace {

// The child of run_captured(): stdin from /dev/null, stdout and stderr into `out_fd`, in
// `workdir`, then exec. Only async-signal-safe calls until exec. Its own process group, so that
// a timeout ends whatever it started too.
[[noreturn]] void exec_captured_child(int out_fd, const std::string& workdir,
                                      std::vector<char*>& argv) {
  setpgid(0, 0);
  const int null_fd = open("/dev/null", O_RDONLY);
  if (null_fd >= 0) dup2(null_fd, 0);
  dup2(out_fd, 1);
  dup2(out_fd, 2);
  if (!workdir.empty() && chdir(workdir.c_str()) != 0) _exit(126);
  execvp(argv[0], argv.data());
  _exit(127);
}

// Reads `fd` into `out` until the writer closes it (true) or ms_left() reaches 0 (false).
template <typename MsLeft>
bool read_captured_output(int fd, const MsLeft& ms_left, std::string& out) {
  char buf[4096];
  for (;;) {
    const long long left = ms_left();
    if (left <= 0) return false;
    pollfd pfd{fd, POLLIN, 0};
    const int pr = poll(&pfd, 1, static_cast<int>(std::min<long long>(left, 1000)));
    if (pr <= 0) continue;  // timeout of this poll, or EINTR
    const ssize_t n = read(fd, buf, sizeof buf);
    if (n > 0) out.append(buf, static_cast<std::size_t>(n));
    else if (n == 0 || errno != EINTR) return true;  // the child closed its output (it exited)
  }
}

}  // namespace

CapturedRun run_captured(const std::string& exe, const std::vector<std::string>& args,
                         const std::string& workdir, double timeout_s) {
  using Clock = std::chrono::steady_clock;
  CapturedRun r;
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0)
    throw RuntimeError(std::string("pipe failed: ") + std::strerror(errno));
  std::vector<std::string> storage{exe};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv = make_argv(storage);
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    throw RuntimeError(std::string("fork failed: ") + std::strerror(errno));
  }
  if (pid == 0) exec_captured_child(fds[1], workdir, argv);
  close(fds[1]);
  setpgid(pid, pid);  // also from here: the group exists before any kill below
  const bool limited = timeout_s > 0.0;
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(limited ? timeout_s : 0.0));
  auto ms_left = [&]() -> long long {
    if (!limited) return 1000;
    return std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
  };
  r.timed_out = !read_captured_output(fds[0], ms_left, r.output);
  close(fds[0]);
  // The output ended; the child should be exiting, but it may hold on: wait until the deadline.
  while (!r.timed_out) {
    const pid_t w = waitpid(pid, &r.status, limited ? WNOHANG : 0);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) break;
    if (limited && ms_left() <= 0) r.timed_out = true;
    else if (limited) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (r.timed_out) {
    kill(-pid, SIGKILL);  // the process group: the child and what it started
    kill(pid, SIGKILL);
    while (waitpid(pid, &r.status, 0) < 0 && errno == EINTR) {
    }
    char t[64];
    std::snprintf(t, sizeof t, "timed out after %g s", timeout_s);
    r.why = t;
    return r;
  }
  r.why = describe_wait_status(r.status);
  if (WIFEXITED(r.status) && WEXITSTATUS(r.status) == 127 && r.output.empty()) {
    r.not_started = true;
    r.why = "cannot run " + exe;
  }
  r.ok = r.why.empty();
  return r;
}

}  // namespace cavg
