// The helper of the config tests (config_test.cpp, config_input_test.cpp).
#pragma once

#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"

namespace cavg::config_test {

/// The message of the ConfigError that parsing `yaml` (as "test.yaml") with the overrides `over`
/// throws; "" when it parses.
inline std::string error_of(const std::string& yaml, const std::vector<std::string>& over = {}) {
  try {
    cavg::parse_config(yaml, "test.yaml", over);
  } catch (const cavg::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace cavg::config_test
