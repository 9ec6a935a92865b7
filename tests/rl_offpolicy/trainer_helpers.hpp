// Helpers of the off-policy trainer tests (trainer_test.cpp, trainer_resume_test.cpp): a
// temporary directory, metrics.csv as rows and cells, and train options.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "cavg/common/files.hpp"
#include "../support/temp_dir.hpp"
#include "cavg/rl/offpolicy/ddpg.hpp"
#include "cavg/rl/onpolicy/trainer.hpp"
#include "small_config.hpp"

namespace cavg::rl::offtest {

/// The temp directory of these tests (cavg_offp_<tag>_<pid>).
class TempDir : public cavg_test::TempDir {
 public:
  explicit TempDir(const std::string& tag) : cavg_test::TempDir("offp", tag) {}
};

inline std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream is(s);
  while (std::getline(is, cur, sep)) out.push_back(cur);
  return out;
}

/// metrics.csv rows without wall_s (column 3) and env_steps_per_s (last column).
inline std::vector<std::string> deterministic_rows(const std::string& path) {
  std::vector<std::string> rows;
  for (const std::string& line : split(read_text_file(path), '\n')) {
    std::vector<std::string> f = split(line, ',');
    f.erase(f.begin() + 3);
    f.pop_back();
    std::string r;
    for (const std::string& x : f) r += x + ",";
    rows.push_back(r);
  }
  return rows;
}

inline int column(const std::string& name) {
  const std::vector<std::string> h = split(off_policy_metrics_header(), ',');
  for (std::size_t i = 0; i < h.size(); ++i)
    if (h[i] == name) return static_cast<int>(i);
  return -1;
}

inline std::vector<std::vector<std::string>> table(const std::string& path) {
  std::vector<std::vector<std::string>> t;
  for (const std::string& line : split(read_text_file(path), '\n')) t.push_back(split(line, ','));
  return t;
}

inline TrainOptions options_for(const std::string& dir) {
  TrainOptions o;
  o.out_dir = dir;
  return o;
}

}  // namespace cavg::rl::offtest

namespace cavg::rl {
// The helpers the off-policy trainer tests use by their short names.
using offtest::column;
using offtest::deterministic_rows;
using offtest::FakeEnv;
using offtest::FakeEnvSettings;
using offtest::offpolicy_settings;
using offtest::options_for;
using offtest::small_config;
using offtest::table;
using offtest::TempDir;
}  // namespace cavg::rl
