// The process-wide GEMM backend (include/cavg/nn/backend.hpp).
#include "cavg/nn/backend.hpp"

#include <atomic>
#include <stdexcept>

#ifdef CAVG_HAVE_XSMM
#include <libxsmm.h>
#endif

namespace cavg::nn {

namespace {
std::atomic<GemmBackend> g_backend{GemmBackend::kEigen};
std::atomic<bool> g_product_timing{false};
std::atomic<double> g_product_s{0.0};
}  // namespace

void set_product_timing(bool on) { g_product_timing.store(on, std::memory_order_relaxed); }
bool product_timing() { return g_product_timing.load(std::memory_order_relaxed); }
double product_seconds() { return g_product_s.load(); }
void add_product_seconds(double s) { g_product_s.fetch_add(s); }

const char* backend_name(GemmBackend b) { return b == GemmBackend::kXsmm ? "xsmm" : "eigen"; }

std::optional<GemmBackend> parse_backend(const std::string& name) {
  if (name == "eigen") return GemmBackend::kEigen;
  if (name == "xsmm") return GemmBackend::kXsmm;
  return std::nullopt;
}

bool backend_available(GemmBackend b) {
#ifdef CAVG_HAVE_XSMM
  (void)b;
  return true;
#else
  return b == GemmBackend::kEigen;
#endif
}

void set_gemm_backend(GemmBackend b) {
  if (!backend_available(b)) {
    throw std::invalid_argument(std::string("GEMM backend '") + backend_name(b) +
                                "' is not in this build (configure with libxsmm installed)");
  }
#ifdef CAVG_HAVE_XSMM
  if (b == GemmBackend::kXsmm) libxsmm_init();  // CPUID and the JIT's registry, once
#endif
  g_backend.store(b, std::memory_order_relaxed);
}

GemmBackend gemm_backend() { return g_backend.load(std::memory_order_relaxed); }

std::string xsmm_target_arch() {
#ifdef CAVG_HAVE_XSMM
  libxsmm_init();
  return libxsmm_get_target_arch();
#else
  return "";
#endif
}

}  // namespace cavg::nn
