// Seed derivation. Every random stream of a run derives from the run seed through splitmix64, so
// the same config and seed give the same results and different streams never share a seed.
#pragma once

#include <cstdint>

namespace cavg {

/// splitmix64 finaliser: a bijective 64-bit mix.
inline std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

/// Named streams of a run.
enum class SeedStream : std::uint64_t { kTrainEpisodes = 1, kEvalEpisodes = 2, kPolicy = 3,
                                        kInit = 4, kMinibatch = 5 };

/// Seed of the `index`-th item of `stream` of the run `run_seed` (rank separates MPI workers).
inline std::uint64_t derive_seed(std::uint64_t run_seed, SeedStream stream, std::uint64_t index,
                                 std::uint64_t rank = 0) {
  return mix64(mix64(mix64(run_seed) ^ static_cast<std::uint64_t>(stream)) ^ mix64(index) ^
               (rank * 0xd1b54a32d192ed03ull));
}

}  // namespace cavg
