#include "cli/run_identity.hpp"

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/run_layout.hpp"
#include "cavg/rl/onpolicy/trainer.hpp"

namespace cavg::cli {

namespace {

std::string describe(const rl::CheckpointIdentity& ck) {
  return "run " + ck.run_id + ", config " + ck.config_hash;
}

void check_checkpoint(const std::string& dir, const std::optional<RunIdentity>& id) {
  const std::string ckpt = rl::checkpoint_path(dir);
  if (!path_exists(ckpt)) return;
  const rl::CheckpointIdentity ck = rl::read_checkpoint_identity(ckpt);
  const std::string id_file = path_join(dir, kIdentityFile);
  if (!id) {
    if (ck.run_id.empty()) return;  // a legacy run and its own legacy checkpoint
    throw InputError(ckpt + ": belongs to another run (" + describe(ck) + "), but " + dir +
                     " has no " + kIdentityFile +
                     " (a run written before run ids): it is not "
                     "this run's checkpoint");
  }
  const std::string mine = "run " + id->run_id + ", config " + id->config_hash + " in " + id_file;
  if (ck.run_id.empty()) {
    if (!id->legacy_checkpoint.empty() && file_hash(ckpt) == id->legacy_checkpoint) return;
    throw InputError(ckpt + ": carries no run identity, and it is not the checkpoint " + dir +
                     " adopted (" + mine + "): it is not this run's checkpoint");
  }
  if (ck.run_id != id->run_id || !id->has_hash(ck.config_hash))
    throw InputError(ckpt + ": belongs to " + describe(ck) + ", not to this run (" + mine + ")");
}

}  // namespace

std::optional<RunIdentity> verify_run(const std::string& dir, bool checkpoint) {
  std::optional<RunIdentity> id = read_identity(dir);
  if (id) check_config_unedited(dir, *id);
  if (checkpoint) check_checkpoint(dir, id);
  return id;
}

RunIdentity resume_identity(const std::string& dir, const std::optional<RunIdentity>& id,
                            const Config& cfg, bool& changed) {
  RunIdentity out;
  if (id) {
    out = *id;
  } else {
    out = make_identity(file_hash(RunLayout(dir).config()));
    const std::string ckpt = rl::checkpoint_path(dir);
    if (path_exists(ckpt)) out.legacy_checkpoint = file_hash(ckpt);
  }
  const std::string h = config_hash(cfg);
  if (h != out.config_hash) {
    if (!out.has_hash(h)) out.config_hashes.push_back(h);
    out.config_hash = h;
  }
  changed = !id || h != id->config_hash;
  return out;
}

}  // namespace cavg::cli
