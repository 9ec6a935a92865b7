#include "cli/args.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>

#include "cavg/common/error.hpp"

namespace cavg::cli {

namespace {

int to_int(const std::string& flag, const std::string& v) {
  int out = 0;
  auto res = std::from_chars(v.data(), v.data() + v.size(), out);
  if (res.ec != std::errc() || res.ptr != v.data() + v.size() || out < 0)
    throw UsageError("--" + flag + ": expected a non-negative integer, got '" + v + "'");
  return out;
}

}  // namespace

Args parse_args(int argc, char** argv, const std::string& command,
                const std::vector<std::string>& allowed) {
  Args a;
  a.command = command;
  for (int i = 2; i < argc; ++i) {
    std::string flag = argv[i];
    if (flag == "-h" || flag == "--help") {
      a.help = true;
      continue;
    }
    if (flag.rfind("--", 0) != 0)
      throw UsageError("cavg " + command + ": unexpected argument '" + flag + "' (see --help)");
    flag = flag.substr(2);
    std::string value;
    bool has_value = false;
    if (const auto eq = flag.find('='); eq != std::string::npos && flag.rfind("set", 0) != 0) {
      value = flag.substr(eq + 1);
      flag = flag.substr(0, eq);
      has_value = true;
    }
    if (std::find(allowed.begin(), allowed.end(), flag) == allowed.end())
      throw UsageError("cavg " + command + ": unknown option '--" + flag + "' (see --help)");
    if (flag == "json" || flag == "dry-run" || flag == "slurm" || flag == "wait") {
      if (has_value) throw UsageError("cavg " + command + ": --" + flag + " takes no value");
      (flag == "json" ? a.json : flag == "dry-run" ? a.dry_run : flag == "slurm" ? a.slurm : a.wait) =
          true;
      continue;
    }
    if (!has_value) {
      if (i + 1 >= argc) throw UsageError("cavg " + command + ": --" + flag + " needs a value");
      value = argv[++i];
    }
    if (flag == "config") a.config = value;
    else if (flag == "out") a.out = value;
    else if (flag == "run") a.run = value;
    else if (flag == "resume") a.resume = value;
    else if (flag == "sweep") a.sweep = value;
    else if (flag == "set") a.sets.push_back(value);
    else if (flag == "jobs") a.jobs = to_int(flag, value);
    else if (flag == "spacetime-every") a.spacetime_every = to_int(flag, value);
    else if (flag == "episodes") a.episodes = to_int(flag, value);
    else if (flag == "only") a.only = value;
    else if (flag == "variant") a.variant = value;
    else if (flag == "slurm-args") a.slurm_args = value;
    else if (flag == "suite") a.suite = value;
    else if (flag == "reps") a.reps = to_int(flag, value);
  }
  return a;
}

bool print_help_if_asked(const Args& a, const char* usage) {
  if (!a.help) return false;
  std::fputs(usage, stdout);
  return true;
}

}  // namespace cavg::cli
