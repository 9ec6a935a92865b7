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

// A plain float GEMM c = a * b of uniform random operands (m x k times k x n), run either as one
// call over every row (Eigen then heap-allocates its packing buffers per call) or in row panels
// of 128 (buffers on the stack, as the layers do).
struct PlainGemm {
  Mat a, b, c;
  PlainGemm(int m, int k, int n, std::mt19937_64& rng) : a(m, k), b(k, n), c(m, n) {
    fill_uniform(a, 1.0f, rng);
    fill_uniform(b, 1.0f, rng);
  }
  void run(bool panels) {
    const int m = static_cast<int>(a.rows());
    if (panels) {
      for (int r0 = 0; r0 < m; r0 += 128) {
        const int rows = std::min(128, m - r0);
        c.middleRows(r0, rows).noalias() = a.middleRows(r0, rows) * b;
      }
    } else {
      c.noalias() = a * b;
    }
    b(0, 0) += 1e-7f * c(0, 0);  // keep the product live
  }
};

GaussianHeadSettings bench_head_settings() {
  GaussianHeadSettings hs;
  hs.action_min = -3.0f;
  hs.action_max = 3.0f;
  return hs;
}

// The CAVG actor-critic of bench_actor_critic() and its inputs: a random graph batch of
// `s.batch` rows in frames of `s.frame_agents`, random actions and output gradients. pass() is
// one forward and backward of actor and critic.
struct ActorCriticPass {
  ParamStore store;
  CavgTrunk actor;
  GaussianHead pi;
  CavgTrunk critic;
  ValueHead vf;
  Mat obs;
  MatI idx;
  Mat w, actions, d_logp, logp, d_v;

  ActorCriticPass(const BenchSettings& s, const CavgTrunkSettings& ts, std::mt19937_64& rng)
      : actor(store, "actor", ts, rng),
        pi(store, "pi", actor.out_dim(), bench_head_settings(), rng),
        critic(store, "critic", ts, rng),
        vf(store, "vf", critic.out_dim(), rng),
        obs(s.batch, s.obs_dim),
        actions(s.batch, 1),
        d_logp(s.batch, 1),
        logp(s.batch, 1),
        d_v(s.batch, 1) {
    const int n = s.batch;
    fill_uniform(obs, 1.0f, rng);
    make_graph(n, s.max_neighbors + 1, s.frame_agents, rng, idx, w);
    fill_uniform(actions, 3.0f, rng);
    fill_uniform(d_logp, 1.0f / n, rng);
    fill_uniform(d_v, 1.0f / n, rng);
  }
  void pass() {
    store.zero_grad();
    pi.forward(actor.forward(obs, idx, w));
    pi.log_prob(actions, logp);
    actor.backward(pi.backward(actions, d_logp, -0.01f));
    vf.forward(critic.forward(obs, idx, w));
    critic.backward(vf.backward(d_v));
  }
};

}  // namespace

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double plain_gemm_gflops(int m, int k, int n, double seconds, std::uint64_t seed,
                         bool thread_cpu_clock) {
  std::mt19937_64 rng(seed);
  PlainGemm gemm(m, k, n, rng);
  gemm.run(false);
  gemm.run(true);
  const double flops = 2.0 * m * n * k;
  const auto [wi, ws] = timed(0.5 * seconds, thread_cpu_clock, [&]() { gemm.run(false); });
  const auto [pi, ps] = timed(0.5 * seconds, thread_cpu_clock, [&]() { gemm.run(true); });
  return std::max(flops * wi / ws, flops * pi / ps) * 1e-9;
}

BenchResult bench_actor_critic(const BenchSettings& s) {
  std::mt19937_64 rng(s.seed);
  const int n = s.batch;
  CavgTrunkSettings ts;
  ts.obs_dim = s.obs_dim;
  ts.heads = s.heads;
  ActorCriticPass net(s, ts, rng);

  BenchResult r;
  r.batch = n;
  r.heads = s.heads;
  const double head_flops =
      2.0 * net.actor.out_dim() * 1 * 3.0 + 2.0 * net.critic.out_dim() * 1 * 3.0;
  r.model_flops_per_iter =
      static_cast<double>(n) *
      (net.actor.gemm_flops_per_sample() + net.critic.gemm_flops_per_sample() + head_flops);
  r.gemm_m = n;
  r.gemm_k = 2 * ts.encoder_out;
  r.gemm_n = ts.gcn_out;
  // The reference product is run both ways (PlainGemm); the faster one is the reference, so
  // allocator overhead cannot flatter the ratio.
  PlainGemm gemm(r.gemm_m, r.gemm_k, r.gemm_n, rng);

  net.pass();  // warm-up: sizes every workspace
  gemm.run(false);
  gemm.run(true);
  // The machine may be shared: measure in alternating rounds and keep each side's best round, so
  // that a load change between the two measurements does not skew the ratio.
  constexpr int kRounds = 3;
  const double gemm_flops = 2.0 * r.gemm_m * r.gemm_n * r.gemm_k;
  double best_model = 0.0;
  for (int round = 0; round < kRounds; ++round) {
    const auto [iters, secs] = timed(s.min_seconds / kRounds, false, [&]() { net.pass(); });
    r.iterations += iters;
    r.seconds += secs;
    best_model = std::max(best_model, r.model_flops_per_iter * iters / secs * 1e-9);
    const auto [wi, ws] = timed(0.5 * s.min_seconds / kRounds, false, [&]() { gemm.run(false); });
    r.gemm_gflops_whole = std::max(r.gemm_gflops_whole, gemm_flops * wi / ws * 1e-9);
    const auto [pi, ps] = timed(0.5 * s.min_seconds / kRounds, false, [&]() { gemm.run(true); });
    r.gemm_gflops_panels = std::max(r.gemm_gflops_panels, gemm_flops * pi / ps * 1e-9);
  }
  r.model_gflops = best_model;
  r.samples_per_s = best_model * 1e9 / r.model_flops_per_iter * n;
  r.gemm_gflops = std::max(r.gemm_gflops_whole, r.gemm_gflops_panels);
  r.ratio = r.model_gflops / r.gemm_gflops;
  return r;
}

}  // namespace cavg::nn
