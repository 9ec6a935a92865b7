// cavg sweep: expands a suite into runs and runs them, --jobs N at a time, restartably; or
// submits them to SLURM as a job array (--slurm), one run per array task.
#include <cstdio>
#include <sstream>

#include "cavg/common/error.hpp"
#include "cavg/suite/slurm.hpp"
#include "cavg/suite/sweep.hpp"
#include "cli/args.hpp"

namespace cavg::cli {

namespace {
const char* kSweepUsage =
    "usage: cavg sweep --config SUITE --out DIR [--jobs N]\n"
    "       cavg sweep --config SUITE --out DIR --slurm [--jobs N] [--wait] [--slurm-args ARGS]\n"
    "Expands the suite (scenarios x methods x swept values x seeds) into run directories\n"
    "DIR/<scenario>__<method>[__<key>-<value>]__s<seed>/ and runs each as a child `cavg train`\n"
    "(`cavg simulate` for idm), then any extra `cavg eval` into RUN/eval_<value>/. Output of each\n"
    "child goes to RUN/log.txt. N runs at a time (default: the number of cores).\n"
    "Complete runs are skipped and incomplete ones restarted from scratch, so rerunning the same\n"
    "command after a killed run or a killed sweep finishes the rest. DIR/index.csv lists every run\n"
    "and its status; the exit code is 1 if any run failed (after all the others have run).\n"
    "--slurm submits every missing run as one task of a SLURM job array (sbatch) instead, with\n"
    "the same lock, skip-complete and index.csv rules; --jobs N caps the tasks running at once\n"
    "(--array=...%N), --wait returns when the array has ended (exit 1 if a run failed), and\n"
    "--slurm-args passes extra sbatch arguments (e.g. \"--partition=cpu --time=02:00:00\").\n"
    "Rerunning the same command submits only what is still missing. DIR, the suite, its\n"
    "configs and this binary must be visible from every node. Scripts and task logs go to\n"
    "DIR/slurm/<time>-<pid>/.\n"
    "--run NAME runs one run of the suite (what each array task does).\n"
    "Suite format: see experiments/paper/README.md.\n";

std::vector<std::string> split_words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

void print_counts(const suite::Suite& suite, const suite::SweepResult& res, const std::string& out) {
  std::printf("sweep %s: %d runs, %d complete (%d already), %d failed; index: %s/index.csv\n",
              suite.name.c_str(), static_cast<int>(res.runs.size()), res.complete, res.skipped,
              res.failed, out.c_str());
}

}  // namespace

int cmd_sweep(int argc, char** argv) {
  const Args a = parse_args(argc, argv, "sweep",
                            {"config", "out", "jobs", "slurm", "wait", "slurm-args", "run"});
  if (print_help_if_asked(a, kSweepUsage)) return 0;
  if (a.config.empty()) throw UsageError("cavg sweep: --config SUITE is required");
  if (a.out.empty()) throw UsageError("cavg sweep: --out DIR is required");
  if (!a.slurm && (a.wait || !a.slurm_args.empty()))
    throw UsageError("cavg sweep: --wait and --slurm-args need --slurm");
  if (a.slurm && !a.run.empty()) throw UsageError("cavg sweep: --run and --slurm exclude each other");
  const suite::Suite suite = suite::load_suite(a.config);
  // A task of an array runs one run; the submitter validated every config already.
  const std::vector<suite::RunSpec> runs = suite::expand_suite(suite, /*validate=*/a.run.empty());

  if (!a.run.empty()) {
    bool found = false;
    for (const auto& r : runs) found = found || r.name == a.run;
    if (!found)
      throw InputError("cavg sweep: run '" + a.run + "' is not in the suite " + a.config);
    suite::SweepOptions opt;
    opt.jobs = 1;
    opt.only = {a.run};
    opt.shared_index = true;
    const suite::SweepResult res = suite::run_sweep(suite, runs, a.out, opt);
    return res.failed > 0 ? 1 : 0;
  }

  if (a.slurm) {
    suite::SlurmOptions so;
    so.extra_args = split_words(a.slurm_args);
    so.max_parallel = a.jobs;
    so.wait = a.wait;
    so.suite_path = a.config;
    const suite::SlurmSubmission sub = suite::submit_slurm(suite, runs, a.out, so);
    if (sub.tasks == 0) {
      print_counts(suite, suite::refresh_index(suite, runs, a.out), a.out);
      std::printf("sweep %s: nothing to submit\n", suite.name.c_str());
      return 0;
    }
    std::printf("sweep %s: submitted %d runs as SLURM job array %s (script %s)\n",
                suite.name.c_str(), sub.tasks, sub.job_id.c_str(), sub.script.c_str());
    if (!a.wait) return 0;
    const suite::SweepResult res = suite::refresh_index(suite, runs, a.out);
    print_counts(suite, res, a.out);
    return res.failed > 0 || res.complete < static_cast<int>(res.runs.size()) ? 1 : 0;
  }

  suite::SweepOptions opt;
  opt.jobs = a.jobs;
  const suite::SweepResult res = suite::run_sweep(suite, runs, a.out, opt);
  print_counts(suite, res, a.out);
  return res.failed > 0 ? 1 : 0;
}

}  // namespace cavg::cli
