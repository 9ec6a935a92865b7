// cavg sweep: expands a suite into runs and runs them, --jobs N at a time, restartably.
#include <cstdio>
#include <thread>

#include "cavg/common/error.hpp"
#include "cavg/run/sweep.hpp"
#include "cli/args.hpp"

namespace cavg::cli {

namespace {
const char* kSweepUsage =
    "usage: cavg sweep --config SUITE --out DIR [--jobs N]\n"
    "Expands the suite (scenarios x methods x swept values x seeds) into run directories\n"
    "DIR/<scenario>__<method>[__<key>-<value>]__s<seed>/ and runs each as a child `cavg train`\n"
    "(`cavg simulate` for idm), then any extra `cavg eval` into RUN/eval_<value>/. Output of each\n"
    "child goes to RUN/log.txt. N runs at a time (default: the number of cores).\n"
    "Complete runs are skipped and incomplete ones restarted from scratch, so rerunning the same\n"
    "command after a killed run or a killed sweep finishes the rest. DIR/index.csv lists every run\n"
    "and its status; the exit code is 1 if any run failed (after all the others have run).\n"
    "Suite format: see experiments/paper/README.md.\n";
}

int cmd_sweep(int argc, char** argv) {
  const Args a = parse_args(argc, argv, "sweep", {"config", "out", "jobs"});
  if (print_help_if_asked(a, kSweepUsage)) return 0;
  if (a.config.empty()) throw UsageError("cavg sweep: --config SUITE is required");
  if (a.out.empty()) throw UsageError("cavg sweep: --out DIR is required");
  const run::Suite suite = run::load_suite(a.config);
  const std::vector<run::RunSpec> runs = run::expand_suite(suite, /*validate=*/true);
  run::SweepOptions opt;
  opt.jobs = a.jobs;
  const run::SweepResult res = run::run_sweep(suite, runs, a.out, opt);
  std::printf("sweep %s: %d runs, %d complete (%d already), %d failed; index: %s/index.csv\n",
              suite.name.c_str(), static_cast<int>(res.runs.size()), res.complete, res.skipped,
              res.failed, a.out.c_str());
  return res.failed > 0 ? 1 : 0;
}

}  // namespace cavg::cli
