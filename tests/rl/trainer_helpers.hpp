// Helpers of the trainer tests (trainer_test.cpp, trainer_failures_test.cpp): a temporary
// directory, the deterministic part of metrics.csv, train options, the churning fake env and the
// message of an expected exception.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cavg/common/files.hpp"
#include "../support/temp_dir.hpp"
#include "cavg/rl/onpolicy/trainer.hpp"
#include "small_config.hpp"

namespace cavg::rl::test {

/// The temp directory of these tests (cavg_rl_<tag>_<pid>).
class TempDir : public cavg_test::TempDir {
 public:
  explicit TempDir(const std::string& tag) : cavg_test::TempDir("rl", tag) {}
};

inline std::string slurp(const std::string& path) { return read_text_file(path); }

/// metrics.csv without the non-deterministic columns (wall_s = column 3, the last column).
inline std::vector<std::string> deterministic_rows(const std::string& path) {
  std::istringstream is(slurp(path));
  std::vector<std::string> rows;
  std::string line;
  while (std::getline(is, line)) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    std::string c;
    while (std::getline(ls, c, ',')) cells.push_back(c);
    std::string kept;
    for (std::size_t i = 0; i + 1 < cells.size(); ++i) {
      if (i == 3) continue;
      kept += cells[i] + ",";
    }
    rows.push_back(kept);
  }
  return rows;
}

inline TrainOptions opts(const std::string& dir) {
  TrainOptions o;
  o.out_dir = dir;
  return o;
}

inline FakeEnvSettings churn_env() {
  FakeEnvSettings es;
  es.collide_at_step = 5;  // even-seed episodes end by collision
  return es;
}

template <class E>
std::string expect_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no exception";
  return "";
}

}  // namespace cavg::rl::test
