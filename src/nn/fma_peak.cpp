// The core's fp32 FMA peak (include/cavg/nn/bench.hpp): a register-resident loop of independent
// fused multiply-adds for the widest vector ISA this CPU has, detected at run time. The loops are
// compiled for their ISA by function attributes, so the figure does not depend on the build's
// -march, and the libxsmm backend's kernels (JIT-generated for the same CPU) are measured
// against the peak of the ISA they use.
#include <algorithm>
#include <string>

#include <Eigen/Core>

#include "cavg/nn/bench.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define CAVG_X86 1
#endif

namespace cavg::nn {

namespace {

// 12 independent accumulators: enough to hide a 4-cycle FMA latency on 2 or 3 pipes, and few
// enough for AVX2's 16 registers with the two constant operands.
constexpr int kAcc = 12;

#ifdef CAVG_X86
__attribute__((target("avx512f"))) float loop_avx512(long iters) {
  __m512 acc[kAcc];
  for (int j = 0; j < kAcc; ++j) acc[j] = _mm512_set1_ps(1e-3f * static_cast<float>(j));
  const __m512 m = _mm512_set1_ps(0.9999999f), a = _mm512_set1_ps(1e-7f);
  for (long it = 0; it < iters; ++it) {
#pragma GCC unroll 12
    for (int j = 0; j < kAcc; ++j) acc[j] = _mm512_fmadd_ps(acc[j], m, a);
  }
  __m512 s = acc[0];
  for (int j = 1; j < kAcc; ++j) s = _mm512_add_ps(s, acc[j]);
  alignas(64) float out[16];
  _mm512_store_ps(out, s);
  float t = 0.0f;
  for (float v : out) t += v;
  return t;
}

__attribute__((target("avx2,fma"))) float loop_avx2(long iters) {
  __m256 acc[kAcc];
  for (int j = 0; j < kAcc; ++j) acc[j] = _mm256_set1_ps(1e-3f * static_cast<float>(j));
  const __m256 m = _mm256_set1_ps(0.9999999f), a = _mm256_set1_ps(1e-7f);
  for (long it = 0; it < iters; ++it) {
#pragma GCC unroll 12
    for (int j = 0; j < kAcc; ++j) acc[j] = _mm256_fmadd_ps(acc[j], m, a);
  }
  __m256 s = acc[0];
  for (int j = 1; j < kAcc; ++j) s = _mm256_add_ps(s, acc[j]);
  alignas(32) float out[8];
  _mm256_store_ps(out, s);
  float t = 0.0f;
  for (float v : out) t += v;
  return t;
}
#endif

// No FMA: a multiply and an add per lane (4 lanes of SSE, or scalar code elsewhere).
float loop_plain(long iters) {
  float acc[kAcc * 4];
  for (int j = 0; j < kAcc * 4; ++j) acc[j] = 1e-3f * static_cast<float>(j);
  for (long it = 0; it < iters; ++it) {
#pragma GCC unroll 48
    for (int j = 0; j < kAcc * 4; ++j) acc[j] = acc[j] * 0.9999999f + 1e-7f;
  }
  float t = 0.0f;
  for (float v : acc) t += v;
  return t;
}

struct Loop {
  const char* isa;
  int lanes;
  float (*fn)(long);
};

Loop widest_loop() {
#ifdef CAVG_X86
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return {"avx512", 16, loop_avx512};
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
    return {"avx2+fma", 8, loop_avx2};
  return {"sse (mul+add)", 4, loop_plain};
#else
  return {"scalar (mul+add)", 4, loop_plain};
#endif
}

}  // namespace

FmaPeak measure_fma_peak(double seconds, int rounds) {
  const Loop loop = widest_loop();
  FmaPeak p;
  p.isa = loop.isa;
  p.lanes = loop.lanes;
  volatile float sink = loop.fn(1000);  // warm-up: the core leaves its low-power state
  const double flops_per_iter = 2.0 * kAcc * loop.lanes;
  rounds = std::max(rounds, 1);
  for (int r = 0; r < rounds; ++r) {
    long iters = 1 << 16;
    double secs = 0.0;
    for (;;) {  // grow the loop until one call takes the round's share of `seconds`
      const double c0 = thread_cpu_seconds();
      sink = sink + loop.fn(iters);
      secs = thread_cpu_seconds() - c0;
      if (secs >= seconds / rounds || iters > (1L << 40)) break;
      iters *= 2;
    }
    p.gflops = std::max(p.gflops, flops_per_iter * static_cast<double>(iters) / secs * 1e-9);
  }
  (void)sink;
  return p;
}

std::string eigen_build_isa() {
#if defined(EIGEN_VECTORIZE_AVX512)
  return "avx512";
#elif defined(EIGEN_VECTORIZE_AVX2)
  return "avx2";
#elif defined(EIGEN_VECTORIZE_AVX)
  return "avx";
#elif defined(EIGEN_VECTORIZE_SSE2)
  return "sse2";
#else
  return "none";
#endif
}

}  // namespace cavg::nn
