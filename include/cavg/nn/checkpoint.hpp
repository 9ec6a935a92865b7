// Checkpoint files: all parameters, the Adam state and an opaque caller blob.
//
// Binary layout (little-endian host order; version 1):
//   magic "CAVGCKP1" (8 bytes) | u32 format version | u64 architecture fingerprint |
//   u32 parameter count | per parameter: u32 name length, name bytes, i32 rows, i32 cols,
//   rows*cols f32 values (column-major) | u8 has_adam | if has_adam: i64 step, then per parameter
//   m values, v values | u64 blob length, blob bytes | u64 FNV-1a 64 checksum of all previous bytes
// (cavg::fnv1a64, cavg/common/hash.hpp).
// Written atomically (cavg::write_file_atomic): "<file>.partial" is written, flushed and renamed
// onto <file>.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "cavg/nn/adam.hpp"
#include "cavg/nn/param_store.hpp"

namespace cavg::nn {

inline constexpr std::uint32_t kCheckpointVersion = 1;

/// FNV-1a 64 hash of `architecture`, then every parameter's name and shape in store order.
std::uint64_t architecture_fingerprint(const ParamStore& store, const std::string& architecture);
/// 16 lower-case hex digits.
std::string fingerprint_hex(std::uint64_t fingerprint);

/// Saves values of `store`, the Adam state when `adam` is non-null, and `blob`. Throws
/// cavg::RuntimeError on an I/O failure (the target file is then left untouched).
void save_checkpoint(const std::filesystem::path& file, const ParamStore& store, const Adam* adam,
                     const std::string& architecture, const std::string& blob);

/// Loads a checkpoint into `store` (and `adam` when non-null) and returns the blob. Throws
/// cavg::InputError naming the file when it is missing, truncated, corrupt (checksum), of another
/// format version, of another architecture ("architecture mismatch", both fingerprints shown), or
/// lacks the Adam state requested. On any error neither `store` nor `adam` is modified.
std::string load_checkpoint(const std::filesystem::path& file, ParamStore& store, Adam* adam,
                            const std::string& architecture);

/// The blob of a checkpoint, its checksum verified, without loading its parameters (the run
/// identity it carries). InputError naming the file, as load_checkpoint().
std::string read_checkpoint_blob(const std::filesystem::path& file);

}  // namespace cavg::nn
