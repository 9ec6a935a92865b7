#include "cavg/common/identity.hpp"

#include <sys/random.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>
#include <sstream>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/hash.hpp"
#include "cavg/common/json.hpp"

namespace cavg {

namespace {

std::string hex64(std::uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

bool is_hex(const std::string& s, std::size_t n) {
  if (s.size() != n) return false;
  for (char c : s)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

}  // namespace

bool RunIdentity::has_hash(const std::string& h) const {
  if (h == config_hash) return true;
  for (const auto& x : config_hashes)
    if (x == h) return true;
  return false;
}

std::string new_run_id() {
  unsigned char bytes[16];
  std::size_t got = 0;
  while (got < sizeof bytes) {
    const ssize_t n = getrandom(bytes + got, sizeof bytes - got, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0)
      throw RuntimeError(std::string("cannot draw a run id: getrandom: ") + std::strerror(errno));
    got += static_cast<std::size_t>(n);
  }
  std::string s;
  char b[3];
  for (unsigned char c : bytes) {
    std::snprintf(b, sizeof b, "%02x", c);
    s += b;
  }
  return s;
}

std::string file_hash(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw InputError(path + ": cannot read: " + std::strerror(errno));
  std::uint64_t h = kFnvOffsetBasis;
  char buf[65536];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) h = fnv1a64(buf, n, h);
  const bool bad = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  if (bad) throw InputError(path + ": cannot read: " + std::strerror(err));
  return hex64(h);
}

std::optional<RunIdentity> read_identity(const std::string& dir) {
  const std::string path = path_join(dir, kIdentityFile);
  if (!path_exists(path)) return std::nullopt;
  std::map<std::string, double> numbers;
  std::map<std::string, std::string> strings;
  read_json_scalars(read_text_file(path), path, numbers, strings);
  RunIdentity id;
  id.run_id = strings["run_id"];
  id.config_hash = strings["config_hash"];
  id.legacy_checkpoint = strings["legacy_checkpoint"];
  id.summary_hash = strings["summary_hash"];
  std::istringstream hs(strings["config_hashes"]);
  for (std::string h; hs >> h;) id.config_hashes.push_back(h);
  if (!is_hex(id.run_id, 32)) throw InputError(path + ": malformed run identity (run_id)");
  if (!is_hex(id.config_hash, 16))
    throw InputError(path + ": malformed run identity (config_hash)");
  for (const auto& h : id.config_hashes)
    if (!is_hex(h, 16)) throw InputError(path + ": malformed run identity (config_hashes)");
  if (!id.legacy_checkpoint.empty() && !is_hex(id.legacy_checkpoint, 16))
    throw InputError(path + ": malformed run identity (legacy_checkpoint)");
  if (!id.summary_hash.empty() && !is_hex(id.summary_hash, 16))
    throw InputError(path + ": malformed run identity (summary_hash)");
  return id;
}

void write_identity(const std::string& dir, const RunIdentity& id) {
  std::string hashes;
  for (const auto& h : id.config_hashes) hashes += (hashes.empty() ? "" : " ") + h;
  JsonObject j;
  j.set("run_id", id.run_id).set("config_hash", id.config_hash).set("config_hashes", hashes);
  if (!id.legacy_checkpoint.empty()) j.set("legacy_checkpoint", id.legacy_checkpoint);
  if (!id.summary_hash.empty()) j.set("summary_hash", id.summary_hash);
  write_file_atomic(path_join(dir, kIdentityFile), j.dump());
}

RunIdentity make_identity(const std::string& config_hash) {
  RunIdentity id;
  id.run_id = new_run_id();
  id.config_hash = config_hash;
  id.config_hashes = {config_hash};
  return id;
}

void check_config_unedited(const std::string& dir, const RunIdentity& id) {
  const std::string cfg = RunLayout(dir).config();
  const std::string h = file_hash(cfg);
  if (id.has_hash(h)) return;
  throw InputError(cfg + ": edited since the run wrote it (its hash is " + h + ", " +
                   path_join(dir, kIdentityFile) + " records " + id.config_hash +
                   "); restore it, and change keys with --set on --resume instead");
}

}  // namespace cavg
