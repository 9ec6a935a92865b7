// cavg bench: the core's FMA peak, the GEMM backend, and the nn figure (split from cmd_bench.cpp).
#include <cstdio>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "cavg/nn/backend.hpp"
#include "cavg/nn/lanes.hpp"
#include "cavg/nn/bench.hpp"
#include "cli/bench_figures.hpp"
#include "cli/common.hpp"

namespace cavg::cli {

void use_bench_backend(const std::string& name) {
  if (name.empty()) return use_nn_backend(Config{});  // the config's default, as a run gets it
  use_nn_threads();
  const auto b = nn::parse_backend(name);
  if (!b) throw UsageError("cavg bench: --backend takes eigen or xsmm, not '" + name + "'");
  if (!nn::backend_available(*b))
    throw UsageError("cavg bench: --backend xsmm: this cavg was built without libxsmm");
  nn::set_gemm_backend(*b);
}

JsonObject bench_peak_figure(bool json, double& peak_gflops) {
  const nn::FmaPeak p = nn::measure_fma_peak();
  peak_gflops = p.gflops;
  const nn::GemmBackend b = nn::gemm_backend();
  const std::string kernels = b == nn::GemmBackend::kXsmm
                                  ? "libxsmm JIT kernels for " + nn::xsmm_target_arch()
                                  : "Eigen built for " + nn::eigen_build_isa();
  if (!json)
    std::printf(
        "fp32 FMA peak (%s, %d lanes, register-resident loop, per CPU second): %.1f GFLOP/s; "
        "GEMM backend: %s (%s); update threads: %d\n",
        p.isa.c_str(), p.lanes, p.gflops, nn::backend_name(b), kernels.c_str(), nn::threads());
  return JsonObject()
      .set("fma_peak_gflops", p.gflops)
      .set("isa", p.isa)
      .set("lanes", static_cast<long long>(p.lanes))
      .set("backend", nn::backend_name(b))
      .set("eigen_isa", nn::eigen_build_isa())
      .set("xsmm_arch", nn::xsmm_target_arch())
      .set("threads", static_cast<long long>(nn::threads()));
}

// The nn figure: the actor-critic's fwd+bwd against a plain GEMM and the FMA peak (printed unless
// `json`).
JsonObject bench_nn_figure(bool json, int reps, double peak) {
  nn::BenchSettings s;
  s.batch = 4096;
  s.frame_agents = 17;
  std::vector<nn::BenchResult> rs;
  std::vector<double> sps, model, gemm, ratio;
  for (int k = 0; k < reps; ++k) {
    rs.push_back(nn::bench_actor_critic(s));
    sps.push_back(rs.back().samples_per_s);
    model.push_back(rs.back().model_gflops);
    gemm.push_back(rs.back().gemm_gflops);
    ratio.push_back(rs.back().ratio);
  }
  const nn::BenchResult& r = rs.front();
  const Spread sp = spread_of(sps), mp = spread_of(model), gp = spread_of(gemm),
               rp = spread_of(ratio);
  const double of_peak = peak > 0 ? mp.median / peak : 0.0;
  const double gemm_of_peak = peak > 0 ? gp.median / peak : 0.0;
  if (!json)
    std::printf(
        "CAVG actor-critic fwd+bwd (batch %d, %d heads; median, min-max of %d): %s samples/s, "
        "%s GFLOP/s (%.3f of the FMA peak)   plain Eigen GEMM %dx%dx%d: %s GFLOP/s (%.3f of the "
        "peak)   ratio %s (target >= 0.30)\n",
        r.batch, r.heads, reps, format_spread(sp, "%.0f").c_str(), format_spread(mp).c_str(),
        of_peak, r.gemm_m, r.gemm_n, r.gemm_k, format_spread(gp).c_str(), gemm_of_peak,
        format_spread(rp, "%.3f").c_str());
  return JsonObject()
      .set("batch", r.batch)
      .set("heads", r.heads)
      .set("reps", static_cast<long long>(reps))
      .set("samples_per_s", sp.median)
      .set("model_gflops", mp.median)
      .set("model_peak_fraction", of_peak)
      .set("gemm_gflops", gp.median)
      .set("gemm_peak_fraction", gemm_of_peak)
      .set("ratio", rp.median)
      .set("samples_per_s_spread", spread_json(sp))
      .set("model_gflops_spread", spread_json(mp))
      .set("gemm_gflops_spread", spread_json(gp))
      .set("ratio_spread", spread_json(rp));
}

}  // namespace cavg::cli
