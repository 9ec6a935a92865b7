// The small-matrix GEMM backend of the nn layers (config key nn.backend; docs/performance.md).
//
// Every matrix product of the layers, the trunks and the heads (forward, the two backward
// products, and the acting forward pass at the rollout's batch) goes through nn/'s kernels, which
// dispatch on the process-wide backend set here:
//  - kEigen: Eigen's GEMM, compiled for the build's ISA. The process's initial backend (tests),
//    the fallback, and the reference of the finite-difference checks.
//  - kXsmm: libxsmm's JIT kernels, generated at run time for the widest ISA the CPU has
//    (CPUID), whatever the build's -march. Only in builds where CMake found libxsmm; there the
//    config's default (nn.backend), which the CLI and cavg.Policy set.
// Results at a fixed backend are bit-reproducible on one machine; the two backends sum in
// different orders, so their results differ in the last bits.
#pragma once

#include <optional>
#include <string>

namespace cavg::nn {

enum class GemmBackend { kEigen, kXsmm };

/// "eigen" or "xsmm".
const char* backend_name(GemmBackend b);
/// The backend named `name`, or nullopt.
std::optional<GemmBackend> parse_backend(const std::string& name);
/// True when this build can run `b` (kEigen always; kXsmm when built with libxsmm).
bool backend_available(GemmBackend b);
/// The backend every product uses from now on (process-wide); std::invalid_argument when
/// `b` is not available in this build.
void set_gemm_backend(GemmBackend b);
GemmBackend gemm_backend();
/// The ISA libxsmm generates its kernels for on this CPU (e.g. "cpx", "hsw"); "" when not built.
std::string xsmm_target_arch();

/// Product timing (a bench figure, off by default): while on, the wall time spent inside the
/// layers' matrix products (Linear, GraphConv, MultiHeadAttention and the heads: the product,
/// its bias epilogue and the backend's operand copies; not the MLP trunk's panels) is summed
/// into product_seconds(). Process-wide; for single-threaded use.
void set_product_timing(bool on);
bool product_timing();
double product_seconds();
void add_product_seconds(double s);

/// Sets the backend for the lifetime of the object and restores the previous one (tests).
class ScopedGemmBackend {
 public:
  explicit ScopedGemmBackend(GemmBackend b) : previous_(gemm_backend()) { set_gemm_backend(b); }
  ~ScopedGemmBackend() { set_gemm_backend(previous_); }
  ScopedGemmBackend(const ScopedGemmBackend&) = delete;
  ScopedGemmBackend& operator=(const ScopedGemmBackend&) = delete;

 private:
  GemmBackend previous_;
};

}  // namespace cavg::nn
