// Helpers the files of the sweep report share (internal to suite/): report.cpp (loading a sweep,
// plot data, the plotter), report_tables.cpp (the tables) and paper_results.cpp (the paper's
// numbers).
#pragma once

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>

#include "cavg/suite/report.hpp"

namespace cavg::suite::report_detail {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline double num(const std::map<std::string, double>& m, const std::string& key) {
  const auto it = m.find(key);
  return it == m.end() ? kNaN : it->second;
}

inline std::string fmt(double v, const char* f = "%.3f") {
  if (!std::isfinite(v)) return "";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

inline std::string scenario_name(const RunEntry& r) {
  const auto it = r.strings.find("scenario");
  return it == r.strings.end() ? "" : it->second;
}

/// The paper's main-table row of (scenario, method), or null (paper_results.cpp).
const PaperRow* paper_row(const std::string& scenario, const std::string& method);
/// The paper's ablation entry of (key, value), or null (paper_results.cpp).
const PaperAblation* paper_ablation(const std::string& key, const std::string& value);

/// A summary the tables count: every field they read present and of its type, and the run's own
/// (method and seed of its index row; the bytes its run.json recorded, `main` for the run's own
/// summary, else an extra evaluation's). InputError naming the run and the file
/// (report_checks.cpp).
void check_summary(const RunEntry& r, const std::string& path,
                   const std::map<std::string, double>& numbers,
                   const std::map<std::string, std::string>& strings, bool main);

/// The number of updates run `r` recorded in its config.yaml (0 when it has none).
long recorded_updates(const RunEntry& r);

}  // namespace cavg::suite::report_detail
