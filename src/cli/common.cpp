#include "cli/common.hpp"

#include <signal.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/run_layout.hpp"
#include "cavg/nn/backend.hpp"
#include "cavg/nn/lanes.hpp"
#include "cavg/scenario/registry.hpp"

namespace cavg::cli {

namespace {

std::atomic<int> g_stop_signal{0};

void on_stop_signal(int sig) { g_stop_signal.store(sig); }

}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stop_requested() { return g_stop_signal.load() != 0; }

int stop_exit_code() { return g_stop_signal.load() == SIGINT ? 128 + SIGINT : 128 + SIGTERM; }

void use_nn_backend(const Config& cfg) {
  nn::set_gemm_backend(cfg.nn.backend == NnBackend::kXsmm ? nn::GemmBackend::kXsmm
                                                          : nn::GemmBackend::kEigen);
  use_nn_threads();
}

void use_nn_threads() {
  try {
    nn::set_threads(nn::default_threads());
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string(e.what()) + " (the update's thread count; docs/performance.md)");
  }
}

void check_sumo_inputs(const Config& cfg) {
  scenario::check_scenario_inputs(cfg, false);  // a user's scenario: its files
  if (find_executable(cfg.sumo.netconvert).empty())
    throw InputError("netconvert executable '" + cfg.sumo.netconvert +
                     "' not found (key sumo.netconvert in " + cfg.source +
                     "; install Debian's 'sumo' package)");
  if (!cfg.sumo.network_dir.empty()) {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::path p = fs::absolute(cfg.sumo.network_dir, ec);
    while (!p.empty() && !fs::exists(p, ec) && p != p.parent_path()) p = p.parent_path();
    if (fs::exists(p, ec) && !fs::is_directory(p, ec))
      throw ConfigError(cfg.source, "sumo.network_dir",
                        "'" + cfg.sumo.network_dir + "' is not a directory (" + p.string() +
                            " is a file)");
  }
}

std::unique_ptr<env::MultiAgentEnv> make_env(const Config& cfg, const std::string& out_dir,
                                             int rank) {
  check_sumo_inputs(cfg);
  make_dirs(out_dir);
  const std::string net_dir =
      cfg.sumo.network_dir.empty() ? RunLayout(out_dir).network() : cfg.sumo.network_dir;
  if (rank > 0) return env::make_sumo_env(cfg, path_join(net_dir, "rank" + std::to_string(rank)));
  return env::make_sumo_env(cfg, net_dir);
}

run::Summary write_eval_outputs(const std::string& dir, const Config& cfg,
                                const std::string& method,
                                const std::vector<run::EpisodeMetrics>& eps,
                                const env::MultiAgentEnv& env, run::SpacetimeWriter* st,
                                const run::SummaryIds& ids) {
  make_dirs(dir);
  if (st) st->commit();
  const run::Summary s = run::summarize(eps);
  write_sumo_record(dir, env);
  write_file_atomic(RunLayout(dir).summary(),
                    run::summary_json(s, cfg, method, env.sim_version(), ids));
  return s;
}

void write_sumo_record(const std::string& dir, const env::MultiAgentEnv& env) {
  write_file_atomic(RunLayout(dir).sumo(), run::sumo_record(env.sim_version(), env.sim_args()));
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
