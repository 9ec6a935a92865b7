#include "cli/common.hpp"

#include <cstdio>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"

namespace cavg::cli {

std::unique_ptr<env::SumoMultiAgentEnv> make_env(const Config& cfg, const std::string& out_dir,
                                                 int rank) {
  if (find_executable(cfg.sumo.netconvert).empty())
    throw InputError("netconvert executable '" + cfg.sumo.netconvert +
                     "' not found (key sumo.netconvert; install Debian's 'sumo' package)");
  make_dirs(out_dir);
  const std::string net_dir =
      cfg.sumo.network_dir.empty() ? path_join(out_dir, "network") : cfg.sumo.network_dir;
  if (rank > 0) return std::make_unique<env::SumoMultiAgentEnv>(
                    cfg, path_join(net_dir, "rank" + std::to_string(rank)));
  return std::make_unique<env::SumoMultiAgentEnv>(cfg, net_dir);
}

run::Summary write_eval_outputs(const std::string& dir, const Config& cfg, const std::string& method,
                                const std::vector<run::EpisodeMetrics>& eps,
                                const env::SumoMultiAgentEnv& env, run::SpacetimeWriter* st) {
  make_dirs(dir);
  if (st) st->commit();
  const run::Summary s = run::summarize(eps);
  write_file_atomic(path_join(dir, "sumo.txt"),
                    run::sumo_record(env.sumo_version(), env.sumo_args()));
  write_file_atomic(path_join(dir, "summary.json"),
                    run::summary_json(s, cfg, method, env.sumo_version()));
  return s;
}

void print_summary(const std::string& what, const run::Summary& s, const std::string& dir) {
  std::printf(
      "%s: %d episodes, velocity %.3f m/s, |accel| %.3f m/s^2, return %.2f +- %.2f, "
      "collisions %d%s\n",
      what.c_str(), s.episodes, s.velocity_mean_mps, s.accel_abs_mean_mps2, s.return_mean,
      s.return_std, s.collisions,
      s.outflow_vph > 0 ? (", outflow " + std::to_string(static_cast<int>(s.outflow_vph)) +
                           " veh/h").c_str()
                        : "");
  std::printf("results: %s\n", dir.c_str());
}

}  // namespace cavg::cli
