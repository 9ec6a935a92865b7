// cavg train / cavg eval: batch training into a run directory, and headless evaluation of a run.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <optional>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/identity.hpp"
#include "cavg/common/run_layout.hpp"
#include "cavg/rl/methods.hpp"
#include "cavg/rl/parallel/parallel.hpp"
#include "cavg/rl/onpolicy/trainer.hpp"
#include "cavg/run/run_dir.hpp"
#include "cavg/scenario/registry.hpp"
#include "cli/args.hpp"
#include "cli/common.hpp"
#include "cli/error_line.hpp"
#include "cli/run_identity.hpp"

namespace cavg::cli {

namespace {

const char* kTrainUsage =
    "usage: cavg train --config F --out DIR [--set key=value ...] [--spacetime-every N]\n"
    "                  [--dry-run]\n"
    "       cavg train --resume DIR [--set key=value ...]\n"
    "Trains method.name (marl_cavg, mappo, ppo, maddpg, ddpg) for train.episodes episodes, then evaluates the\n"
    "final policy deterministically over eval.episodes fresh seeds into DIR/eval/.\n"
    "Writes config.yaml, metrics.csv (one row per update), checkpoints/latest.ckpt (every\n"
    "train.checkpoint_every updates and at the end), sumo.txt, seeds.csv. SIGINT/SIGTERM stop\n"
    "after a checkpoint (exit 130/143); --resume DIR continues exactly where the checkpoint left\n"
    "off (from update 0 if the run never reached one). A resume may change only train.episodes,\n"
    "train.checkpoint_every, eval.* and sumo.*; each resume is recorded in DIR/resume.log.\n"
    "DIR is locked while training runs. --dry-run checks the config and DIR, writes nothing.\n"
    "Data-parallel (PPO family, in builds with MPI): `mpirun -np K cavg train ...`; every rank\n"
    "runs its own SUMO and collects train.episodes_per_update episodes per update (K times the\n"
    "data), gradients are averaged before each optimiser step, rank 0 writes DIR.\n";

const char* kEvalUsage =
    "usage: cavg eval --run DIR --out DIR2 [--config F] [--set key=value ...] [--episodes N]\n"
    "                 [--spacetime-every N]\n"
    "Evaluates the trained policy of run DIR with the mean action over eval.episodes fresh seeds\n"
    "and writes summary.json and spacetime.csv into DIR2. --config F evaluates on another\n"
    "scenario (its method and model keys are taken from the run); --set overrides either, e.g.\n"
    "--set env.target_speed_mps=5.56 or --set eval.automation_on_s=20.\n";

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char buf[32];
  const long t = std::lround(s);
  if (t >= 3600)
    std::snprintf(buf, sizeof(buf), "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else
    std::snprintf(buf, sizeof(buf), "%ldm%02lds", t / 60, t % 60);
  return buf;
}

// Progress of the updates: a bar on a terminal, a log line per update otherwise.
class Progress {
 public:
  Progress() : tty_(isatty(STDERR_FILENO)), start_(std::chrono::steady_clock::now()) {}
  void update(int done, int total, double ret) {
    const double el =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const int since = done - first_;
    const double eta = since > 0 ? el / since * (total - done) : NAN;
    if (tty_) {
      const int width = 30, fill = total > 0 ? width * done / total : 0;
      std::fprintf(stderr, "\r[%s%s] %d/%d updates  ETA %s  return %.2f   ",
                   std::string(fill, '#').c_str(), std::string(width - fill, '.').c_str(), done,
                   total, format_duration(eta).c_str(), ret);
      if (done == total) std::fputc('\n', stderr);
      std::fflush(stderr);
    } else {
      spdlog::info("update {}/{}  return {:.3f}  elapsed {}  ETA {}", done, total, ret,
                   format_duration(el), format_duration(eta));
    }
  }
  void begin_at(int done) { first_ = done; }
  void end() {
    if (tty_) std::fputc('\n', stderr);
  }

 private:
  bool tty_;
  int first_ = 0;
  std::chrono::steady_clock::time_point start_;
};

run::EpisodePlan eval_plan(const Config& cfg) {
  run::EpisodePlan plan;
  plan.episodes = cfg.eval.episodes;
  plan.seeds = run::eval_seeds(cfg.seed, plan.episodes);
  plan.automation_on_s = cfg.eval.automation_on_s;
  plan.cav_control = method_config(cfg).trains;
  plan.step_s = cfg.env.sim_step_s * cfg.env.sims_per_step;
  plan.stop_requested = [] { return stop_requested(); };
  return plan;
}

// Evaluates run `run_dir` (or the IDM baseline) under `cfg` into `out_dir`.
run::Summary evaluate(const std::string& run_dir, const Config& cfg, env::MultiAgentEnv& env,
                      const std::string& out_dir, const run::SummaryIds& ids) {
  const run::EpisodePlan plan = eval_plan(cfg);
  run::PolicyFn policy;
  if (plan.cav_control) policy = rl::training_method(cfg).load(run_dir, cfg, env.dims());
  make_dirs(out_dir);
  std::unique_ptr<run::SpacetimeWriter> st;
  if (cfg.eval.spacetime_every > 0)
    st = std::make_unique<run::SpacetimeWriter>(RunLayout(out_dir).spacetime(),
                                                cfg.eval.spacetime_every);
  const auto eps = run::run_episodes(env, plan, policy, st.get());
  return write_eval_outputs(out_dir, cfg, cfg.method.name, eps, env, st.get(), ids);
}

}  // namespace

namespace {

// Rank 0 after training: sumo.txt, then the final evaluation into <out>/eval (unless stopped).
// Returns the exit code.
int finish_training(const std::string& out, const Config& cfg, env::MultiAgentEnv& env,
                    const rl::TrainResult& r, Progress& progress, RunIdentity& ident) {
  write_sumo_record(out, env);
  if (r.stopped) {
    progress.end();
    std::printf("stopped after update %d/%d; checkpoint %s\nresume with: cavg train --resume %s\n",
                r.updates, r.total_updates, r.checkpoint.c_str(), out.c_str());
    return stop_exit_code();
  }
  const std::string eval_dir = RunLayout(out).eval().dir();
  run::Summary s;
  try {
    // The final evaluation's directory is claimed like any other results directory, so that a
    // `cavg eval --out RUN/eval` at the same time is refused rather than mixed in.
    const run::RunDir eval_claim = run::RunDir::claim(eval_dir, run::DirUse::kResults, "--out");
    s = evaluate(out, cfg, env, eval_dir, {ident.run_id, ident.run_id});
    // The run records the summary it wrote, so that one replaced by hand is seen.
    ident.summary_hash = file_hash(RunLayout(eval_dir).summary());
    write_identity(out, ident);
  } catch (const Stopped&) {
    // The training is complete and checkpointed; only the final evaluation is missing, and a
    // resume of the finished run runs it.
    progress.end();
    std::printf("stopped during the final evaluation after %d/%d updates; checkpoint %s\n"
                "resume with: cavg train --resume %s\n",
                r.updates, r.total_updates, r.checkpoint.c_str(), out.c_str());
    return stop_exit_code();
  }
  std::printf("trained %d updates (%d episodes, %lld env steps); metrics: %s\n", r.updates,
              r.episodes, static_cast<long long>(r.env_steps),
              RunLayout(out).metrics().c_str());
  print_summary("eval", s, eval_dir);
  return 0;
}

// --dry-run: the directory's rule and that it can be written; where training would start.
int dry_run(const Config& cfg, const std::string& out, run::DirUse use, const std::string& flag) {
  const run::TrainStart start = run::RunDir::check_writable(out, use, flag);
  std::printf("ok: %s is valid; %s\n", cfg.source.c_str(),
              start == run::TrainStart::kFromCheckpoint
                  ? ("training would resume from " + rl::checkpoint_path(out)).c_str()
                  : ("training would start at update 0 in " + out).c_str());
  return 0;
}

// Rank 0 before the first update: a fresh run's resolved config and identity (written first, so
// that a stopped run can resume), or the record of a resume from update 0.
void begin_run(const run::RunDir& dir, run::TrainStart start, const Config& cfg,
               const RunIdentity& ident, const std::function<void(const std::string&)>& record,
               int ranks) {
  const std::string& out = dir.path();
  spdlog::info("train: {} on {}, {} episodes{}, run directory {}", cfg.method.name,
               cfg.scenario.name, cfg.train.episodes,
               ranks > 1 ? " per rank x " + std::to_string(ranks) + " ranks" : "", out);
  if (start == run::TrainStart::kFresh) {
    if (dir.state() == run::DirState::kTrainNoCheckpoint)
      spdlog::info("train: {} holds a run that never reached a checkpoint; starting it afresh",
                   out);
    dir.write_config(cfg);
    write_identity(out, ident);
  } else if (start == run::TrainStart::kFromUpdateZero) {
    spdlog::info("train: {} has no checkpoint yet; resuming from update 0", out);
    record("update 0 (no checkpoint yet)");
  }
}

// The run directory of `cavg train` (--out DIR, or --resume DIR), the flag that named it and
// its use; UsageError for a missing or contradictory flag.
struct TrainTarget {
  bool resume = false;
  std::string out, flag;
  run::DirUse use = run::DirUse::kTrain;
};

TrainTarget train_target(const Args& a) {
  TrainTarget t;
  t.resume = !a.resume.empty();
  if (t.resume && (!a.config.empty() || !a.out.empty()))
    throw UsageError("cavg train: --resume DIR takes neither --config nor --out");
  if (!t.resume && a.config.empty()) throw UsageError("cavg train: --config F is required");
  if (!t.resume && a.out.empty()) throw UsageError("cavg train: --out DIR is required");
  t.out = t.resume ? a.resume : a.out;
  t.flag = t.resume ? "--resume" : "--out";
  t.use = t.resume ? run::DirUse::kResume : run::DirUse::kTrain;
  return t;
}

// Rank 0's progress callback: the bar starts at the first update this session runs.
std::function<void(int, int, double)> progress_callback(Progress& progress) {
  return [&progress, first = true](int done, int total, double ret) mutable {
    if (first) progress.begin_at(done - 1);
    first = false;
    progress.update(done, total, ret);
  };
}

// The options of every rank's training: where, from where, how it stops, the identity its
// checkpoints carry.
rl::TrainOptions train_options(const std::string& out, run::TrainStart start,
                               const RunIdentity& ident) {
  rl::TrainOptions opt;
  opt.out_dir = out;
  opt.resume = start == run::TrainStart::kFromCheckpoint;
  opt.stop_requested = [] { return stop_requested(); };
  opt.run_id = ident.run_id;
  opt.config_hash = ident.config_hash;
  return opt;
}

// Rank 0 claims the run directory into `dir` (and holds its lock for the whole run); every rank
// learns from it where training starts. An error on rank 0 aborts the group.
run::TrainStart claim_run_dir(const TrainTarget& t, rl::ParallelSession& group,
                              std::optional<run::RunDir>& dir) {
  const bool rank0 = group.rank() == 0;
  if (rank0) dir.emplace(run::RunDir::claim(t.out, t.use, t.flag));
  const std::string start_text = group.reducer().all_gather(
      rank0 ? std::to_string(static_cast<int>(dir->train_start())) : std::string())[0];
  return static_cast<run::TrainStart>(std::stoi(start_text));
}

int train_in_group(int argc, char** argv, rl::ParallelSession& group) {
  const int rank = group.rank();
  const bool rank0 = rank == 0;
  const Args a = parse_args(argc, argv, "train",
                            {"config", "out", "set", "resume", "spacetime-every", "dry-run"});
  if (print_help_if_asked(a, kTrainUsage)) return 0;
  const TrainTarget t = train_target(a);
  const bool resume = t.resume;
  const std::string& out = t.out;
  std::optional<RunIdentity> id;
  if (resume) {
    run::RunDir::check(out, t.use, t.flag);  // the run's config.yaml is read next
    id = verify_run(out, true);          // config.yaml unedited, the checkpoint the run's own
  }
  const std::string cfg_path = resume ? RunLayout(out).config() : a.config;
  Config cfg = resume ? load_run_config(cfg_path, a.sets) : load_config(cfg_path, a.sets);
  if (a.spacetime_every >= 0) cfg.eval.spacetime_every = a.spacetime_every;
  rl::training_method(cfg);  // ConfigError for idm
  validate_for_training(cfg);
  scenario::check_scenario_inputs(cfg, true);
  // A resume changes only the keys that leave the training done so far as it was.
  const Config stored = resume ? load_run_config(cfg_path) : cfg;
  if (resume) run::RunDir::check_resume_changes(stored, cfg);
  check_sumo_inputs(cfg);
  use_nn_backend(cfg);
  if (a.dry_run) return dry_run(cfg, out, t.use, t.flag);

  std::optional<run::RunDir> dir;
  const run::TrainStart start = claim_run_dir(t, group, dir);

  auto env = make_env(cfg, out, rank);
  install_stop_handlers();
  Progress progress;
  // The identity every checkpoint of this session carries; a fresh run's is new, a resume's the
  // run's own (a legacy run is adopted, a --set change adds the new config's hash).
  bool id_changed = false;
  RunIdentity ident =
      resume ? resume_identity(out, id, cfg, id_changed) : make_identity(config_hash(cfg));
  rl::TrainOptions opt = train_options(out, start, ident);
  // A resume's record, once its inputs are validated: run.json, then resume.log and config.yaml.
  const std::function<void(const std::string&)> record = [&](const std::string& from) {
    if (id_changed) write_identity(out, ident);
    dir->record_resume(
        stored, cfg,
        from + (id ? "" : " (run id " + ident.run_id + " given to a run that predates run ids)"));
  };
  if (rank0 && opt.resume)
    opt.on_resume = [&](int update) {
      record("update " + std::to_string(update) + " of checkpoints/latest.ckpt");
    };
  if (group.size() > 1) opt.reducer = &group.reducer();
  if (rank0) opt.progress = progress_callback(progress);
  if (rank0) begin_run(*dir, start, cfg, ident, record, group.size());
  const rl::TrainResult r = rl::train_method(cfg, *env, opt);
  if (!rank0) return r.stopped ? stop_exit_code() : 0;  // rank 0 writes the results, evaluates
  return finish_training(out, cfg, *env, r, progress, ident);
}

}  // namespace

int cmd_train(int argc, char** argv) {
  rl::ParallelSession group;  // MPI only when started by an MPI launcher
  if (group.size() == 1) return train_in_group(argc, argv, group);
  // With several ranks an error on one of them would leave the others waiting in a collective:
  // report it and end the whole group with the error's exit code.
  int code = 1;
  try {
    return train_in_group(argc, argv, group);
  } catch (const Error& e) {
    std::fprintf(stderr, "cavg train (rank %d): error: %s\n", group.rank(),
                 error_text(e.what(), "train").c_str());
    code = e.exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cavg train (rank %d): error: %s\n", group.rank(),
                 error_text(e.what(), "train").c_str());
  }
  std::fflush(stderr);
  group.abort_group(code);
  return code;
}

int cmd_eval(int argc, char** argv) {
  const Args a = parse_args(argc, argv, "eval",
                            {"run", "out", "config", "set", "episodes", "spacetime-every"});
  if (print_help_if_asked(a, kEvalUsage)) return 0;
  if (a.run.empty()) throw UsageError("cavg eval: --run DIR is required");
  if (a.out.empty()) throw UsageError("cavg eval: --out DIR2 is required");
  if (a.episodes == 0) throw UsageError("--episodes: must be at least 1 (got 0)");
  if (!path_exists(RunLayout(a.run).config()))
    throw InputError(a.run + ": not a run directory (no config.yaml)");
  // config.yaml unedited and the checkpoint the run's own, before either is read.
  const std::optional<RunIdentity> run_id = verify_run(a.run, true);
  if (!run_id)
    spdlog::warn(
        "eval: {} has no {} (a run written before run ids): its config.yaml and "
        "checkpoint are not checked against an identity",
        a.run, kIdentityFile);
  Config cfg = run::eval_config(a.run, a.config, a.sets);  // the policy is the run's
  if (a.episodes > 0) cfg.eval.episodes = a.episodes;
  if (a.spacetime_every >= 0) cfg.eval.spacetime_every = a.spacetime_every;
  if (method_config(cfg).trains && !path_exists(rl::checkpoint_path(a.run)))
    throw InputError(rl::checkpoint_path(a.run) + ": missing; is " + a.run + " a trained run?");
  check_sumo_inputs(cfg);
  use_nn_backend(cfg);
  run::RunDir::check_results_place(a.out, "--out", a.run);
  // --out R itself (a training run) is refused: its config.yaml and sumo.txt are the run's.
  const run::RunDir dir = run::RunDir::claim(a.out, run::DirUse::kResults, "--out");
  RunIdentity out_id = make_identity(config_hash(cfg));
  install_stop_handlers();
  auto env = make_env(cfg, a.out);
  run::Summary s;
  try {
    s = evaluate(a.run, cfg, *env, a.out, {out_id.run_id, run_id ? run_id->run_id : ""});
  } catch (const Stopped& st) {
    throw Stopped(std::string(st.what()) + "; no results written", stop_exit_code());
  }
  dir.write_config(cfg);
  out_id.summary_hash = file_hash(RunLayout(a.out).summary());
  write_identity(a.out, out_id);
  print_summary("eval", s, a.out);
  return 0;
}

}  // namespace cavg::cli
