// The JSON of the project: an ordered object writer whose bytes are fixed (shortest round-trip
// numbers, arrays on one line; summary.json is compared byte for byte between runs), and a reader
// of the top-level numbers and strings of an object (summary.json), which parses with
// nlohmann-json.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace cavg {

/// Builds one JSON object with keys in insertion order. Non-finite numbers are written as null.
class JsonObject {
 public:
  JsonObject& set(const std::string& key, double v);
  JsonObject& set(const std::string& key, long long v);
  JsonObject& set(const std::string& key, int v) { return set(key, static_cast<long long>(v)); }
  JsonObject& set(const std::string& key, const std::string& v);
  JsonObject& set(const std::string& key, const char* v) { return set(key, std::string(v)); }
  JsonObject& set(const std::string& key, bool v);
  JsonObject& set(const std::string& key, const std::vector<double>& v);
  JsonObject& set(const std::string& key, const JsonObject& v);
  /// Pretty-printed text with a trailing newline.
  std::string dump(int indent = 0) const;

 private:
  std::vector<std::pair<std::string, std::string>> items_;  // key, rendered value
};

std::string json_escape(const std::string& s);

/// Reads the top-level scalar members of a JSON object: numbers (null -> NaN, true/false -> 1/0)
/// into `numbers`, strings (escapes decoded, \u ones to UTF-8) into `strings`; nested objects
/// and arrays are skipped. InputError naming `source` and the offset on malformed text, or when
/// the text is not an object.
void read_json_scalars(const std::string& text, const std::string& source,
                       std::map<std::string, double>& numbers,
                       std::map<std::string, std::string>& strings);

}  // namespace cavg
