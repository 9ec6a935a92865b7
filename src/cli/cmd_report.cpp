// cavg report: the paper's tables and the plots of a sweep directory.
#include <cstdio>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/suite/report.hpp"
#include "cli/args.hpp"

namespace cavg::cli {

namespace {
const char* kReportUsage =
    "usage: cavg report --sweep DIR --out DIR2\n"
    "Reads DIR/index.csv and the summary.json, metrics.csv and spacetime.csv of its complete runs\n"
    "and writes into DIR2:\n"
    "  tables.md, tables.csv  mean ± sample std across seeds of velocity, acc, return, collisions\n"
    "                         and merge outflow, with the paper's numbers beside them (the paper's\n"
    "                         acc column read as 0.1 m/s^2); swept-key and extra-evaluation tables\n"
    "  curve_*.png            return vs episode, mean and band (± std) across seeds, per scenario\n"
    "  velocity_*.png, spacetime_*.png  ring runs evaluated with eval.automation_on_s > 0\n"
    "  data/*.csv             the plotted numbers\n"
    "Plots are drawn by tools/plot_report.py with Debian's python3-matplotlib (CAVG_PYTHON and\n"
    "CAVG_PLOT_SCRIPT override the interpreter and the script); a blank plot is an error.\n";
}

int cmd_report(int argc, char** argv) {
  const Args a = parse_args(argc, argv, "report", {"sweep", "out"});
  if (print_help_if_asked(a, kReportUsage)) return 0;
  if (a.sweep.empty()) throw UsageError("cavg report: --sweep DIR is required");
  if (a.out.empty()) throw UsageError("cavg report: --out DIR2 is required");
  suite::write_report(a.sweep, a.out, suite::ReportOptions{});
  std::printf("report: %s, %s\n", path_join(a.out, "tables.md").c_str(),
              path_join(a.out, "tables.csv").c_str());
  return 0;
}

}  // namespace cavg::cli
