// A sweep re-validates a run's results against the run before counting it complete: a summary
// replaced by hand, or by another command, is not the run's (index.hpp).
#include <map>
#include <optional>
#include <string>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/identity.hpp"
#include "cavg/common/json.hpp"
#include "suite/index.hpp"

namespace cavg::suite::detail {

namespace {

// Why the summary at `path` is not run `run`'s ("" when it is). `main`: the run's own summary
// (eval/summary.json, or summary.json of idm), else an extra evaluation's.
std::string check_summary(const std::string& path, const RunSpec& run,
                          const std::optional<RunIdentity>& id, bool main,
                          const std::string& run_dir) {
  std::map<std::string, double> nums;
  std::map<std::string, std::string> strs;
  try {
    read_json_scalars(read_text_file(path), path, nums, strs);
  } catch (const Error& e) {
    return e.what();
  }
  if (strs["method"] != run.method)
    return path + ": holds results of method '" + strs["method"] + "', not " + run.method;
  if (!nums.count("seed") || nums["seed"] != static_cast<double>(run.seed))
    return path + ": holds results of another seed, not " + std::to_string(run.seed);
  const std::string dir = path.substr(0, path.rfind('/'));
  if (!id) {
    if (main && !strs["run_id"].empty())
      return path + ": carries run id " + strs["run_id"] + ", but the run has no " + kIdentityFile +
             " (results of another run)";
    return "";
  }
  const std::string mine = "run " + id->run_id + " of its " + kIdentityFile;
  // The summary the run (or the evaluation's own directory) recorded, byte for byte.
  std::optional<RunIdentity> own;
  try {
    own = main ? id : read_identity(dir);
  } catch (const Error& e) {
    return e.what();
  }
  if (!own || own->summary_hash.empty())
    return path + ": not recorded in " + path_join(main ? run_dir : dir, kIdentityFile) +
           " (written by another command)";
  if (file_hash(path) != own->summary_hash)
    return path + ": edited or replaced since it was written (its hash " + file_hash(path) +
           " is not the " + own->summary_hash + " recorded in " + kIdentityFile + ")";
  if (main && strs["run_id"] != id->run_id)
    return path + ": holds results of run '" + strs["run_id"] + "', not of " + mine;
  if (main && !id->has_hash(strs["config_hash"]))
    return path + ": results of config " + strs["config_hash"] + ", not of the run's config " +
           id->config_hash;
  if (!main && method_trains(run.method) && strs["policy_run_id"] != id->run_id)
    return path + ": evaluates the policy of run '" + strs["policy_run_id"] + "', not of " + mine;
  return "";
}

}  // namespace

std::string invalid_results(const Suite& suite, const RunSpec& run, const std::string& out_dir) {
  const std::string dir = path_join(out_dir, run.name);
  std::optional<RunIdentity> id;
  try {
    id = read_identity(dir);
    if (id) check_config_unedited(dir, *id);
  } catch (const Error& e) {
    return e.what();
  }
  std::string why = check_summary(path_join(dir, summary_relpath(run)), run, id, true, dir);
  for (const RunStep& step : run_steps(suite, run, out_dir)) {
    if (!why.empty()) break;
    if (step.output != path_join(dir, summary_relpath(run)))
      why = check_summary(step.output, run, id, false, dir);
  }
  return why;
}

std::string corrupt_note(const std::string& why, const std::string& run_dir) {
  return "corrupt: " + why + "; remove " + run_dir + " to run it again";
}

}  // namespace cavg::suite::detail
