// CSV helpers shared by the test groups that compare run directories (cli, mpi).
#pragma once

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cavg/common/csv.hpp"

namespace cavg_test {

/// Rows of a CSV file, each split into cells (cavg::parse_csv; no rows if it cannot be read).
inline std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return cavg::parse_csv(ss.str(), path);
}

/// <run>/metrics.csv without its timing columns (wall_s, env_steps_per_s), the only columns that
/// may differ between two runs of the same config and seed.
inline std::vector<std::vector<std::string>> metrics_without_timing(const std::string& run) {
  auto rows = read_csv(run + "/metrics.csv");
  if (rows.empty()) return rows;
  std::vector<int> drop;
  for (size_t i = 0; i < rows[0].size(); ++i)
    if (rows[0][i] == "wall_s" || rows[0][i] == "env_steps_per_s") drop.push_back(i);
  for (auto& r : rows)
    for (auto it = drop.rbegin(); it != drop.rend(); ++it) r.erase(r.begin() + *it);
  return rows;
}

}  // namespace cavg_test
