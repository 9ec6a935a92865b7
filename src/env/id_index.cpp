// IdIndex: the env's open-addressing index from vehicle id to record number.
#include <algorithm>
#include <functional>
#include <string_view>

#include "cavg/common/error.hpp"
#include "env/id_index.hpp"

namespace cavg::env {

IdIndex::IdIndex(int capacity) {
  size_t n = 16;
  while (n < static_cast<size_t>(capacity) * 2) n <<= 1;
  table_.assign(n, -1);
  mask_ = n - 1;
}

void IdIndex::clear() { std::fill(table_.begin(), table_.end(), -1); }

void IdIndex::insert(const std::vector<std::string>& ids, int rec) {
  size_t h = std::hash<std::string_view>{}(ids[rec]) & mask_;
  for (size_t probe = 0; probe <= mask_; ++probe, h = (h + 1) & mask_) {
    if (table_[h] < 0 || table_[h] == rec) {
      table_[h] = rec;
      return;
    }
  }
  throw RuntimeError("vehicle id index full");
}

int IdIndex::find(const std::vector<std::string>& ids, std::string_view id) const {
  size_t h = std::hash<std::string_view>{}(id) & mask_;
  for (size_t probe = 0; probe <= mask_; ++probe, h = (h + 1) & mask_) {
    const int r = table_[h];
    if (r < 0) return -1;
    if (ids[r] == id) return r;
  }
  return -1;
}

void IdIndex::erase(const std::vector<std::string>& ids, std::string_view id) {
  size_t h = std::hash<std::string_view>{}(id) & mask_;
  size_t probe = 0;
  for (; probe <= mask_; ++probe, h = (h + 1) & mask_) {
    if (table_[h] < 0) return;
    if (ids[table_[h]] == id) break;
  }
  if (probe > mask_) return;
  // Backward-shift deletion keeps probe chains intact without tombstones.
  size_t hole = h;
  size_t j = h;
  while (true) {
    j = (j + 1) & mask_;
    if (table_[j] < 0) break;
    const size_t home = std::hash<std::string_view>{}(ids[table_[j]]) & mask_;
    // Move table_[j] into the hole if its home is not cyclically in (hole, j].
    const bool in_range = (hole <= j) ? (home > hole && home <= j) : (home > hole || home <= j);
    if (!in_range) {
      table_[hole] = table_[j];
      hole = j;
    }
  }
  table_[hole] = -1;
}

}  // namespace cavg::env
