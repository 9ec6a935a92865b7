// Reports of a sweep: the paper's tables (Markdown and CSV, mean ± std across seeds, the paper's
// numbers beside ours) and the data behind the plots, which tools/plot_report.py draws as PNGs.
//
// Statistics: each run contributes one value per metric, the mean over its evaluation episodes
// (summary.json); a table cell is the mean across seeds ± the SAMPLE standard deviation across
// seeds (denominator n - 1; "-" for a single seed). The paper's "Acc" column is printed in a unit
// of "0.1 m^2/s", read as 0.1 m/s^2: paper values are multiplied by 0.1 before they are set beside
// ours in m/s^2 (stated in tables.md).
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace cavg::suite {

/// Mean and sample standard deviation of the finite values of a list.
struct Stat {
  double mean = std::numeric_limits<double>::quiet_NaN();
  double std = std::numeric_limits<double>::quiet_NaN();  ///< NaN when n < 2
  int n = 0;
};
/// Non-finite values are skipped; n counts the rest.
Stat mean_std(const std::vector<double>& values);

/// One run of a sweep: its index.csv row and, when complete, its summaries.
struct RunEntry {
  std::string run, scenario, method, sweep_key, sweep_value, status, eval_key;
  std::uint64_t seed = 0;
  std::string dir;           ///< run directory
  std::string summary_path;  ///< main summary.json
  bool complete = false;     ///< status complete and summary.json readable
  std::map<std::string, double> numbers;       ///< numeric members of summary.json
  std::map<std::string, std::string> strings;  ///< string members (scenario, method, ...)
  std::map<std::string, std::map<std::string, double>> evals;  ///< eval value -> numbers
  std::vector<std::string> eval_values;  ///< in suite order
};

/// A sweep directory as read from its index.csv.
struct SweepData {
  std::string dir;
  std::vector<RunEntry> runs;  ///< in index order
};

/// Reads `sweep_dir`/index.csv and the summary.json of every complete run (and of its extra
/// evaluations). InputError if index.csv is missing or malformed.
SweepData load_sweep(const std::string& sweep_dir);

/// A row of the paper's tables (paper_results.md). acc in the paper's printed unit; NaN std for
/// values printed without one.
struct PaperRow {
  std::string scenario;  ///< ring, figure_eight, merge
  std::string method;
  double velocity, velocity_std, acc, acc_std, ret, ret_std;
};
const std::vector<PaperRow>& paper_main_table();
/// Ablation returns of MARL-CAVG on the ring: key ("graph.adjacency" or "model.heads") and
/// value -> (mean, std).
struct PaperAblation {
  std::string key, value;
  double ret, ret_std;
};
const std::vector<PaperAblation>& paper_ablations();

/// The paper's acc unit reading: multiply its printed acc by this to get m/s^2.
constexpr double kPaperAccToMps2 = 0.1;

struct Tables {
  std::string markdown;  ///< tables.md
  /// tables.csv, long format, header: table,scenario,method,sweep_key,sweep_value,eval_key,
  /// eval_value,metric,mean,std,n,paper_mean,paper_std (paper acc already in m/s^2).
  std::string csv;
};

/// Builds the tables of the complete runs: per scenario without a swept key, a methods x metrics
/// table (velocity, acc, return, collisions per episode, merge outflow) beside the paper's; per
/// swept key, methods x values tables of return and velocity (with the paper's ablation row where
/// it has one); per extra-evaluation key, methods x values of return and its % change against the
/// method's own main evaluation.
Tables build_tables(const SweepData& sweep);

/// Plot data: learning curves, one row per (scenario, sweep value, method, episodes):
/// scenario,sweep_value,method,episodes,return_mean,return_std,n (across seeds, from each run's
/// metrics.csv: columns `episodes` and `return_mean`).
std::string learning_curves_csv(const SweepData& sweep);

/// Plot data for runs evaluated with automation switched on part way (summary automation_on_s
/// > 0), the lowest seed per (scenario, sweep value, method), first episode of its spacetime.csv:
/// velocity rows `label,method,time_s,velocity_mps,automation_on_s` (mean over vehicles) and
/// space-time rows `label,method,time_s,position_m,speed_mps,automation_on_s`.
struct AutomationData {
  std::string velocity_csv;
  std::string spacetime_csv;
  int runs = 0;
};
AutomationData automation_csvs(const SweepData& sweep);

struct ReportOptions {
  std::string python;       ///< "" = $CAVG_PYTHON, else /usr/bin/python3, else python3 on PATH
  std::string plot_script;  ///< "" = $CAVG_PLOT_SCRIPT, else tools/plot_report.py of the source tree
  bool plots = true;
};

/// Writes tables.md, tables.csv, data/*.csv and (when opt.plots) the PNGs into `out_dir`.
/// RuntimeError if the plot script fails (it fails on a blank or empty plot).
void write_report(const std::string& sweep_dir, const std::string& out_dir,
                  const ReportOptions& opt);

}  // namespace cavg::suite
