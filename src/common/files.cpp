#include "cavg/common/files.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "cavg/common/error.hpp"

namespace cavg {

namespace fs = std::filesystem;

namespace {
// The OS's reason for the last failed call ("No space left on device").
std::string os_reason(int err) { return err ? std::strerror(err) : "unknown reason"; }
}  // namespace

void make_dirs(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw RuntimeError(dir + ": cannot create directory: " + ec.message());
}

bool path_exists(const std::string& path) {
  std::error_code ec;
  return fs::exists(path, ec);
}

bool is_directory(const std::string& path) {
  std::error_code ec;
  return fs::is_directory(path, ec);
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_file_atomic(const std::string& path, const std::string& content) {
  AtomicOutput out(path);
  out.stream() << content;
  out.commit();
}

void write_file_atomic(const std::string& path, const char* data, std::size_t n) {
  AtomicOutput out(path);
  out.stream().write(data, static_cast<std::streamsize>(n));
  out.commit();
}

std::string path_join(const std::string& a, const std::string& b) {
  if (a.empty()) return b;
  if (a.back() == '/') return a + b;
  return a + "/" + b;
}

std::string find_executable(const std::string& name) {
  auto ok = [](const std::string& p) {
    std::error_code ec;
    return std::filesystem::is_regular_file(p, ec) && access(p.c_str(), X_OK) == 0;
  };
  auto absolute = [](const std::string& p) { return std::filesystem::absolute(p).string(); };
  if (name.empty()) return "";
  if (name.find('/') != std::string::npos) return ok(name) ? absolute(name) : "";
  const char* path = std::getenv("PATH");
  if (!path) return "";
  std::stringstream ss(path);
  for (std::string dir; std::getline(ss, dir, ':');) {
    const std::string full = path_join(dir.empty() ? "." : dir, name);
    if (ok(full)) return absolute(full);
  }
  return "";
}

AtomicOutput::AtomicOutput(const std::string& path)
    : path_(path), tmp_(path + ".partial") {
  errno = 0;
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_) throw RuntimeError(path + ": cannot open for writing: " + os_reason(errno));
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) {
    out_.close();
    std::remove(tmp_.c_str());
  }
}

void AtomicOutput::commit() {
  // errno is left as the failed write set it (the stream may have failed before the flush).
  out_.flush();
  if (!out_) throw RuntimeError(path_ + ": write failed: " + os_reason(errno));
  out_.close();
  if (!out_) throw RuntimeError(path_ + ": write failed: " + os_reason(errno));
  std::error_code ec;
  fs::rename(tmp_, path_, ec);
  if (ec) throw RuntimeError(path_ + ": cannot rename into place: " + ec.message());
  committed_ = true;
}

}  // namespace cavg
