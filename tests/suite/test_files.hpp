// Files for the suite tests: a fresh temporary directory, a file written with its parents.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

namespace suite_test_files {

// A fresh (emptied) directory <tmp>/<prefix><name>.
inline std::string fresh_tmpdir(const std::string& prefix, const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / (prefix + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

inline void write(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}

}  // namespace suite_test_files
