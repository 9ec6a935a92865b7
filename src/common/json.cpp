#include "cavg/common/json.hpp"

#include <charconv>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "cavg/common/error.hpp"

namespace cavg {

namespace {

std::string number_text(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, res.ptr);
}

}  // namespace

std::string json_escape(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", c);
          out += buf;
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  return out + "\"";
}

JsonObject& JsonObject::set(const std::string& key, double v) {
  items_.emplace_back(key, number_text(v));
  return *this;
}
JsonObject& JsonObject::set(const std::string& key, long long v) {
  items_.emplace_back(key, std::to_string(v));
  return *this;
}
JsonObject& JsonObject::set(const std::string& key, const std::string& v) {
  items_.emplace_back(key, json_escape(v));
  return *this;
}
JsonObject& JsonObject::set(const std::string& key, bool v) {
  items_.emplace_back(key, v ? "true" : "false");
  return *this;
}
JsonObject& JsonObject::set(const std::string& key, const std::vector<double>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + number_text(v[i]);
  items_.emplace_back(key, s + "]");
  return *this;
}
JsonObject& JsonObject::set(const std::string& key, const JsonObject& v) {
  std::string inner = v.dump(2);
  inner.pop_back();  // trailing newline
  items_.emplace_back(key, inner);
  return *this;
}

std::string JsonObject::dump(int indent) const {
  const std::string pad(indent, ' ');
  std::string out = "{\n";
  for (size_t i = 0; i < items_.size(); ++i) {
    std::string value = items_[i].second;
    // Re-indent nested objects.
    for (size_t p = value.find('\n'); p != std::string::npos; p = value.find('\n', p + 1))
      value.insert(p + 1, pad);
    out += pad + "  " + json_escape(items_[i].first) + ": " + value;
    out += (i + 1 < items_.size()) ? ",\n" : "\n";
  }
  return out + pad + "}\n";
}

void read_json_scalars(const std::string& text, const std::string& source,
                       std::map<std::string, double>& numbers,
                       std::map<std::string, std::string>& strings) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.what() is "[json.exception.parse_error.101] parse error at line 1, column 9: ...".
    const std::string what = e.what();
    const std::size_t at = what.find("] ");
    throw InputError(source + ": malformed JSON at offset " + std::to_string(e.byte) + ": " +
                     (at == std::string::npos ? what : what.substr(at + 2)));
  }
  if (!doc.is_object()) throw InputError(source + ": malformed JSON: expected an object");
  for (const auto& [key, value] : doc.items()) {
    if (value.is_number())
      numbers[key] = value.get<double>();
    else if (value.is_boolean())
      numbers[key] = value.get<bool>() ? 1.0 : 0.0;
    else if (value.is_null())
      numbers[key] = std::numeric_limits<double>::quiet_NaN();
    else if (value.is_string())
      strings[key] = value.get<std::string>();
    // nested objects and arrays are skipped
  }
}

}  // namespace cavg
