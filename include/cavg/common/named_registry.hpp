// The lookups every registry of named entries shares (scenarios, methods; their config halves):
// registering a name again replaces its entry in place, so a test may override a built-in one.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace cavg {

/// Puts `entry` into `r`: in place of the entry of the same name (name(e) is an entry's name),
/// else at the end. Returns the entry as stored.
template <class T, class NameOf>
T& put_by_name(std::vector<T>& r, T entry, NameOf name) {
  for (auto& e : r)
    if (name(e) == name(entry)) return e = std::move(entry);
  r.push_back(std::move(entry));
  return r.back();
}

/// The entry of `r` named `key`, or nullptr.
template <class T, class NameOf>
const T* find_by_name(const std::vector<T>& r, const std::string& key, NameOf name) {
  for (const auto& e : r)
    if (name(e) == key) return &e;
  return nullptr;
}

}  // namespace cavg
