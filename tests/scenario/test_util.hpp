// Helpers shared by the scenario tests: temp directories, file reading, .net.xml line lookups.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cavg/common/config.hpp"
#include "gtest/gtest.h"

namespace cavg::scenario::testing {

/// A fresh directory under the system temp dir, removed on destruction.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("cavg_scenario_" + std::string(info ? info->name() : "x") + "_" +
             std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string str(const std::string& sub = "") const { return (path_ / sub).string(); }

 private:
  std::filesystem::path path_;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in.good()) << "cannot read " << path;
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The first line of `text` containing `needle` ("" if none).
inline std::string line_with(const std::string& text, const std::string& needle) {
  const size_t at = text.find(needle);
  if (at == std::string::npos) return "";
  const size_t b = text.rfind('\n', at);
  const size_t e = text.find('\n', at);
  return text.substr(
      b == std::string::npos ? 0 : b + 1,
      (e == std::string::npos ? text.size() : e) - (b == std::string::npos ? 0 : b + 1));
}

/// Value of attribute `name` on `line` ("" if absent).
inline std::string attr_of(const std::string& line, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const size_t at = line.find(key);
  if (at == std::string::npos) return "";
  const size_t b = at + key.size();
  return line.substr(b, line.find('"', b) - b);
}

inline Config ring_config(double penetration = 0.18) {
  Config c;
  c.scenario.name = "ring";
  c.traffic.vehicles = 22;
  c.traffic.penetration = penetration;
  return c;
}

/// The scenario's config with its defaults (the scenario-dependent keys of config.cpp, e.g. the
/// calibrated human vTypes of scenarios.md section 7), as a file naming only the scenario gets.
inline Config scenario_defaults(const char* name) {
  return parse_config(std::string("scenario: {name: ") + name + "}\n", "test");
}

inline Config eight_config(int lanes = 1) {
  Config c = scenario_defaults("figure_eight");
  c.scenario.figure_eight.lanes = lanes;
  c.traffic.vehicles = 14;
  c.traffic.penetration = 0.5;
  return c;
}

inline Config merge_config(double inflow_vph = 2000.0, double penetration = 0.25) {
  Config c = scenario_defaults("merge");
  c.scenario.merge.inflow_vph = inflow_vph;
  c.traffic.penetration = penetration;
  return c;
}

}  // namespace cavg::scenario::testing
