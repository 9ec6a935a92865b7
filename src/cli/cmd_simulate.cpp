// cavg simulate: the IDM baseline, headless. Every vehicle, CAVs included, drives Flow's IDM with
// noise; no learning.
#include <spdlog/spdlog.h>

#include <cstdio>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/identity.hpp"
#include "cavg/common/run_layout.hpp"
#include "cavg/run/run_dir.hpp"
#include "cli/args.hpp"
#include "cli/common.hpp"

namespace cavg::cli {

namespace {
const char* kSimulateUsage =
    "usage: cavg simulate --config F --out DIR [--set key=value ...] [--episodes N]\n"
    "                     [--spacetime-every N] [--dry-run]\n"
    "Runs eval.episodes episodes (fresh seeds derived from `seed`) with every vehicle driven by\n"
    "the human IDM and writes summary.json, spacetime.csv, config.yaml and sumo.txt into DIR.\n"
    "--spacetime-every 0 skips the space-time CSV. DIR must not hold a training run.\n"
    "--dry-run checks the config and DIR and writes nothing. SIGINT/SIGTERM stop it (nothing of\n"
    "the unfinished results is left).\n";
}

int cmd_simulate(int argc, char** argv) {
  const Args a = parse_args(argc, argv, "simulate",
                            {"config", "out", "set", "episodes", "spacetime-every", "dry-run"});
  if (print_help_if_asked(a, kSimulateUsage)) return 0;
  if (a.config.empty()) throw UsageError("cavg simulate: --config F is required");
  if (a.out.empty()) throw UsageError("cavg simulate: --out DIR is required");
  if (a.episodes == 0) throw UsageError("--episodes: must be at least 1 (got 0)");
  Config cfg = load_config(a.config, a.sets);
  if (a.episodes > 0) cfg.eval.episodes = a.episodes;
  if (a.spacetime_every >= 0) cfg.eval.spacetime_every = a.spacetime_every;
  check_sumo_inputs(cfg);
  run::RunDir::check_results_place(a.out, "--out");
  if (a.dry_run) {
    run::RunDir::check_writable(a.out, run::DirUse::kResults, "--out");
    std::printf("ok: %s is valid; %s can take the results\n", cfg.source.c_str(), a.out.c_str());
    return 0;
  }
  const run::RunDir dir = run::RunDir::claim(a.out, run::DirUse::kResults, "--out");
  install_stop_handlers();

  auto env = make_env(cfg, a.out);
  run::EpisodePlan plan;
  plan.episodes = cfg.eval.episodes;
  plan.seeds = run::eval_seeds(cfg.seed, plan.episodes);
  plan.cav_control = false;
  plan.step_s = cfg.env.sim_step_s * cfg.env.sims_per_step;
  plan.stop_requested = [] { return stop_requested(); };
  std::unique_ptr<run::SpacetimeWriter> st;
  if (cfg.eval.spacetime_every > 0)
    st = std::make_unique<run::SpacetimeWriter>(RunLayout(dir.path()).spacetime(),
                                                cfg.eval.spacetime_every);
  spdlog::info("simulate: {} episodes of {} steps on {} (IDM)", plan.episodes, cfg.env.horizon,
               cfg.scenario.name);
  std::vector<run::EpisodeMetrics> eps;
  try {
    eps = run::run_episodes(*env, plan, nullptr, st.get());
  } catch (const Stopped& s) {
    throw Stopped(std::string(s.what()) + "; no results written", stop_exit_code());
  }
  RunIdentity id = make_identity(config_hash(cfg));
  const run::Summary s =
      write_eval_outputs(a.out, cfg, "idm", eps, *env, st.get(), {id.run_id, ""});
  dir.write_config(cfg);
  id.summary_hash = file_hash(RunLayout(dir.path()).summary());
  write_identity(a.out, id);
  print_summary("idm", s, a.out);
  return 0;
}

}  // namespace cavg::cli
