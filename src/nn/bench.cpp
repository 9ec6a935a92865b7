// GCC 12.2 false positive (-Wmaybe-uninitialized on _mm512_undefined_ps inside Eigen's AVX-512
// kernels, fixed in GCC 12.3). It must be silenced before Eigen is included.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include "cavg/nn/bench.hpp"

#include <chrono>
#include <random>

#include "cavg/nn/heads.hpp"
#include "cavg/nn/trunks.hpp"


namespace cavg::nn {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Random graph batch: frames of `frame` consecutive rows; each present row gets its own index in
// slot 0 and a random number (0..K-1) of distinct present neighbours of its frame.
void make_graph(int n, int kk, int frame, std::mt19937_64& rng, MatI& idx, Mat& w) {
  idx.setConstant(n, kk, -1);
  w.setZero(n, kk);
  std::vector<char> present(n);
  for (int i = 0; i < n; ++i) present[i] = uniform01(rng) >= 0.05f;
  for (int i = 0; i < n; ++i) {
    if (!present[i]) continue;
    idx(i, 0) = i;
    w(i, 0) = 1.0f;
    const int f0 = (i / frame) * frame, f1 = std::min(n, f0 + frame);
    const int want = static_cast<int>(uniform01(rng) * kk);  // 0 .. K-1 neighbours
    int k = 1;
    for (int tries = 0; k <= want && k < kk && tries < 4 * kk; ++tries) {
      const int j = f0 + static_cast<int>(uniform01(rng) * (f1 - f0));
      if (j == i || !present[j]) continue;
      bool dup = false;
      for (int s = 1; s < k; ++s) dup = dup || idx(i, s) == j;
      if (dup) continue;
      idx(i, k) = j;
      w(i, k) = 0.1f + uniform01(rng);
      ++k;
    }
  }
}

}  // namespace

BenchResult bench_actor_critic(const BenchSettings& s) {
  std::mt19937_64 rng(s.seed);
  const int n = s.batch, kk = s.max_neighbors + 1;
  CavgTrunkSettings ts;
  ts.obs_dim = s.obs_dim;
  ts.heads = s.heads;
  ParamStore store;
  CavgTrunk actor(store, "actor", ts, rng);
  GaussianHeadSettings hs;
  hs.action_min = -3.0f;
  hs.action_max = 3.0f;
  GaussianHead pi(store, "pi", actor.out_dim(), hs, rng);
  CavgTrunk critic(store, "critic", ts, rng);
  ValueHead vf(store, "vf", critic.out_dim(), rng);

  Mat obs(n, s.obs_dim);
  fill_uniform(obs, 1.0f, rng);
  MatI idx;
  Mat w;
  make_graph(n, kk, s.frame_agents, rng, idx, w);
  Mat actions(n, 1), d_logp(n, 1), logp(n, 1), d_v(n, 1);
  fill_uniform(actions, 3.0f, rng);
  fill_uniform(d_logp, 1.0f / n, rng);
  fill_uniform(d_v, 1.0f / n, rng);

  auto pass = [&]() {
    store.zero_grad();
    pi.forward(actor.forward(obs, idx, w));
    pi.log_prob(actions, logp);
    actor.backward(pi.backward(actions, d_logp, -0.01f));
    vf.forward(critic.forward(obs, idx, w));
    critic.backward(vf.backward(d_v));
  };

  BenchResult r;
  r.batch = n;
  r.heads = s.heads;
  const double head_flops = 2.0 * actor.out_dim() * 1 * 3.0 + 2.0 * critic.out_dim() * 1 * 3.0;
  r.model_flops_per_iter =
      static_cast<double>(n) *
      (actor.gemm_flops_per_sample() + critic.gemm_flops_per_sample() + head_flops);
  pass();  // warm-up: sizes every workspace
  Clock::time_point t0 = Clock::now();
  do {
    pass();
    ++r.iterations;
  } while (seconds_since(t0) < s.min_seconds);
  r.seconds = seconds_since(t0);
  r.samples_per_s = static_cast<double>(n) * r.iterations / r.seconds;
  r.model_gflops = r.model_flops_per_iter * r.iterations / r.seconds * 1e-9;

  r.gemm_m = n;
  r.gemm_k = 2 * ts.encoder_out;
  r.gemm_n = ts.gcn_out;
  Mat a(r.gemm_m, r.gemm_k), b(r.gemm_k, r.gemm_n), c(r.gemm_m, r.gemm_n);
  fill_uniform(a, 1.0f, rng);
  fill_uniform(b, 1.0f, rng);
  c.noalias() = a * b;  // warm-up
  int gemm_iters = 0;
  t0 = Clock::now();
  do {
    c.noalias() = a * b;
    b(0, 0) += 1e-7f * c(0, 0);  // keep the product live
    ++gemm_iters;
  } while (seconds_since(t0) < s.min_seconds);
  const double gemm_s = seconds_since(t0);
  r.gemm_gflops =
      2.0 * r.gemm_m * r.gemm_n * r.gemm_k * static_cast<double>(gemm_iters) / gemm_s * 1e-9;
  r.ratio = r.model_gflops / r.gemm_gflops;
  return r;
}

}  // namespace cavg::nn
