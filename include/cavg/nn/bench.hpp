// Throughput benchmark of the CAVG actor-critic (used by `cavg bench`).
#pragma once

#include <cstdint>
#include <string>

namespace cavg::nn {

struct BenchSettings {
  int batch = 4096;         // rows per minibatch
  int obs_dim = 6;
  int max_neighbors = 6;    // K = max_neighbors + 1 slots per row
  int frame_agents = 16;    // agents per frame: neighbours are drawn within a frame
  int heads = 8;            // attention heads of both trunks (0 = none)
  double min_seconds = 1.0; // minimum timed duration of the model measurement (GEMM: same)
  std::uint64_t seed = 1;
};

struct BenchResult {
  int batch = 0;
  int heads = 0;
  int iterations = 0;             // timed forward+backward passes of the model (all rounds)
  double seconds = 0.0;           // wall time of those passes
  double samples_per_s = 0.0;     // of the best round (see bench_actor_critic)
  double model_flops_per_iter = 0.0;  // analytic GEMM FLOPs (2 m n k) of one pass, actor+critic
  double model_gflops = 0.0;      // of the best round
  int gemm_m = 0, gemm_n = 0, gemm_k = 0;  // reference GEMM shape: (m x k) * (k x n)
  double gemm_gflops = 0.0;       // plain Eigen float GEMM, measured in the same call: the max of
  double gemm_gflops_whole = 0.0; //   one product over the whole batch and
  double gemm_gflops_panels = 0.0;//   the same product in row panels of 128
  double ratio = 0.0;             // model_gflops / gemm_gflops
};

/// Times zero_grad + forward + backward of the full actor-critic (actor: CavgTrunk + GaussianHead
/// log-prob/entropy backward; critic: CavgTrunk + ValueHead) on a synthetic batch with random
/// neighbour sets (varying counts, ~5 % absent rows), then a plain float GEMM of the network's
/// largest product shape (batch x 2*64) * (2*64 x 64). Only GEMM FLOPs are counted for the model
/// (gathers, softmax and element-wise work are not), so the ratio is conservative. Single thread
/// unless Eigen was built with OpenMP. Model and GEMM are timed in 3 alternating rounds and each
/// side's best round is reported (robust to load changes on a shared machine); min_seconds is the
/// model's total timed duration, the GEMM gets as much again.
BenchResult bench_actor_critic(const BenchSettings& settings);

/// GFLOP/s of a plain Eigen float GEMM (m x k) * (k x n) on random data, timed for at least
/// `seconds`: the better of one product over all m rows and the same product in row panels of
/// 128 (see bench_actor_critic). The reference of the benchmarks' GEMM ratios. With
/// thread_cpu_clock the time is the calling thread's CPU time (CLOCK_THREAD_CPUTIME_ID), not
/// wall time: on a shared machine it leaves out the time the thread was not running.
double plain_gemm_gflops(int m, int k, int n, double seconds, std::uint64_t seed = 1,
                         bool thread_cpu_clock = false);

/// The core's fp32 peak: a register-resident loop of independent FMAs for the widest vector ISA
/// the CPU has (detected at run time: avx512 with 16 lanes, avx2+fma with 8, else multiply and
/// add on 4), 2 FLOPs per lane and FMA, timed by the thread's CPU clock; the best of `rounds`
/// rounds sharing `seconds`.
struct FmaPeak {
  double gflops = 0.0;
  std::string isa;
  int lanes = 0;
};
FmaPeak measure_fma_peak(double seconds = 0.3, int rounds = 5);

/// The vector ISA Eigen was compiled for ("avx512", "avx2", "avx", "sse2", "none").
std::string eigen_build_isa();

/// CPU time of the calling thread in seconds (CLOCK_THREAD_CPUTIME_ID).
double thread_cpu_seconds();
/// CPU time of the whole process in seconds (CLOCK_PROCESS_CPUTIME_ID): the update's clock, so
/// that both of its lanes count (nn/lanes.hpp).
double process_cpu_seconds();

}  // namespace cavg::nn
