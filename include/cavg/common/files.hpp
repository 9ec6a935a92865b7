// File helpers. Outputs are written so that a file either is complete or does not exist under its
// final name: contents go to "<path>.partial" and are renamed into place on commit.
#pragma once

#include <cstddef>
#include <fstream>
#include <string>

namespace cavg {

/// Creates `dir` and its parents (no-op if present). RuntimeError on failure.
void make_dirs(const std::string& dir);
bool path_exists(const std::string& path);
bool is_directory(const std::string& path);
/// Whole file as a string; InputError naming the file if it cannot be read.
std::string read_text_file(const std::string& path);
/// Writes `content` to "<path>.partial", flushes, renames onto `path`. RuntimeError on failure.
void write_file_atomic(const std::string& path, const std::string& content);
/// The same for `n` bytes at `data` (binary files such as checkpoints).
void write_file_atomic(const std::string& path, const char* data, std::size_t n);
/// Joins two path components with one '/'.
std::string path_join(const std::string& a, const std::string& b);
/// The absolute path of the executable `name`, looked up on PATH (or checked directly when it
/// contains '/'); "" if it is not an executable regular file.
std::string find_executable(const std::string& name);

/// An output stream whose file appears under its final name only after commit(). If the object is
/// destroyed without commit() (an exception unwound past it), the partial file is removed.
class AtomicOutput {
 public:
  explicit AtomicOutput(const std::string& path);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  std::ostream& stream() { return out_; }
  /// Flushes, closes and renames into place. RuntimeError on failure.
  void commit();
  const std::string& path() const { return path_; }

 private:
  std::string path_, tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

}  // namespace cavg
