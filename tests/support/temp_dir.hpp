// A fresh directory under the system temp dir, named after its test group, tag and the process
// id (so that two test binaries never share one), removed on destruction.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include "cavg/common/files.hpp"

namespace cavg_test {

class TempDir {
 public:
  TempDir(const std::string& group, const std::string& tag) {
    path_ = (std::filesystem::temp_directory_path() /
             ("cavg_" + group + "_" + tag + "_" + std::to_string(::getpid())))
                .string();
    std::filesystem::remove_all(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  /// `name` below the directory.
  std::string sub(const std::string& name) const { return cavg::path_join(path_, name); }

 private:
  std::string path_;
};

}  // namespace cavg_test
