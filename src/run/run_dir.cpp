#include "cavg/run/run_dir.hpp"

#include <fcntl.h>
#include <stdlib.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/utc_time.hpp"

namespace fs = std::filesystem;

namespace cavg::run {

namespace {

bool exists(const std::string& dir, const char* name) { return path_exists(path_join(dir, name)); }

// The nearest existing path at or above `p` ("" if none).
fs::path existing_ancestor(fs::path p) {
  std::error_code ec;
  p = fs::absolute(p, ec);
  while (!p.empty()) {
    if (fs::exists(fs::symlink_status(p, ec)) || fs::exists(p, ec)) return p;
    if (p == p.parent_path()) break;
    p = p.parent_path();
  }
  return {};
}

// Removes the temporary files directly inside `dir` that a killed writer left: *.partial
// (AtomicOutput) and *.ckpt.tmp (checkpoints).
void remove_partials(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    auto ends = [&](const std::string& suffix) {
      return n.size() > suffix.size() &&
             n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0;
    };
    if ((ends(".partial") || ends(".ckpt.tmp")) &&
        !fs::is_directory(e.symlink_status(ec))) {
      std::error_code rm;
      fs::remove(e.path(), rm);
    }
  }
}

std::string read_pid(int fd) {
  char buf[32] = {0};
  const ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
  std::string s = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

// Opens and locks <dir>/.cavg.lock; -1 with `holder` set when another process holds it.
int lock_dir(const std::string& dir, const std::string& flag, std::string& holder) {
  const std::string lock = path_join(dir, kLockFile);
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0)
      throw InputError(flag + " " + dir + ": cannot open the lock file " + kLockFile + ": " +
                       std::strerror(errno));
    if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      holder = read_pid(fd);
      close(fd);
      if (err == EWOULDBLOCK) return -1;
      throw InputError(flag + " " + dir + ": cannot lock " + kLockFile + ": " +
                       std::strerror(err));
    }
    // The previous owner may have removed the file (and its directory) between our open() and
    // flock(): then the lock is on a file nobody else will see; take the one that is there.
    struct stat a {}, b {};
    if (fstat(fd, &a) == 0 && stat(lock.c_str(), &b) == 0 && a.st_dev == b.st_dev &&
        a.st_ino == b.st_ino) {
      const std::string pid = std::to_string(getpid()) + "\n";
      if (ftruncate(fd, 0) == 0) {
        const ssize_t ignored = pwrite(fd, pid.data(), pid.size(), 0);
        (void)ignored;
      }
      return fd;
    }
    close(fd);
    make_dirs(dir);
  }
  throw InputError(flag + " " + dir + ": cannot lock " + kLockFile + " (it keeps disappearing)");
}

}  // namespace

const char* to_string(DirState s) {
  switch (s) {
    case DirState::kMissing: return "missing";
    case DirState::kEmpty: return "empty";
    case DirState::kResults: return "results of simulate/eval";
    case DirState::kTrainNoCheckpoint: return "training run without a checkpoint";
    case DirState::kTrain: return "training run";
  }
  return "?";
}

DirState inspect_run_dir(const std::string& dir) {
  if (!is_directory(dir)) return DirState::kMissing;
  if (exists(dir, run_files::kLatestCheckpoint.name)) return DirState::kTrain;
  if (exists(dir, run_files::kMetrics.name) || exists(dir, run_files::kSeeds.name) ||
      exists(dir, run_files::kCheckpoints.name))
    return DirState::kTrainNoCheckpoint;
  if (exists(dir, run_files::kSummary.name) || exists(dir, run_files::kSpacetime.name) ||
      exists(dir, run_files::kSumo.name))
    return DirState::kResults;
  // train writes config.yaml before anything else; simulate and eval write it last, after
  // summary.json. A lone config.yaml is a training run stopped before its first update.
  if (exists(dir, run_files::kConfig.name)) return DirState::kTrainNoCheckpoint;
  return DirState::kEmpty;
}

namespace {

// <run_dir>/config.yaml, which must exist.
std::string run_config_path(const std::string& run_dir) {
  const std::string path = RunLayout(run_dir).config();
  if (!path_exists(path)) throw InputError(run_dir + ": not a run directory (no config.yaml)");
  return path;
}

Config with_policy_of(const Config& run_cfg, Config cfg) {
  cfg.method = run_cfg.method;
  cfg.model = run_cfg.model;
  return cfg;
}

}  // namespace

Config policy_config(const std::string& run_dir, Config cfg) {
  return with_policy_of(load_run_config(run_config_path(run_dir)), std::move(cfg));
}

Config eval_config(const std::string& run_dir, const std::string& config,
                   const std::vector<std::string>& sets) {
  const std::string path = run_config_path(run_dir);
  if (config.empty()) return load_run_config(path, sets);
  const Config run_cfg = load_run_config(path);  // the run's first, as before
  return with_policy_of(run_cfg, load_config(config, sets));
}

bool key_may_change_on_resume(const std::string& key) {
  return key == "train.episodes" || key == "train.checkpoint_every" ||
         key.rfind("eval.", 0) == 0 || key.rfind("sumo.", 0) == 0;
}

namespace {

// UsageError when `dir` or one of its parents is a file.
void check_path(const std::string& dir, const std::string& flag) {
  if (dir.empty()) throw UsageError(flag + ": empty path");
  const fs::path anc = existing_ancestor(dir);
  std::error_code ec;
  if (!anc.empty() && !fs::is_directory(anc, ec)) {
    const bool self = fs::absolute(dir, ec).lexically_normal() == anc.lexically_normal();
    throw UsageError(flag + " " + dir + ": " +
                     (self ? std::string("is a file, not a directory")
                           : anc.string() + " is a file, not a directory"));
  }
}

// The table of run_dir.hpp: where training starts, or the refusal.
TrainStart apply_rule(const std::string& dir, DirState state, DirUse use,
                      const std::string& flag) {
  const std::string self = flag + " " + dir;
  switch (use) {
    case DirUse::kResults:
      if (state == DirState::kTrain || state == DirState::kTrainNoCheckpoint)
        throw InputError(self +
                         ": is a training run directory; its config.yaml and sumo.txt belong to "
                         "the run: write the results elsewhere, e.g. " +
                         flag + " " + path_join(dir, "eval-1"));
      return TrainStart::kFresh;
    case DirUse::kTrain:
      if (state == DirState::kTrain)
        throw InputError(dir + ": already holds a run with a checkpoint; use --resume " + dir +
                         " or another --out");
      if (state == DirState::kResults)
        throw InputError(dir + ": already holds a run (the results of simulate or eval); use "
                               "another --out");
      return TrainStart::kFresh;
    case DirUse::kResume:
      if (state == DirState::kTrain) return TrainStart::kFromCheckpoint;
      if (state == DirState::kTrainNoCheckpoint && exists(dir, run_files::kConfig.name))
        return TrainStart::kFromUpdateZero;
      if (state == DirState::kTrainNoCheckpoint)
        throw InputError(self + ": not a run directory (no config.yaml): start it again with "
                                "cavg train --config F --out " + dir);
      if (state == DirState::kMissing)
        throw InputError(self + ": not a run directory (it does not exist)");
      throw InputError(self + ": not a run directory (no training run in it: " +
                       to_string(state) + ")");
  }
  return TrainStart::kFresh;
}

}  // namespace

TrainStart RunDir::check(const std::string& dir, DirUse use, const std::string& flag) {
  check_path(dir, flag);
  return apply_rule(dir, inspect_run_dir(dir), use, flag);
}

TrainStart RunDir::check_writable(const std::string& dir, DirUse use, const std::string& flag) {
  const TrainStart start = check(dir, use, flag);
  const fs::path anc = existing_ancestor(dir);
  if (anc.empty()) throw InputError(flag + " " + dir + ": no existing parent directory");
  // What claim() does first: create the missing directories, then a file inside.
  std::string probe = (anc / ".cavg-dry-run-XXXXXX").string();
  if (!mkdtemp(probe.data()))
    throw InputError(flag + " " + dir + ": cannot create a directory in " + anc.string() + ": " +
                     std::strerror(errno));
  const std::string file = path_join(probe, kLockFile);
  const int fd = open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  const int err = errno;
  if (fd >= 0) close(fd);
  std::error_code ec;
  fs::remove_all(probe, ec);
  if (fd < 0)
    throw InputError(flag + " " + dir + ": cannot write a file in " + anc.string() + ": " +
                     std::strerror(err));
  return start;
}

namespace {

// The first free <run>/eval-N.
std::string free_results_place(const fs::path& run) {
  for (int i = 1;; ++i) {
    const fs::path p = run / ("eval-" + std::to_string(i));
    std::error_code ec;
    if (!fs::exists(fs::symlink_status(p, ec))) return p.string();
  }
}

}  // namespace

void RunDir::check_results_place(const std::string& dir, const std::string& flag,
                                 const std::string& evaluated_run) {
  if (dir.empty()) throw UsageError(flag + ": empty path");
  std::error_code ec;
  const fs::path out = fs::weakly_canonical(fs::absolute(dir, ec), ec);
  if (!evaluated_run.empty()) {
    const fs::path run = fs::weakly_canonical(fs::absolute(evaluated_run, ec), ec);
    if (out == run)
      throw InputError(flag + " " + dir +
                       ": is the evaluated run itself; write the results "
                       "elsewhere, e.g. " +
                       flag + " " + free_results_place(run));
  }
  for (fs::path p = out; !p.empty() && p != p.parent_path(); p = p.parent_path()) {
    const fs::path parent = p.parent_path();
    const std::string entry = p.filename().string();
    if (entry == run_files::kEval.name || entry == run_files::kCheckpoints.name ||
        entry == run_files::kNetwork.name) {
      const DirState st = inspect_run_dir(parent.string());
      if (st != DirState::kMissing && st != DirState::kEmpty)
        throw InputError(flag + " " + dir + ": is inside " + (parent / entry).string() +
                         "/, an entry of the run " + parent.string() + " (" + to_string(st) +
                         "); results written there would replace the run's own: write them "
                         "elsewhere, e.g. " +
                         flag + " " + free_results_place(parent));
    }
  }
}

RunDir RunDir::claim(const std::string& dir, DirUse use, const std::string& flag) {
  check_path(dir, flag);
  bool created = false;
  if (!is_directory(dir)) {
    if (use == DirUse::kResume) apply_rule(dir, DirState::kMissing, use, flag);  // throws
    std::error_code ec;
    created = fs::create_directories(dir, ec);
    if (ec)
      throw InputError(flag + " " + dir + ": cannot create the directory: " + ec.message());
  }
  std::string holder;
  int fd = -1;
  try {
    fd = lock_dir(dir, flag, holder);
  } catch (...) {
    if (created) {
      std::error_code ec;
      fs::remove(dir, ec);
    }
    throw;
  }
  if (fd < 0)  // another process holds it (and so the directory is not ours to remove)
    throw InputError(flag + " " + dir + ": in use by another cavg process" +
                     (holder.empty() ? std::string() : " (pid " + holder + ")") +
                     "; wait for it to finish or choose another directory");
  // From here the RunDir owns the lock and, on a refusal, removes what this claim created.
  const DirState state = inspect_run_dir(dir);
  RunDir rd(dir, fd, created, state, TrainStart::kFresh);
  rd.start_ = apply_rule(dir, state, use, flag);
  remove_partials(dir);
  if (use != DirUse::kResults) {
    remove_partials(RunLayout(dir).checkpoints());
    remove_partials(RunLayout(dir).eval().dir());
  }
  return rd;
}

RunDir::RunDir(RunDir&& o) noexcept
    : path_(std::move(o.path_)), fd_(o.fd_), created_(o.created_), state_(o.state_),
      start_(o.start_) {
  o.fd_ = -1;
  o.created_ = false;
}

RunDir::~RunDir() { release(); }

void RunDir::release() {
  if (fd_ < 0) return;
  if (created_) {
    // Still nothing but the lock file: the claim leaves nothing behind. The file goes while we
    // hold the lock; a process that opened it meanwhile sees it gone and retries (lock_dir).
    std::error_code ec;
    bool only_lock = true;
    for (const auto& e : fs::directory_iterator(path_, ec)) {
      if (e.path().filename() != kLockFile) {
        only_lock = false;
        break;
      }
    }
    if (!ec && only_lock) {
      fs::remove(file(kLockFile), ec);
      fs::remove(path_, ec);
    }
  }
  close(fd_);  // releases the flock
  fd_ = -1;
}

std::string RunDir::file(const std::string& name) const { return path_join(path_, name); }

void RunDir::write_config(const Config& cfg) const {
  write_file_atomic(RunLayout(path_).config(), to_yaml(cfg));
}

void RunDir::check_resume_changes(const Config& stored, const Config& requested) {
  for (const ConfigChange& c : config_diff(stored, requested)) {
    if (key_may_change_on_resume(c.key)) continue;
    throw ConfigError("--set", c.key,
                      "cannot change on --resume (the run was trained with " + c.before +
                          ", not " + c.after +
                          "); only train.episodes, train.checkpoint_every, eval.* and sumo.* may "
                          "change: train a new run for this");
  }
}

void RunDir::record_resume(const Config& stored, const Config& requested,
                           const std::string& from) const {
  const std::vector<ConfigChange> changes = config_diff(stored, requested);
  std::string line = utc_now("%Y-%m-%dT%H:%M:%SZ") + " resume from " + from + ":";
  if (changes.empty()) line += " no changes";
  for (std::size_t i = 0; i < changes.size(); ++i)
    line += std::string(i ? "," : "") + " " + changes[i].key + ": " + changes[i].before + " -> " +
            changes[i].after;
  line += "\n";
  // Appended through a full rewrite, so that the log is never left half-written.
  std::string text;
  if (path_exists(file(kResumeLog))) text = read_text_file(file(kResumeLog));
  write_file_atomic(file(kResumeLog), text + line);
  if (!changes.empty()) write_config(requested);
}

}  // namespace cavg::run
