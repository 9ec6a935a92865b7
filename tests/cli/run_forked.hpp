// cavg::cli::run_main() in a forked child of a test: the binary's whole main() at the cost of a
// fork (libsumo allows one simulation per process), with stdout and stderr in files.
#pragma once

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "cli_util.hpp"

namespace cavg_test {

// run_main("cavg" + args) in a forked child: its exit code, stdout and stderr (tag names the
// temporary files).
inline CliResult run_forked(const std::vector<std::string>& args, const std::string& tag) {
  const std::string o = fresh_dir(tag + "_stdout"), e = fresh_dir(tag + "_stderr");
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int fo = open(o.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int fe = open(e.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fo, 1);
    dup2(fe, 2);
    std::vector<std::string> copy = args;
    std::vector<char*> argv;
    static char name[] = "cavg";
    argv.push_back(name);
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int code = cavg::cli::run_main(static_cast<int>(copy.size()) + 1, argv.data());
    std::fflush(nullptr);
    _exit(code);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  CliResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(o);
  r.err = slurp(e);
  std::filesystem::remove(o);
  std::filesystem::remove(e);
  return r;
}

}  // namespace cavg_test
