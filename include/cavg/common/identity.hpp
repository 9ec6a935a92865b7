// A run's identity: <dir>/run.json, written by every command that creates a run directory (train,
// simulate, eval), and the identity a checkpoint carries.
//
//   {"run_id": "<32 hex digits, random>", "config_hash": "<16 hex>", "config_hashes": "h1 h2 ...",
//    "legacy_checkpoint": "<16 hex>", "summary_hash": "<16 hex>"}
//
// - config_hash is config_hash() of the resolved config, i.e. FNV-1a 64 of config.yaml's bytes as
//   the run wrote them (so an edit of config.yaml, even one that parses, is seen);
// - config_hashes lists every hash the run's config has had, oldest first: a resume that changes a
//   key with --set appends the new one (a checkpoint written before that change stays the run's);
// - legacy_checkpoint: set when a run written before run ids was adopted by a resume; the FNV-1a 64
//   of that checkpoint's bytes, the one checkpoint without an identity the run accepts;
// - summary_hash: FNV-1a 64 of the summary.json the run wrote last (a training run's
//   eval/summary.json, a results directory's summary.json), so that a summary edited or replaced
//   by hand is seen (the sweep checks it before counting a run complete).
// A directory without run.json is a legacy run (docs/run-identity.md): resume adopts it, eval
// evaluates it without the checks.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "cavg/common/run_layout.hpp"

namespace cavg {

struct RunIdentity {
  std::string run_id;
  std::string config_hash;                 ///< the current config's hash (config.yaml)
  std::vector<std::string> config_hashes;  ///< every hash the config has had, current last
  std::string legacy_checkpoint;           ///< "" unless adopted from a legacy run
  std::string summary_hash;                ///< "" until the run's summary.json is written

  bool has_hash(const std::string& h) const;
};

/// The identity file inside a run directory.
inline constexpr const char* kIdentityFile = run_files::kIdentity.name;

/// 128 random bits as 32 hex digits (getrandom(2)).
std::string new_run_id();

/// FNV-1a 64 of the file's bytes as 16 hex digits; InputError naming the file (with errno text)
/// when it cannot be read.
std::string file_hash(const std::string& path);

/// <dir>/run.json, or nullopt when the directory holds none; InputError naming the file when it is
/// unreadable or malformed.
std::optional<RunIdentity> read_identity(const std::string& dir);

/// Writes <dir>/run.json atomically.
void write_identity(const std::string& dir, const RunIdentity& id);

/// A new identity for a config whose resolved YAML hashes to `config_hash`.
RunIdentity make_identity(const std::string& config_hash);

/// InputError unless <dir>/config.yaml's bytes hash to one of the identity's config hashes (it was
/// edited since the run wrote it): names config.yaml, run.json and both hashes.
void check_config_unedited(const std::string& dir, const RunIdentity& id);

}  // namespace cavg
