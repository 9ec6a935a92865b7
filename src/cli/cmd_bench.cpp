// cavg bench: the performance figures, each comparison measured within one run.
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/json.hpp"
#include "cavg/env/bench.hpp"
#include "cavg/env/sumo_env.hpp"
#include "cavg/nn/bench.hpp"
#include "cavg/rl/bench.hpp"
#include "cli/args.hpp"

namespace cavg::cli {

namespace {
const char* kBenchUsage =
    "usage: cavg bench [--json] [--only env|nn|train] [--out DIR]\n"
    "  env    ring-v2 env step (22 vehicles, 17 CAVs, observations, adjacency, human IDM) vs a\n"
    "         bare libsumo step of the same network under SUMO's own IDM, their ratio, steps/s\n"
    "  nn     forward+backward of the CAVG actor-critic at minibatch 4096: samples/s, GFLOP/s,\n"
    "         beside a plain Eigen float GEMM measured in the same run\n"
    "  train  MARL-CAVG training throughput on ring-v2 in env steps/s including updates, split\n"
    "         into simulation, inference and update time\n"
    "Generated networks go to --out DIR (default: a temporary directory).\n";
}

int cmd_bench(int argc, char** argv) {
  const Args a = parse_args(argc, argv, "bench", {"json", "only", "out"});
  if (print_help_if_asked(a, kBenchUsage)) return 0;
  if (!a.only.empty() && a.only != "env" && a.only != "nn" && a.only != "train")
    throw UsageError("cavg bench: --only takes env, nn or train, not '" + a.only + "'");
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
    Config cfg = parse_config(
        "scenario: {name: ring}\ntraffic: {penetration: 0.77}\nmethod: {name: marl_cavg}\n"
        "env: {horizon: 1000, warmup_steps: 100}\ntrain: {episodes_per_update: 1}\n",
        "bench:ring-v2");
    env::SumoMultiAgentEnv e(cfg, path_join(work, "train"));
    rl::TrainBenchSettings ts;
    ts.updates = 2;
    const rl::TrainBenchResult r = rl::bench_training(cfg, e, ts);
    const double per = r.env_steps > 0 ? 1e6 / r.env_steps : 0;
    j.set("train", JsonObject()
                       .set("updates", r.updates)
                       .set("env_steps", static_cast<long long>(r.env_steps))
                       .set("env_steps_per_s", r.env_steps_per_s)
                       .set("sim_us_per_step", r.sim_s * per)
                       .set("inference_us_per_step", r.inference_s * per)
                       .set("update_us_per_step", r.update_s * per));
    if (!a.json)
      std::printf(
          "training (marl_cavg, ring-v2): %.0f env steps/s incl. updates; per env step: "
          "simulation %.1f us, inference %.1f us, update %.1f us\n",
          r.env_steps_per_s, r.sim_s * per, r.inference_s * per, r.update_s * per);
  }
  if (a.json) std::fputs(j.dump().c_str(), stdout);
  if (a.out.empty()) std::filesystem::remove_all(work);
  return 0;
}

}  // namespace cavg::cli
