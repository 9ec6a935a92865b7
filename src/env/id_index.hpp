// IdIndex: the env's open-addressing index from vehicle id to record number (internal to env/).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace cavg::env {

/// Fixed-capacity open-addressing index from vehicle id to record number; no allocation after
/// construction (keys are looked up in the caller's id table).
class IdIndex {
 public:
  explicit IdIndex(int capacity = 0);
  void clear();
  /// Inserts record `rec` whose id is ids[rec]; RuntimeError when full.
  void insert(const std::vector<std::string>& ids, int rec);
  /// Record of `id`, or -1.
  int find(const std::vector<std::string>& ids, std::string_view id) const;
  void erase(const std::vector<std::string>& ids, std::string_view id);

 private:
  std::vector<int> table_;  ///< record number or -1; size is a power of two
  size_t mask_ = 0;
};

}  // namespace cavg::env
