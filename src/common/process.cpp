#include "cavg/common/process.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "cavg/common/error.hpp"

namespace cavg {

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

std::string describe_wait_status(int status) {
  if (WIFSIGNALED(status)) return "killed by signal " + std::to_string(WTERMSIG(status));
  if (WIFEXITED(status) && WEXITSTATUS(status) != 0)
    return "exit " + std::to_string(WEXITSTATUS(status));
  return "";
}

CapturedRun run_captured(const std::string& exe, const std::vector<std::string>& args) {
  CapturedRun r;
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    r.why = std::string("pipe failed: ") + std::strerror(errno);
    return r;
  }
  std::vector<std::string> storage{exe};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv = make_argv(storage);
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    r.why = std::string("fork failed: ") + std::strerror(errno);
    close(fds[0]);
    close(fds[1]);
    return r;
  }
  if (pid == 0) {
    const int null_fd = open("/dev/null", O_RDONLY);
    if (null_fd >= 0) dup2(null_fd, 0);
    dup2(fds[1], 1);
    dup2(fds[1], 2);
    execvp(argv[0], argv.data());
    const char msg[] = "exec failed\n";
    ssize_t ignored = write(2, msg, sizeof msg - 1);
    (void)ignored;
    _exit(127);
  }
  close(fds[1]);
  char buf[4096];
  for (;;) {
    const ssize_t n = read(fds[0], buf, sizeof buf);
    if (n > 0) r.output.append(buf, static_cast<std::size_t>(n));
    else if (n == 0 || errno != EINTR) break;
  }
  close(fds[0]);
  while (waitpid(pid, &r.status, 0) < 0 && errno == EINTR) {
  }
  r.why = describe_wait_status(r.status);
  if (WIFEXITED(r.status) && WEXITSTATUS(r.status) == 127 && r.output.find("exec failed") != std::string::npos)
    r.why = "cannot run " + exe;
  r.ok = r.why.empty();
  return r;
}

}  // namespace cavg
