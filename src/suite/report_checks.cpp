// Checks of what a report reads (internal to suite/): a summary the tables count, and the
// length a run recorded.
#include <optional>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/identity.hpp"
#include "cavg/common/run_layout.hpp"
#include "suite/report_util.hpp"

namespace cavg::suite::report_detail {

// A summary the tables count: every field they read present and of its type, and the run's own
// (method and seed of its index row; the bytes its run.json recorded). InputError naming the run.
void check_summary(const RunEntry& r, const std::string& path,
                   const std::map<std::string, double>& numbers,
                   const std::map<std::string, std::string>& strings, bool main) {
  const std::string self = "run " + r.run + ": " + path;
  for (const char* key : {"scenario", "method"})
    if (!strings.count(key))
      throw InputError(self + ": field '" + key + "' missing or not a string");
  for (const char* key : {"seed", "episodes", "velocity_mean_mps", "accel_abs_mean_mps2",
                          "return_mean", "collisions"})
    if (!numbers.count(key))
      throw InputError(self + ": field '" + std::string(key) + "' missing or not a number");
  if (strings.at("method") != r.method)
    throw InputError(self + ": holds results of method " + strings.at("method") +
                     ", index.csv says " + r.method);
  if (numbers.at("seed") != static_cast<double>(r.seed))
    throw InputError(self + ": holds results of another seed than index.csv's " +
                     std::to_string(r.seed));
  const std::optional<RunIdentity> id =
      read_identity(main ? r.dir : path.substr(0, path.rfind('/')));
  if (id && !id->summary_hash.empty() && file_hash(path) != id->summary_hash)
    throw InputError(self +
                     ": edited or replaced since the run wrote it (its hash is not the one "
                     "recorded in " +
                     kIdentityFile + ")");
}

// The number of updates run `r` recorded in its config.yaml (0 when it has none).
long recorded_updates(const RunEntry& r) {
  const std::string p = RunLayout(r.dir).config();
  if (!path_exists(p)) return 0;
  const Config c = load_config(p);
  return (c.train.episodes + c.train.episodes_per_update - 1) / c.train.episodes_per_update;
}

}  // namespace cavg::suite::report_detail
