#include "cavg/nn/checkpoint.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <system_error>
#include <vector>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/hash.hpp"


namespace cavg::nn {

namespace {

constexpr char kMagic[8] = {'C', 'A', 'V', 'G', 'C', 'K', 'P', '1'};

class Writer {
 public:
  template <typename T>
  void pod(const T& v) {
    raw(&v, sizeof(T));
  }
  void raw(const void* p, std::size_t n) {
    const auto* c = static_cast<const char*>(p);
    buf_.insert(buf_.end(), c, c + n);
  }
  void str(const std::string& s) {
    pod(static_cast<std::uint64_t>(s.size()));
    raw(s.data(), s.size());
  }
  void mat_values(const Mat& m) { raw(m.data(), sizeof(float) * static_cast<std::size_t>(m.size())); }
  std::vector<char>& bytes() { return buf_; }

 private:
  std::vector<char> buf_;
};

class Reader {
 public:
  Reader(const std::vector<char>& buf, std::size_t end, std::string file)
      : buf_(buf), end_(end), file_(std::move(file)) {}
  template <typename T>
  T pod() {
    T v;
    raw(&v, sizeof(T));
    return v;
  }
  void raw(void* p, std::size_t n) {
    if (n > end_ - pos_) fail("truncated or corrupt (record runs past the end of the file)");
    std::memcpy(p, buf_.data() + pos_, n);
    pos_ += n;
  }
  std::string str(std::size_t max_len) {
    const auto n = pod<std::uint64_t>();
    if (n > max_len || n > end_ - pos_) fail("truncated or corrupt (bad string length)");
    std::string s(buf_.data() + pos_, static_cast<std::size_t>(n));
    pos_ += n;
    return s;
  }
  void mat_values(Mat& m) { raw(m.data(), sizeof(float) * static_cast<std::size_t>(m.size())); }
  std::size_t pos() const { return pos_; }
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError("checkpoint '" + file_ + "': " + what);
  }

 private:
  const std::vector<char>& buf_;
  std::size_t end_;
  std::size_t pos_ = 0;
  std::string file_;
};

}  // namespace

std::uint64_t architecture_fingerprint(const ParamStore& store, const std::string& architecture) {
  std::uint64_t h = fnv1a64(architecture.data(), architecture.size());
  for (std::size_t i = 0; i < store.size(); ++i) {
    const Param& p = store.at(i);
    const std::uint64_t len = p.name.size();
    h = fnv1a64(&len, sizeof(len), h);
    h = fnv1a64(p.name.data(), p.name.size(), h);
    const std::int32_t shape[2] = {static_cast<std::int32_t>(p.value.rows()),
                                   static_cast<std::int32_t>(p.value.cols())};
    h = fnv1a64(shape, sizeof(shape), h);
  }
  return h;
}

std::string fingerprint_hex(std::uint64_t fingerprint) {
  static const char* kHex = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 15; i >= 0; --i) {
    s[i] = kHex[fingerprint & 0xf];
    fingerprint >>= 4;
  }
  return s;
}

void save_checkpoint(const std::filesystem::path& file, const ParamStore& store, const Adam* adam,
                     const std::string& architecture, const std::string& blob) {
  Writer w;
  w.raw(kMagic, sizeof(kMagic));
  w.pod(kCheckpointVersion);
  w.pod(architecture_fingerprint(store, architecture));
  w.pod(static_cast<std::uint32_t>(store.size()));
  for (std::size_t i = 0; i < store.size(); ++i) {
    const Param& p = store.at(i);
    w.pod(static_cast<std::uint32_t>(p.name.size()));
    w.raw(p.name.data(), p.name.size());
    w.pod(static_cast<std::int32_t>(p.value.rows()));
    w.pod(static_cast<std::int32_t>(p.value.cols()));
    w.mat_values(p.value);
  }
  w.pod(static_cast<std::uint8_t>(adam != nullptr ? 1 : 0));
  if (adam != nullptr) {
    if (adam->first_moments().size() != store.size()) {
      throw RuntimeError("save_checkpoint: Adam state does not match the parameter store");
    }
    w.pod(static_cast<std::int64_t>(adam->step_count()));
    for (std::size_t i = 0; i < store.size(); ++i) {
      w.mat_values(adam->first_moments()[i]);
      w.mat_values(adam->second_moments()[i]);
    }
  }
  w.str(blob);
  const std::uint64_t sum = fnv1a64(w.bytes().data(), w.bytes().size());
  w.pod(sum);

  std::error_code ec;
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path(), ec);
  write_file_atomic(file.string(), w.bytes().data(), w.bytes().size());
}

namespace {

// The whole file, its magic, format version and checksum verified; `body` gets the size of the
// checksummed part.
std::vector<char> read_verified_file(const std::filesystem::path& file, const std::string& name,
                                     std::size_t& body) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw InputError("checkpoint '" + name + "': is a directory, not a checkpoint file");
  errno = 0;
  std::ifstream in(file, std::ios::binary);
  if (!in)
    throw InputError("checkpoint '" + name +
                     "': cannot open file: " + (errno ? std::strerror(errno) : "unknown error"));
  std::vector<char> buf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad())
    throw InputError("checkpoint '" + name +
                     "': read error: " + (errno ? std::strerror(errno) : "unknown error"));

  constexpr std::size_t kHeader = sizeof(kMagic) + sizeof(std::uint32_t) + sizeof(std::uint64_t);
  if (buf.size() < sizeof(kMagic) || std::memcmp(buf.data(), kMagic, sizeof(kMagic)) != 0) {
    throw InputError("checkpoint '" + name + "': not a CAVG checkpoint (bad magic)" +
                     (buf.size() < sizeof(kMagic) ? " or truncated" : ""));
  }
  if (buf.size() < kHeader + sizeof(std::uint64_t)) {
    throw InputError("checkpoint '" + name + "': truncated (" + std::to_string(buf.size()) +
                     " bytes)");
  }
  std::uint32_t version;
  std::memcpy(&version, buf.data() + sizeof(kMagic), sizeof(version));
  if (version != kCheckpointVersion) {
    throw InputError("checkpoint '" + name + "': format version " + std::to_string(version) +
                     ", this build reads version " + std::to_string(kCheckpointVersion));
  }
  body = buf.size() - sizeof(std::uint64_t);
  std::uint64_t stored_sum;
  std::memcpy(&stored_sum, buf.data() + body, sizeof(stored_sum));
  if (fnv1a64(buf.data(), body) != stored_sum) {
    throw InputError("checkpoint '" + name + "': truncated or corrupt (checksum mismatch)");
  }
  return buf;
}

// One parameter's record header: its name and its shape.
struct ParamHeader {
  std::string name;
  std::int32_t rows = 0, cols = 0;
};

ParamHeader read_param_header(Reader& r) {
  const auto len = r.pod<std::uint32_t>();
  if (len > 4096) r.fail("truncated or corrupt (bad name length)");
  ParamHeader h;
  h.name.assign(len, '\0');
  r.raw(h.name.data(), len);
  h.rows = r.pod<std::int32_t>();
  h.cols = r.pod<std::int32_t>();
  return h;
}

// The header after the magic and the parameter values, checked against `store` and
// `architecture`.
std::vector<Mat> read_parameters(Reader& r, const ParamStore& store,
                                 const std::string& architecture, const std::string& name) {
  char magic[sizeof(kMagic)];
  r.raw(magic, sizeof(magic));
  r.pod<std::uint32_t>();
  const auto file_fp = r.pod<std::uint64_t>();
  const std::uint64_t want_fp = architecture_fingerprint(store, architecture);
  if (file_fp != want_fp) {
    throw InputError("checkpoint '" + name + "': architecture mismatch (file fingerprint " +
                     fingerprint_hex(file_fp) + ", expected " + fingerprint_hex(want_fp) + " for " +
                     architecture + ")");
  }
  const auto count = r.pod<std::uint32_t>();
  if (count != store.size()) r.fail("architecture mismatch (parameter count)");
  std::vector<Mat> values(count);
  for (std::uint32_t i = 0; i < count; ++i) {
    const Param& p = store.at(i);
    const auto [pname, rows, cols] = read_param_header(r);
    if (pname != p.name || rows != p.value.rows() || cols != p.value.cols()) {
      r.fail("architecture mismatch (parameter '" + pname + "' vs '" + p.name + "')");
    }
    values[i].resize(rows, cols);
    r.mat_values(values[i]);
  }
  return values;
}

// The optimiser record: its step and the moments of every parameter (shaped like `values`).
struct AdamRecord {
  std::int64_t step = 0;
  std::vector<Mat> m, v;
};

// The optimiser record, if the file has one; `need` (resuming) makes its absence an error.
AdamRecord read_adam(Reader& r, const std::vector<Mat>& values, bool need) {
  AdamRecord a;
  const auto has_adam = r.pod<std::uint8_t>();
  if (has_adam > 1) r.fail("truncated or corrupt (bad optimiser flag)");
  if (has_adam == 1) {
    a.step = r.pod<std::int64_t>();
    if (a.step < 0) r.fail("truncated or corrupt (negative optimiser step)");
    a.m.resize(values.size());
    a.v.resize(values.size());
    for (std::size_t i = 0; i < values.size(); ++i) {
      a.m[i].resize(values[i].rows(), values[i].cols());
      a.v[i].resize(values[i].rows(), values[i].cols());
      r.mat_values(a.m[i]);
      r.mat_values(a.v[i]);
    }
  } else if (need) {
    r.fail("holds no optimiser state, but resuming needs it");
  }
  return a;
}

}  // namespace

std::string load_checkpoint(const std::filesystem::path& file, ParamStore& store, Adam* adam,
                            const std::string& architecture) {
  const std::string name = file.string();
  std::size_t body = 0;
  const std::vector<char> buf = read_verified_file(file, name, body);
  Reader r(buf, body, name);
  std::vector<Mat> values = read_parameters(r, store, architecture, name);
  AdamRecord state = read_adam(r, values, adam != nullptr);
  std::string blob = r.str(body);
  if (r.pos() != body) r.fail("truncated or corrupt (trailing bytes)");
  if (adam != nullptr && adam->first_moments().size() != store.size()) {
    r.fail("the optimiser does not match the parameter store");
  }

  // Everything validated: commit.
  for (std::size_t i = 0; i < values.size(); ++i) store.at(i).value = std::move(values[i]);
  if (adam != nullptr) adam->set_state(state.step, std::move(state.m), std::move(state.v));
  return blob;
}

std::string read_checkpoint_blob(const std::filesystem::path& file) {
  const std::string name = file.string();
  std::size_t body = 0;
  const std::vector<char> buf = read_verified_file(file, name, body);
  Reader r(buf, body, name);
  char magic[sizeof(kMagic)];
  r.raw(magic, sizeof(magic));
  r.pod<std::uint32_t>();
  r.pod<std::uint64_t>();
  const auto count = r.pod<std::uint32_t>();
  std::size_t floats = 0;
  for (std::uint32_t i = 0; i < count; ++i) {
    const auto [pname, rows, cols] = read_param_header(r);
    if (rows < 0 || cols < 0) r.fail("truncated or corrupt (bad shape)");
    const std::size_t n = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
    std::vector<float> skip(n);
    r.raw(skip.data(), n * sizeof(float));
    floats += n;
  }
  const auto has_adam = r.pod<std::uint8_t>();
  if (has_adam > 1) r.fail("truncated or corrupt (bad optimiser flag)");
  if (has_adam == 1) {
    r.pod<std::int64_t>();
    std::vector<float> skip(2 * floats);
    r.raw(skip.data(), skip.size() * sizeof(float));
  }
  std::string blob = r.str(body);
  if (r.pos() != body) r.fail("truncated or corrupt (trailing bytes)");
  return blob;
}

}  // namespace cavg::nn
