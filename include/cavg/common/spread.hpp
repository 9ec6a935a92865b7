// Repeated measurements summarised as median with min-max (the benchmarks' figures).
#pragma once

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace cavg {

struct Spread {
  double median = 0.0, min = 0.0, max = 0.0;
  int n = 0;
};

/// Median (mean of the two middle values for an even count), min and max of `v`.
/// std::invalid_argument for an empty `v`.
inline Spread spread_of(std::vector<double> v) {
  if (v.empty()) throw std::invalid_argument("spread_of: no values");
  std::sort(v.begin(), v.end());
  Spread s;
  s.n = static_cast<int>(v.size());
  s.min = v.front();
  s.max = v.back();
  const std::size_t h = v.size() / 2;
  s.median = v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
  return s;
}

/// "12.3 (11.9-13.0)" with `fmt` (a printf format for one double) for each figure.
inline std::string format_spread(const Spread& s, const char* fmt = "%.2f") {
  char a[64], b[64], c[64];
  std::snprintf(a, sizeof a, fmt, s.median);
  std::snprintf(b, sizeof b, fmt, s.min);
  std::snprintf(c, sizeof c, fmt, s.max);
  return std::string(a) + " (" + b + "-" + c + ")";
}

}  // namespace cavg
