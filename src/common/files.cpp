#include "cavg/common/files.hpp"

#include <fcntl.h>
#include <sys/statvfs.h>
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
// The OS's reason for a failed write of `file` ("No space left on device"). A stream's flush may
// leave errno unset: then the file system is asked whether it is full or read-only.
std::string os_reason(int err, const std::string& file = "") {
  if (err) return std::strerror(err);
  struct statvfs st {};
  const std::string dir = fs::path(file).parent_path().empty()
                              ? std::string(".")
                              : fs::path(file).parent_path().string();
  if (!file.empty() && statvfs(dir.c_str(), &st) == 0) {
    if (st.f_flag & ST_RDONLY) return std::strerror(EROFS);
    if (st.f_bavail == 0 || st.f_favail == 0) return std::strerror(ENOSPC);
  }
  return "the system gave no reason";
}

// Writes `n` bytes to "<path>.partial" with write(2) (so that errno is the failure's), then
// renames it onto `path`; the partial file is removed on any failure.
void write_bytes_atomic(const std::string& path, const char* data, std::size_t n) {
  const std::string tmp = path + ".partial";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw RuntimeError(path + ": cannot open for writing: " + std::strerror(errno));
  std::size_t done = 0;
  int err = 0;
  while (done < n) {
    const ssize_t w = ::write(fd, data + done, n - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      err = w < 0 ? errno : ENOSPC;
      break;
    }
    done += static_cast<std::size_t>(w);
  }
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err != 0) {
    std::remove(tmp.c_str());
    throw RuntimeError(path + ": write failed: " + std::strerror(err));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw RuntimeError(path + ": cannot rename into place: " + ec.message());
  }
}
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
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file: " + os_reason(errno));
  std::error_code dir_ec;
  if (fs::is_directory(path, dir_ec)) throw InputError(path + ": cannot read: it is a directory");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_file_atomic(const std::string& path, const std::string& content) {
  write_bytes_atomic(path, content.data(), content.size());
}

void write_file_atomic(const std::string& path, const char* data, std::size_t n) {
  write_bytes_atomic(path, data, n);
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
  if (!out_) throw RuntimeError(path + ": cannot open for writing: " + os_reason(errno, tmp_));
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
  if (!out_) throw RuntimeError(path_ + ": write failed: " + os_reason(errno, tmp_));
  out_.close();
  if (!out_) throw RuntimeError(path_ + ": write failed: " + os_reason(errno, tmp_));
  std::error_code ec;
  fs::rename(tmp_, path_, ec);
  if (ec) throw RuntimeError(path_ + ": cannot rename into place: " + ec.message());
  committed_ = true;
}

}  // namespace cavg
