// cavg bench: the performance figures, each comparison measured within one run.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/json.hpp"
#include "cavg/common/process.hpp"
#include "cavg/common/spread.hpp"
#include "cavg/env/bench.hpp"
#include "cavg/env/sumo_env.hpp"
#include "cavg/nn/backend.hpp"
#include "cavg/nn/bench.hpp"
#include "cavg/rl/bench.hpp"
#include "cavg/rl/parallel/parallel.hpp"
#include "cavg/suite/suite_bench.hpp"
#include "cavg/suite/sweep.hpp"
#include "cli/args.hpp"
#include "cli/bench_figures.hpp"

namespace cavg::cli {

namespace {
const char* kBenchUsage =
    "usage: cavg bench [--json] [--only env|nn|train|threads|offpolicy|train-mpi] [--reps N]\n"
    "                  [--out DIR]\n"
    "                  [--backend eigen|xsmm]\n"
    "       cavg bench --scenario CONFIG [--reps N] [--json] [--out DIR]\n"
    "       cavg bench --suite FILE [--jobs N] [--out DIR] [--backend eigen|xsmm]\n"
    "Every figure is the median, with min-max, of N repetitions (default 5; env: 7 interleaved\n"
    "env and bare-SUMO blocks); ratios are taken within each repetition. Every run first\n"
    "measures the core's fp32 FMA peak (a register-resident FMA loop of the widest vector ISA\n"
    "the CPU has) and gives the GFLOP/s figures as fractions of it too. --backend sets the\n"
    "networks' GEMM backend (nn.backend; default xsmm where built, else eigen; with --suite:\n"
    "of every probe run).\n"
    "  env    ring-v2 env step (22 vehicles, 17 CAVs, observations, adjacency, human IDM) vs a\n"
    "         bare libsumo step of the same network under SUMO's own IDM, their ratio, steps/s\n"
    "  nn     forward+backward of the CAVG actor-critic at minibatch 4096: samples/s, GFLOP/s,\n"
    "         beside a plain Eigen float GEMM measured in the same run\n"
    "  train  MARL-CAVG training throughput on ring-v2 and on merge-v2 (2 updates of one\n"
    "         episode each) in env steps/s including updates, with the time per env step split\n"
    "         into simulation (inside libsumo: step, getters, setters), env (the env's own code:\n"
    "         observations, adjacency, reward, human IDM), inference, update, reset (episode\n"
    "         start and warm-up) and other (rollout bookkeeping), naming the largest; in builds\n"
    "         with MPI also the ring-v2 figure with 2 ranks (a child `mpirun -np 2 cavg bench\n"
    "         --only train-mpi`) and the speed-up of 2 ranks over 1\n"
      "  threads  the same training runs alternately on 1 and 2 update threads in this process\n"
    "         (--reps pairs, default 3): per pair, 2 over 1 for env steps/s and for the update's\n"
    "         and the acting pass's time per env step (CAVG_THREADS, docs/performance.md)\n"
    "  offpolicy  MADDPG's and DDPG's training throughput on ring-v2 with one gradient step\n"
    "         per env step, and their cost per env step as a multiple of MARL-CAVG's (train)\n"
    "  train-mpi  the training figure of this process group; run it under mpirun (rank 0\n"
    "         prints the group's env steps/s, every rank collecting its own episodes)\n"
    "  --suite FILE  the projected wall time of the whole suite run by `cavg sweep --jobs N`:\n"
    "         one probe per (scenario, method) trains 3 episodes and evaluates 1 (idm: simulates\n"
    "         1), N probes at a time; each run of the suite is projected from its probe with its\n"
    "         own episodes, and the runs are scheduled on N workers in suite order\n"
    "  --scenario CONFIG  the env step on that config's open network (a user's own, the merge)\n"
    "         against bare SUMO stepping the same files, 7 interleaved blocks of 1000 steps\n"
    "Generated networks and probe runs go to --out DIR (default: a temporary directory).\n";

}  // namespace

Config merge_train_bench_config() {
  return parse_config(
      "scenario: {name: merge, merge: {inflow_vph: 2000, ramp_inflow_vph: 100}}\n"
      "traffic: {penetration: 0.25, max_agents: 24}\nmethod: {name: marl_cavg}\n"
      "env: {horizon: 600, warmup_steps: 1200, action_min_mps2: -1.5, action_max_mps2: 1.5}\n"
      "train: {episodes_per_update: 1}\n",
      "bench:merge-v2");
}

namespace {

// Runs the training benchmark of one scenario `reps` times, prints its line (unless json) and
// returns its JSON object (medians of the per-env-step breakdown in microseconds, and the spread
// of the throughput). `r` gets the repetition of median throughput.
// The index of the median of `v` (the upper one of an even count).
std::size_t median_index(const std::vector<double>& v) {
  std::vector<std::size_t> order(v.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
  return order[order.size() / 2];
}

// The update's matrix products on their own (TrainBenchResult::update_product_s): their share of
// the update, their rate, and the time of the layers' other passes; printed unless json.
void add_product_figures(JsonObject& out, const rl::TrainBenchResult& r, double peak, bool json) {
  const double prod_peak = peak > 0 ? r.product_gflops / peak : 0.0;
  const double per = r.env_steps > 0 ? 1e6 / r.env_steps : 0;
  if (!json)
    std::printf(
        "  the update's matrix products (the median run): %.3f of its time, at %.1f GFLOP/s, %.3f "
        "of the FMA peak; the layers' other passes: %.1f us per env step\n",
        r.update_product_share, r.product_gflops, prod_peak,
        r.update_cpu_s * (1.0 - r.update_product_share) * per);
  out.set("update_product_share", r.update_product_share)
      .set("product_gflops", r.product_gflops)
      .set("product_peak_fraction", prod_peak);
}

JsonObject bench_train_scenario(const Config& cfg, const std::string& name, const std::string& work,
                                bool json, int reps, double peak, rl::TrainBenchResult& r) {
  std::vector<rl::TrainBenchResult> all;
  std::vector<double> per_s, update_us, ratio, plain;
  const scenario::CompiledScenario scenario(cfg, work);  // netconvert once for every repetition
  for (int k = 0; k < reps; ++k) {
    all.push_back(train_bench_run(cfg, scenario));
    per_s.push_back(all.back().env_steps_per_s);
    update_us.push_back(all.back().env_steps > 0 ? 1e6 * all.back().update_s / all.back().env_steps
                                                 : 0.0);
    ratio.push_back(all.back().update_gemm_ratio);
    plain.push_back(all.back().gemm_gflops);
  }
  const Spread thr = spread_of(per_s), upd = spread_of(update_us), gemm_ratio = spread_of(ratio),
               gemm_rate = spread_of(plain);
  r = all[median_index(per_s)];
  const double per = r.env_steps > 0 ? 1e6 / r.env_steps : 0;
  const double other_s = std::max(0.0, r.total_s - r.sim_s - r.inference_s - r.update_s);
  const char* largest = rl::largest_cost(r);
  const double upd_peak = peak > 0 ? r.update_gflops / peak : 0.0;
  if (!json)
    std::printf(
        "training (marl_cavg, %s): %s env steps/s incl. updates (median, min-max of %d); update "
        "%s us per env step; update GEMM rate %.1f GFLOP/s, %.3f of the FMA peak and %s of a plain "
        "Eigen GEMM's (%s GFLOP/s, %.3f of the peak; all per CPU second); in the median run, per "
        "env step: simulation %.1f us, env %.1f us, inference %.1f us, update %.1f us, reset "
        "%.1f us, other %.1f us; largest: %s\n",
        name.c_str(), format_spread(thr, "%.0f").c_str(), reps, format_spread(upd, "%.1f").c_str(),
        r.update_gflops, upd_peak, format_spread(gemm_ratio, "%.3f").c_str(),
        format_spread(gemm_rate, "%.1f").c_str(), peak > 0 ? gemm_rate.median / peak : 0.0,
        r.sumo_s * per, r.env_s * per, r.inference_s * per, r.update_s * per, r.reset_s * per,
        other_s * per, largest);
  JsonObject out = JsonObject()
      .set("scenario", name)
      .set("updates", r.updates)
      .set("reps", static_cast<long long>(reps))
      .set("env_steps", static_cast<long long>(r.env_steps))
      .set("env_steps_per_s", thr.median)
      .set("env_steps_per_s_spread", spread_json(thr))
      .set("update_us_per_step_spread", spread_json(upd))
      .set("sim_us_per_step", r.sim_s * per)
      .set("inference_us_per_step", r.inference_s * per)
      .set("update_us_per_step", r.update_s * per)
      .set("simulation_us_per_step", r.sumo_s * per)
      .set("env_us_per_step", r.env_s * per)
      .set("reset_us_per_step", r.reset_s * per)
      .set("other_us_per_step", other_s * per)
      .set("largest", largest)
      .set("update_gflops", r.update_gflops)
      .set("update_peak_fraction", upd_peak)
      .set("gemm_peak_fraction", peak > 0 ? gemm_rate.median / peak : 0.0)
      .set("update_gemm_ratio", gemm_ratio.median)
      .set("update_gemm_ratio_spread", spread_json(gemm_ratio));
  add_product_figures(out, r, peak, json);
  return out;
}

// --only train-mpi: the training benchmark on every rank of this process group.
int bench_train_group(const Args& a) {
  rl::ParallelSession group;
  const std::string base =
      a.out.empty()
          ? (std::filesystem::temp_directory_path() / ("cavg_bench_" + std::to_string(getpid())))
                .string()
          : a.out;
  const std::string work = path_join(base, "train_rank" + std::to_string(group.rank()));
  make_dirs(work);
  const Config cfg = ring_v2_bench_config("marl_cavg");
  rl::TrainBenchResult r;
  {
    env::SumoMultiAgentEnv e(cfg, work);
    rl::TrainBenchSettings ts;
    ts.updates = 2;
    ts.reducer = &group.reducer();
    r = rl::bench_training(cfg, e, ts);
  }
  if (a.out.empty()) std::filesystem::remove_all(base);
  if (group.rank() != 0) return 0;
  if (a.json) {
    std::puts(JsonObject()
                  .set("train_mpi", JsonObject()
                                        .set("ranks", static_cast<long long>(r.ranks))
                                        .set("env_steps", static_cast<long long>(r.env_steps))
                                        .set("env_steps_per_s", r.env_steps_per_s)
                                        .set("collective_s", r.collective_s)
                                        .set("update_s", r.update_s))
                  .dump()
                  .c_str());
  } else {
    std::printf(
        "training (marl_cavg, ring-v2) with %d ranks: %.0f env steps/s incl. updates; per rank: "
        "update %.2f s, of which collectives %.2f s\n",
        r.ranks, r.env_steps_per_s, r.update_s, r.collective_s);
  }
  return 0;
}

// Runs `mpirun -np 2 <this binary> bench --only train-mpi --json` and returns its env steps/s;
// on failure returns a negative value and the reason in `why`.
double two_rank_train_figure(const std::string& work, std::string& why) {
  std::string launcher = find_executable("mpirun");
  if (launcher.empty()) launcher = find_executable("mpiexec");
  if (launcher.empty()) {
    why = "no mpirun/mpiexec on PATH";
    return -1;
  }
  std::vector<std::string> args = {"-np", "2"};
  for (const std::string& f : rl::mpi_oversubscribe_flags()) args.push_back(f);
  for (const std::string& x :
       {own_executable(), std::string("bench"), std::string("--only"), std::string("train-mpi"),
        std::string("--json"), std::string("--out"), work, std::string("--backend"),
        std::string(nn::backend_name(nn::gemm_backend()))})
    args.push_back(x);
  const CapturedRun run = run_captured(launcher, args);
  const std::string& text = run.output;
  const int status = run.ok ? 0 : 1;
  // The child's JSON: {"train_mpi": {flat object}} (possibly pretty-printed).
  const std::string::size_type key = text.rfind("\"train_mpi\"");
  const std::string::size_type at = key == std::string::npos ? key : text.find('{', key);
  const std::string::size_type end = at == std::string::npos ? at : text.find('}', at);
  if (status != 0 || end == std::string::npos) {
    const std::string first_line = text.substr(0, text.find('\n'));
    why = launcher + " failed" + (first_line.empty() ? "" : ": " + first_line);
    return -1;
  }
  std::map<std::string, double> num;
  std::map<std::string, std::string> str;
  read_json_scalars(text.substr(at, end + 1 - at), "train-mpi", num, str);
  if (num["ranks"] != 2 || !(num["env_steps_per_s"] > 0)) {
    why = "unexpected output of the 2-rank run";
    return -1;
  }
  return num["env_steps_per_s"];
}

// --suite FILE [--jobs N]: probes every (scenario, method) of the suite and prints the projected
// wall time of the whole sweep.
int bench_suite_command(const Args& a, const std::string& work) {
  const suite::Suite suite = suite::load_suite(a.suite);
  std::vector<suite::RunSpec> runs = suite::expand_suite(suite, /*validate=*/true);
  if (!a.backend.empty())
    for (suite::RunSpec& r : runs) r.sets.push_back("nn.backend=" + a.backend);
  suite::SuiteBenchOptions opt;
  opt.jobs = a.jobs > 0 ? a.jobs : 1;
  opt.work_dir = path_join(work, "suite");
  if (!a.json)
    opt.log = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  const suite::SuiteBenchResult r = suite::bench_suite(suite, runs, opt);
  JsonObject probes;  // keyed "scenario/method"
  if (!a.json)
    std::printf("%-14s %-10s %5s %10s %12s %10s %12s\n", "scenario", "method", "runs", "setup s",
                "s/episode", "eval s", "s/run");
  for (const auto& p : r.probes) {
    probes.set(p.scenario + "/" + p.method, JsonObject()
                                                .set("scenario", p.scenario)
                                                .set("method", p.method)
                                                .set("runs", static_cast<long long>(p.runs))
                                                .set("train_first_s", p.train_first_s)
                                                .set("train_episode_s", p.train_episode_s)
                                                .set("probe_total_s", p.probe_total_s)
                                                .set("eval_episode_s", p.eval_episode_s)
                                                .set("projected_run_s", p.projected_run_s));
    if (!a.json)
      std::printf("%-14s %-10s %5d %10.2f %12.3f %10.2f %12.1f\n", p.scenario.c_str(),
                  p.method.c_str(), p.runs, p.train_first_s, p.train_episode_s, p.eval_episode_s,
                  p.projected_run_s);
  }
  if (a.json) {
    std::puts(JsonObject()
                  .set("suite", suite.name)
                  .set("runs", static_cast<long long>(runs.size()))
                  .set("jobs", static_cast<long long>(r.jobs))
                  .set("cpu_s", r.cpu_s)
                  .set("projected_wall_s", r.wall_s)
                  .set("probe_wall_s", r.probe_wall_s)
                  .set("probes", probes)
                  .dump()
                  .c_str());
  } else {
    std::printf(
        "suite %s: %d runs; projected wall time with %d jobs: %.0f s (%.2f h); sum of run times "
        "%.0f s (%.2f h); probing took %.0f s\n",
        suite.name.c_str(), static_cast<int>(runs.size()), r.jobs, r.wall_s, r.wall_s / 3600,
        r.cpu_s, r.cpu_s / 3600, r.probe_wall_s);
  }
  return 0;
}

// The flags' combinations cmd_bench() refuses (UsageError).
void check_bench_args(const Args& a) {
  if (!a.only.empty() && a.only != "env" && a.only != "nn" && a.only != "train" &&
      a.only != "threads" && a.only != "offpolicy" && a.only != "train-mpi")
    throw UsageError(
        "cavg bench: --only takes env, nn, train, threads, offpolicy or train-mpi, not '" +
        a.only + "'");
  if (!a.suite.empty() && !a.only.empty())
    throw UsageError("cavg bench: --suite and --only exclude each other");
  if (!a.scenario.empty() && (!a.only.empty() || !a.suite.empty()))
    throw UsageError("cavg bench: --scenario excludes --only and --suite");
  if (a.suite.empty() && a.jobs > 0) throw UsageError("cavg bench: --jobs needs --suite");
  if (a.reps == 0) throw UsageError("cavg bench: --reps must be at least 1");
}

// The env figure: the env step against a bare SUMO step (prints its line unless --json).
JsonObject bench_env_figure(const Args& a, const std::string& work) {
  const int env_reps = a.reps > 0 ? a.reps : 7;
  const env::EnvBenchResult r =
      env::run_env_bench(path_join(work, "env"), 3000, 300, "netconvert", env_reps);
  if (!a.json)
    std::printf(
        "env step (ring-v2, 22 veh, 17 CAVs; median, min-max of %d interleaved blocks of %d "
        "steps): %s us   bare SUMO step: %s us   ratio %s   %s env steps/s   (targets: ratio "
        "<= 1.25, >= 10000 steps/s)\n",
        r.reps, r.steps, format_spread(r.env_us).c_str(), format_spread(r.sumo_us).c_str(),
        format_spread(r.ratios, "%.3f").c_str(), format_spread(r.steps_per_s, "%.0f").c_str());
  return env_bench_fields(JsonObject(), r)
      .set("env_steps_per_s_spread", spread_json(r.steps_per_s))
      .set("sumo_version", r.sumo_version);
}

// The training figures into `j` (each printed unless --json): ring-v2 ("train"), with MPI built
// (not under mpirun) the same with 2 ranks ("train_mpi"), and merge-v2 ("train_merge").
void bench_train_figures(const Args& a, const std::string& work, int reps, double peak,
                         JsonObject& j) {
  rl::TrainBenchResult r, merge;
  j.set("train", bench_train_scenario(ring_v2_bench_config("marl_cavg"), "ring-v2",
                                      path_join(work, "train"), a.json, reps, peak, r));
  if (rl::mpi_built() && !rl::launched_by_mpi()) {
    // The 2-rank figure, measured right after the 1-rank one (same config and updates; each
    // rank collects its own episode per update, so 2 ranks take twice the env steps).
    std::string why;
    const double two = two_rank_train_figure(path_join(work, "train_mpi"), why);
    if (two > 0) {
      const double speedup = r.env_steps_per_s > 0 ? two / r.env_steps_per_s : 0.0;
      j.set("train_mpi", JsonObject()
                             .set("ranks", 2LL)
                             .set("env_steps_per_s", two)
                             .set("env_steps_per_s_1rank", r.env_steps_per_s)
                             .set("speedup", speedup));
      if (!a.json)
        std::printf(
            "training with 2 MPI ranks: %.0f env steps/s incl. updates   speed-up over the "
            "median 1-rank run %.2fx (target >= 1.7 on 2 cores)\n",
            two, speedup);
    } else if (!a.json) {
      std::printf("training with 2 MPI ranks: not measured (%s)\n", why.c_str());
    }
  }
  j.set("train_merge", bench_train_scenario(merge_train_bench_config(), "merge-v2",
                                            path_join(work, "train_merge"), a.json, reps, peak,
                                            merge));
}

}  // namespace

int cmd_bench(int argc, char** argv) {
  const Args a = parse_args(argc, argv, "bench",
                            {"json", "only", "out", "reps", "suite", "jobs", "backend", "scenario"});
  if (print_help_if_asked(a, kBenchUsage)) return 0;
  check_bench_args(a);
  use_bench_backend(a.backend);
  if (a.only == "train-mpi") return bench_train_group(a);
  const std::string work =
      a.out.empty()
          ? (std::filesystem::temp_directory_path() / ("cavg_bench_" + std::to_string(getpid())))
                .string()
          : a.out;
  make_dirs(work);
  if (!a.suite.empty() || !a.scenario.empty()) {
    const int rc = a.suite.empty() ? bench_scenario_command(a, work) : bench_suite_command(a, work);
    if (a.out.empty()) std::filesystem::remove_all(work);
    return rc;
  }
  const bool all = a.only.empty();
  const int reps = a.reps > 0 ? a.reps : 5;
  JsonObject j;
  double peak = 0.0;
  j.set("peak", bench_peak_figure(a.json, peak));
  if (all || a.only == "env") j.set("env", bench_env_figure(a, work));
  if (all || a.only == "nn") j.set("nn", bench_nn_figure(a.json, reps, peak));
  if (all || a.only == "train") bench_train_figures(a, work, reps, peak, j);
  if (a.only == "threads")
    j.set("threads", bench_threads_figure(path_join(work, "threads"), a.json,
                                          a.reps > 0 ? a.reps : 3));
  if (all || a.only == "offpolicy")
    j.set("offpolicy", bench_offpolicy_figure(path_join(work, "offpolicy"), a.json, reps));
  if (a.json) std::fputs(j.dump().c_str(), stdout);
  if (a.out.empty()) std::filesystem::remove_all(work);
  return 0;
}

}  // namespace cavg::cli
