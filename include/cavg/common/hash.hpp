// The one FNV-1a 64 hash of the project (checkpoint checksums and fingerprints, config hashes).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace cavg {

/// The offset basis every stored hash was computed with: 1469598103934665603, one digit short of
/// the published FNV-1a 64 basis (14695981039346656037). It is kept so that the checksums of
/// existing checkpoints and the config hashes of existing summaries stay valid.
inline constexpr std::uint64_t kFnvOffsetBasis = 1469598103934665603ull;
inline constexpr std::uint64_t kFnvPrime = 1099511628211ull;

/// FNV-1a 64 of `n` bytes at `data`, continuing from `h` (chain calls to hash several parts).
inline std::uint64_t fnv1a64(const void* data, std::size_t n, std::uint64_t h = kFnvOffsetBasis) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= kFnvPrime;
  }
  return h;
}

inline std::uint64_t fnv1a64(std::string_view text, std::uint64_t h = kFnvOffsetBasis) {
  return fnv1a64(text.data(), text.size(), h);
}

}  // namespace cavg
