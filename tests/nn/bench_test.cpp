#include "cavg/nn/bench.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "cavg/nn/trunks.hpp"

namespace cavg::nn {
namespace {

TEST(Bench, ReportsConsistentFigures) {
  BenchSettings s;
  s.batch = 256;
  s.min_seconds = 0.05;
  const BenchResult r = bench_actor_critic(s);
  EXPECT_EQ(r.batch, 256);
  EXPECT_GT(r.iterations, 0);
  EXPECT_GT(r.samples_per_s, 0.0);
  EXPECT_GT(r.gemm_gflops, 0.0);
  // Best round at least the average over all rounds.
  EXPECT_GE(r.model_gflops * (1 + 1e-9), r.model_flops_per_iter * r.iterations / r.seconds * 1e-9);
  EXPECT_NEAR(r.samples_per_s, r.model_gflops * 1e9 / r.model_flops_per_iter * 256, 1e-6 * r.samples_per_s);
  EXPECT_DOUBLE_EQ(r.gemm_gflops, std::max(r.gemm_gflops_whole, r.gemm_gflops_panels));
  // Default trunk (obs 6, 64-64, gcn 64, 8 heads, att 64-64): per sample and pass,
  // enc0 2*6*64*2 + enc1 2*64*64*3 + gcn 2*128*64*3 + qkv 2*64*192*3 + o 2*64*64*3 = 173568;
  // two trunks plus heads (2*192*1*3 each) = 2 * (173568 + 1152) = 349440.
  EXPECT_DOUBLE_EQ(r.model_flops_per_iter, 256.0 * 349440.0);
}

TEST(Bench, PlainGemmReferenceOnBothClocks) {
  EXPECT_GT(plain_gemm_gflops(200, 16, 8, 0.02), 0.0);
  EXPECT_GT(plain_gemm_gflops(200, 16, 8, 0.02, 3, /*thread_cpu_clock=*/true), 0.0);
  // The thread's CPU clock advances while it computes.
  const double c0 = thread_cpu_seconds();
  plain_gemm_gflops(200, 16, 8, 0.02, 3, true);
  EXPECT_GE(thread_cpu_seconds() - c0, 0.02);
}

}  // namespace
}  // namespace cavg::nn
