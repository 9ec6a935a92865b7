// cavg bench: the performance figures, each comparison measured within one run.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/json.hpp"
#include "cavg/env/bench.hpp"
#include "cavg/env/sumo_env.hpp"
#include "cavg/nn/bench.hpp"
#include "cavg/rl/bench.hpp"
#include "cavg/rl/parallel.hpp"
#include "cli/args.hpp"

namespace cavg::cli {

namespace {
const char* kBenchUsage =
    "usage: cavg bench [--json] [--only env|nn|train|train-mpi] [--out DIR]\n"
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
    "  train-mpi  the training figure of this process group; run it under mpirun (rank 0\n"
    "         prints the group's env steps/s, every rank collecting its own episodes)\n"
    "Generated networks go to --out DIR (default: a temporary directory).\n";

// The training benchmark's config: MARL-CAVG on ring-v2, one 1000-step episode per update.
Config train_bench_config() {
  return parse_config(
      "scenario: {name: ring}\ntraffic: {penetration: 0.77}\nmethod: {name: marl_cavg}\n"
      "env: {horizon: 1000, warmup_steps: 100}\ntrain: {episodes_per_update: 1}\n",
      "bench:ring-v2");
}

// The merge training benchmark's config: MARL-CAVG on merge-v2 (experiments/merge-v2.yaml:
// highway 2000 veh/h, 25 % CAVs, 24 agent slots), its 1200-step warm-up and 600-step horizon, one
// episode per update.
Config merge_train_bench_config() {
  return parse_config(
      "scenario: {name: merge, merge: {inflow_vph: 2000, ramp_inflow_vph: 100}}\n"
      "traffic: {penetration: 0.25, max_agents: 24}\nmethod: {name: marl_cavg}\n"
      "env: {horizon: 600, warmup_steps: 1200, action_min_mps2: -1.5, action_max_mps2: 1.5}\n"
      "train: {episodes_per_update: 1}\n",
      "bench:merge-v2");
}

// Runs the training benchmark of one scenario, prints its line (unless json) and returns its
// JSON object (the per-env-step breakdown in microseconds).
JsonObject bench_train_scenario(const Config& cfg, const std::string& name,
                                const std::string& work, bool json, rl::TrainBenchResult& r) {
  {  // the env (and its SUMO) closes before anything else starts a simulation
    env::SumoMultiAgentEnv e(cfg, work);
    rl::TrainBenchSettings ts;
    ts.updates = 2;
    r = rl::bench_training(cfg, e, ts);
  }
  const double per = r.env_steps > 0 ? 1e6 / r.env_steps : 0;
  const double other_s =
      std::max(0.0, r.total_s - r.sim_s - r.inference_s - r.update_s);
  const char* largest = rl::largest_cost(r);
  if (!json)
    std::printf(
        "training (marl_cavg, %s): %.0f env steps/s incl. updates; per env step: simulation "
        "%.1f us, env %.1f us, inference %.1f us, update %.1f us, reset %.1f us, other %.1f us; "
        "largest: %s; update GEMM %.1f GFLOP/s = %.3f of a plain GEMM (%.1f GFLOP/s; both per CPU "
        "second)\n",
        name.c_str(), r.env_steps_per_s, r.sumo_s * per, r.env_s * per, r.inference_s * per,
        r.update_s * per, r.reset_s * per, other_s * per, largest, r.update_gflops,
        r.update_gemm_ratio, r.gemm_gflops);
  return JsonObject()
      .set("scenario", name)
      .set("updates", r.updates)
      .set("env_steps", static_cast<long long>(r.env_steps))
      .set("env_steps_per_s", r.env_steps_per_s)
      .set("sim_us_per_step", r.sim_s * per)
      .set("inference_us_per_step", r.inference_s * per)
      .set("update_us_per_step", r.update_s * per)
      .set("simulation_us_per_step", r.sumo_s * per)
      .set("env_us_per_step", r.env_s * per)
      .set("reset_us_per_step", r.reset_s * per)
      .set("other_us_per_step", other_s * per)
      .set("largest", largest)
      .set("update_gflops", r.update_gflops)
      .set("update_gemm_ratio", r.update_gemm_ratio);
}

// --only train-mpi: the training benchmark on every rank of this process group.
int bench_train_group(const Args& a) {
  rl::ParallelSession group;
  const std::string base = a.out.empty() ? (std::filesystem::temp_directory_path() /
                                            ("cavg_bench_" + std::to_string(getpid())))
                                               .string()
                                         : a.out;
  const std::string work = path_join(base, "train_rank" + std::to_string(group.rank()));
  make_dirs(work);
  const Config cfg = train_bench_config();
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
  std::error_code ec;
  const std::string self = std::filesystem::read_symlink("/proc/self/exe", ec).string();
  if (ec) {
    why = "cannot locate the cavg binary";
    return -1;
  }
  std::string cmd = "'" + launcher + "' -np 2";
  for (const std::string& f : rl::mpi_oversubscribe_flags()) cmd += " " + f;
  cmd += " '" + self + "' bench --only train-mpi --json --out '" + work + "' 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) {
    why = "cannot start " + launcher;
    return -1;
  }
  std::string text;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof(buf), pipe)) > 0;) text.append(buf, n);
  const int status = pclose(pipe);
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

}  // namespace

int cmd_bench(int argc, char** argv) {
  const Args a = parse_args(argc, argv, "bench", {"json", "only", "out"});
  if (print_help_if_asked(a, kBenchUsage)) return 0;
  if (!a.only.empty() && a.only != "env" && a.only != "nn" && a.only != "train" &&
      a.only != "train-mpi")
    throw UsageError("cavg bench: --only takes env, nn, train or train-mpi, not '" + a.only + "'");
  if (a.only == "train-mpi") return bench_train_group(a);
  const bool all = a.only.empty();
  const std::string work =
      a.out.empty() ? (std::filesystem::temp_directory_path() /
                       ("cavg_bench_" + std::to_string(getpid())))
                          .string()
                    : a.out;
  make_dirs(work);
  JsonObject j;

  if (all || a.only == "env") {
    const env::EnvBenchResult r = env::run_env_bench(path_join(work, "env"));
    j.set("env", JsonObject()
                     .set("steps", r.steps)
                     .set("env_step_us", r.env_step_us)
                     .set("sumo_step_us", r.sumo_step_us)
                     .set("ratio", r.ratio)
                     .set("env_steps_per_s", r.env_steps_per_s)
                     .set("sumo_version", r.sumo_version));
    if (!a.json)
      std::printf(
          "env step (ring-v2, 22 veh, 17 CAVs): %.2f us   bare SUMO step: %.2f us   ratio %.3f"
          "   %.0f env steps/s   (targets: ratio <= 1.5, >= 10000 steps/s)\n",
          r.env_step_us, r.sumo_step_us, r.ratio, r.env_steps_per_s);
  }
  if (all || a.only == "nn") {
    nn::BenchSettings s;
    s.batch = 4096;
    s.frame_agents = 17;
    const nn::BenchResult r = nn::bench_actor_critic(s);
    j.set("nn", JsonObject()
                    .set("batch", r.batch)
                    .set("heads", r.heads)
                    .set("samples_per_s", r.samples_per_s)
                    .set("model_gflops", r.model_gflops)
                    .set("gemm_gflops", r.gemm_gflops)
                    .set("ratio", r.ratio));
    if (!a.json)
      std::printf(
          "CAVG actor-critic fwd+bwd (batch %d, %d heads): %.0f samples/s, %.2f GFLOP/s   plain "
          "GEMM %dx%dx%d: %.2f GFLOP/s   ratio %.3f (target >= 0.30)\n",
          r.batch, r.heads, r.samples_per_s, r.model_gflops, r.gemm_m, r.gemm_n, r.gemm_k,
          r.gemm_gflops, r.ratio);
  }
  if (all || a.only == "train") {
    rl::TrainBenchResult r, merge;
    j.set("train", bench_train_scenario(train_bench_config(), "ring-v2", path_join(work, "train"),
                                        a.json, r));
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
              "training with 2 MPI ranks: %.0f env steps/s incl. updates   speed-up over 1 "
              "rank %.2fx (target >= 1.7 on 2 cores)\n",
              two, speedup);
      } else if (!a.json) {
        std::printf("training with 2 MPI ranks: not measured (%s)\n", why.c_str());
      }
    }
    j.set("train_merge", bench_train_scenario(merge_train_bench_config(), "merge-v2",
                                              path_join(work, "train_merge"), a.json, merge));
  }
  if (a.json) std::fputs(j.dump().c_str(), stdout);
  if (a.out.empty()) std::filesystem::remove_all(work);
  return 0;
}

}  // namespace cavg::cli
