#include "cavg/suite/slurm.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/process.hpp"
#include "cavg/common/utc_time.hpp"
#include "suite/index.hpp"

namespace fs = std::filesystem;

namespace cavg::suite {

namespace {

// A directory name unique to this submission: UTC time and pid.
std::string submission_stamp() {
  return utc_now("%Y%m%dT%H%M%SZ") + "-" + std::to_string(getpid());
}

}  // namespace

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::vector<RunSpec> missing_runs(const Suite& suite, const std::vector<RunSpec>& runs,
                                  const std::string& out_dir) {
  std::vector<RunSpec> out;
  for (const RunSpec& r : runs)
    if (!detail::all_outputs_exist(run_steps(suite, r, out_dir))) out.push_back(r);
  return out;
}

std::string slurm_array_script(const std::string& exe, const std::string& suite_path,
                               const std::string& out_dir, const std::string& task_list) {
  return "#!/bin/sh\n"
         "# cavg sweep --slurm: array task i runs line i + 1 of the task list, under the same\n"
         "# lock, skip-complete and index.csv rules as a local sweep.\n"
         "set -eu\n"
         ": \"${SLURM_ARRAY_TASK_ID:?not an array task}\"\n"
         "run=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" " + shell_quote(task_list) + ")\n"
         "if [ -z \"$run\" ]; then\n"
         "  echo \"cavg sweep: no run for array task $SLURM_ARRAY_TASK_ID in " + task_list +
         "\" >&2\n"
         "  exit 2\n"
         "fi\n"
         "exec " + shell_quote(exe) + " sweep --config " + shell_quote(suite_path) + " --out " +
         shell_quote(out_dir) + " --run \"$run\"\n";
}

SlurmSubmission submit_slurm(const Suite& suite, const std::vector<RunSpec>& runs,
                             const std::string& out_dir_in, const SlurmOptions& opt) {
  const std::string out_dir = fs::absolute(fs::path(out_dir_in)).lexically_normal().string();
  const std::string suite_path =
      fs::absolute(fs::path(opt.suite_path.empty() ? suite.source : opt.suite_path))
          .lexically_normal()
          .string();
  make_dirs(out_dir);
  refresh_index(suite, runs, out_dir);
  SlurmSubmission sub;
  const std::vector<RunSpec> todo = missing_runs(suite, runs, out_dir);
  if (todo.empty()) return sub;

  sub.dir = path_join(path_join(out_dir, "slurm"), submission_stamp());
  make_dirs(sub.dir);
  sub.task_list = path_join(sub.dir, "tasks.txt");
  std::string names;
  for (const RunSpec& r : todo) names += r.name + "\n";
  write_file_atomic(sub.task_list, names);
  const std::string exe = opt.executable.empty() ? own_executable() : opt.executable;
  sub.script = path_join(sub.dir, "array.sh");
  write_file_atomic(sub.script, slurm_array_script(exe, suite_path, out_dir, sub.task_list));
  fs::permissions(sub.script, fs::perms::owner_all | fs::perms::group_read | fs::perms::others_read);

  std::string array = "--array=0-" + std::to_string(todo.size() - 1);
  if (opt.max_parallel > 0) array += "%" + std::to_string(opt.max_parallel);
  std::vector<std::string> args = {"--parsable", array,
                                   "--job-name=cavg-" + sanitize_name(suite.name),
                                   "--output=" + path_join(sub.dir, "task_%a.out")};
  if (opt.wait) args.push_back("--wait");
  args.insert(args.end(), opt.extra_args.begin(), opt.extra_args.end());
  args.push_back(sub.script);
  const CapturedRun r = run_captured(opt.sbatch, args);
  sub.sbatch_output = r.output;
  // --parsable prints "jobid[;cluster]" first; with --wait a non-zero exit only says a task failed.
  std::string first = r.output.substr(0, r.output.find('\n'));
  first = first.substr(0, first.find(';'));
  const bool numeric = !first.empty() && first.find_first_not_of("0123456789") == std::string::npos;
  if (!numeric) {
    std::string msg = r.output;
    while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
    throw RuntimeError("cavg sweep --slurm: " + opt.sbatch + " failed" +
                       (r.why.empty() ? "" : " (" + r.why + ")") +
                       (msg.empty() ? "" : ": " + msg));
  }
  sub.job_id = first;
  sub.tasks = static_cast<int>(todo.size());
  return sub;
}

}  // namespace cavg::suite
