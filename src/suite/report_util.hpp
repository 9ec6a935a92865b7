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

}  // namespace cavg::suite::report_detail
