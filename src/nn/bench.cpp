#include "cavg/nn/bench.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <random>
#include <utility>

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

// Runs `fn` for at least `secs` of the given clock and returns (iterations, seconds).
template <typename Fn>
std::pair<int, double> timed(double secs, bool thread_cpu_clock, const Fn& fn) {
  int iters = 0;
  const Clock::time_point t0 = Clock::now();
  const double c0 = thread_cpu_seconds();
  auto elapsed = [&]() {
    return thread_cpu_clock ? thread_cpu_seconds() - c0 : seconds_since(t0);
  };
  do {
    fn();
    ++iters;
  } while (elapsed() < secs);
  return {iters, elapsed()};
}

}  // namespace

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double plain_gemm_gflops(int m, int k, int n, double seconds, std::uint64_t seed,
                         bool thread_cpu_clock) {
  std::mt19937_64 rng(seed);
  Mat a(m, k), b(k, n), c(m, n);
  fill_uniform(a, 1.0f, rng);
  fill_uniform(b, 1.0f, rng);
  auto gemm = [&](bool panels) {
    if (panels) {
      for (int r0 = 0; r0 < m; r0 += 128) {
        const int rows = std::min(128, m - r0);
        c.middleRows(r0, rows).noalias() = a.middleRows(r0, rows) * b;
      }
    } else {
      c.noalias() = a * b;
    }
    b(0, 0) += 1e-7f * c(0, 0);  // keep the product live
  };
  gemm(false);
  gemm(true);
  const double flops = 2.0 * m * n * k;
  const auto [wi, ws] = timed(0.5 * seconds, thread_cpu_clock, [&]() { gemm(false); });
  const auto [pi, ps] = timed(0.5 * seconds, thread_cpu_clock, [&]() { gemm(true); });
  return std::max(flops * wi / ws, flops * pi / ps) * 1e-9;
}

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
  r.gemm_m = n;
  r.gemm_k = 2 * ts.encoder_out;
  r.gemm_n = ts.gcn_out;
  Mat a(r.gemm_m, r.gemm_k), b(r.gemm_k, r.gemm_n), c(r.gemm_m, r.gemm_n);
  fill_uniform(a, 1.0f, rng);
  fill_uniform(b, 1.0f, rng);
  // The reference product is run two ways: one call over the whole batch (Eigen then
  // heap-allocates its packing buffers per call) and row panels of 128 (buffers on the stack, as
  // the layers do). The faster one is the reference, so allocator overhead cannot flatter the ratio.
  auto gemm = [&](bool panels) {
    if (panels) {
      for (int r0 = 0; r0 < r.gemm_m; r0 += 128) {
        const int m = std::min(128, r.gemm_m - r0);
        c.middleRows(r0, m).noalias() = a.middleRows(r0, m) * b;
      }
    } else {
      c.noalias() = a * b;
    }
    b(0, 0) += 1e-7f * c(0, 0);  // keep the product live
  };
  // Runs `fn` for at least `secs` and returns (iterations, seconds).
  auto timed = [](double secs, const auto& fn) {
    int iters = 0;
    const Clock::time_point t0 = Clock::now();
    do {
      fn();
      ++iters;
    } while (seconds_since(t0) < secs);
    return std::pair<int, double>(iters, seconds_since(t0));
  };

  pass();  // warm-up: sizes every workspace
  gemm(false);
  gemm(true);
  // The machine may be shared: measure in alternating rounds and keep each side's best round, so
  // that a load change between the two measurements does not skew the ratio.
  constexpr int kRounds = 3;
  const double gemm_flops = 2.0 * r.gemm_m * r.gemm_n * r.gemm_k;
  double best_model = 0.0;
  for (int round = 0; round < kRounds; ++round) {
    const auto [iters, secs] = timed(s.min_seconds / kRounds, pass);
    r.iterations += iters;
    r.seconds += secs;
    best_model = std::max(best_model, r.model_flops_per_iter * iters / secs * 1e-9);
    const auto [wi, ws] = timed(0.5 * s.min_seconds / kRounds, [&]() { gemm(false); });
    r.gemm_gflops_whole = std::max(r.gemm_gflops_whole, gemm_flops * wi / ws * 1e-9);
    const auto [pi_, ps] = timed(0.5 * s.min_seconds / kRounds, [&]() { gemm(true); });
    r.gemm_gflops_panels = std::max(r.gemm_gflops_panels, gemm_flops * pi_ / ps * 1e-9);
  }
  r.model_gflops = best_model;
  r.samples_per_s = best_model * 1e9 / r.model_flops_per_iter * n;
  r.gemm_gflops = std::max(r.gemm_gflops_whole, r.gemm_gflops_panels);
  r.ratio = r.model_gflops / r.gemm_gflops;
  return r;
}

}  // namespace cavg::nn
