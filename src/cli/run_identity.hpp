// The run identity checks of resume and eval (cavg/common/identity.hpp, docs/run-identity.md).
#pragma once

#include <optional>
#include <string>

#include "cavg/common/config.hpp"
#include "cavg/common/identity.hpp"

namespace cavg::cli {

/// Checks run directory `dir` before a resume or an evaluation reads it, changing nothing:
/// - with a run.json: config.yaml must be unedited (its hash one of the run's), and the checkpoint
///   (when `checkpoint` is set and the file exists) must carry the run's id and one of its config
///   hashes, or be the legacy checkpoint the run adopted;
/// - without one (a run written before run ids): a checkpoint that carries an identity is refused.
/// InputError (exit 2) naming the files and both identities. Returns the identity (nullopt for a
/// legacy run).
std::optional<RunIdentity> verify_run(const std::string& dir, bool checkpoint);

/// The identity a resume of `dir` continues under, written by the caller (write_identity) when
/// `changed` comes back set, before config.yaml is rewritten: a legacy run is adopted (a new id;
/// config hash of its config.yaml; its current checkpoint accepted), and a config `cfg` that
/// differs from the stored one adds its hash to the run's. Writes nothing.
RunIdentity resume_identity(const std::string& dir, const std::optional<RunIdentity>& id,
                            const Config& cfg, bool& changed);

}  // namespace cavg::cli
