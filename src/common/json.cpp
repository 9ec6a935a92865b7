#include "cavg/common/json.hpp"

#include <charconv>
#include <cmath>
#include <limits>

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

namespace {

class Reader {
 public:
  Reader(const std::string& t, const std::string& src) : t_(t), src_(src) {}
  void fail(const std::string& what) const {
    throw InputError(src_ + ": malformed JSON at offset " + std::to_string(i_) + ": " + what);
  }
  void ws() {
    while (i_ < t_.size() && std::isspace(static_cast<unsigned char>(t_[i_]))) ++i_;
  }
  bool eat(char c) {
    ws();
    if (i_ < t_.size() && t_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  std::string str() {
    if (!eat('"')) fail("expected a string");
    std::string out;
    while (i_ < t_.size() && t_[i_] != '"') {
      if (t_[i_] == '\\' && i_ + 1 < t_.size()) {
        const char e = t_[++i_];
        out += e == 'n' ? '\n' : e == 't' ? '\t' : e == 'r' ? '\r' : e;
        if (e == 'u') {
          out.pop_back();
          i_ += 4;
          out += '?';
        }
        ++i_;
      } else {
        out += t_[i_++];
      }
    }
    if (i_ >= t_.size()) fail("unterminated string");
    ++i_;
    return out;
  }
  // Parses any value; fills number or string when scalar. Returns 0 number,1 string,2 other.
  int value(double& num, std::string& s) {
    ws();
    if (i_ >= t_.size()) fail("unexpected end");
    const char c = t_[i_];
    if (c == '"') {
      s = str();
      return 1;
    }
    if (c == '{' || c == '[') {
      const char close = c == '{' ? '}' : ']';
      ++i_;
      if (eat(close)) return 2;
      do {
        double d;
        std::string x;
        if (close == '}') {
          str();
          if (!eat(':')) fail("expected ':'");
        }
        value(d, x);
      } while (eat(','));
      if (!eat(close)) fail(std::string("expected '") + close + "'");
      return 2;
    }
    if (t_.compare(i_, 4, "null") == 0) {
      i_ += 4;
      num = std::numeric_limits<double>::quiet_NaN();
      return 0;
    }
    if (t_.compare(i_, 4, "true") == 0) {
      i_ += 4;
      num = 1;
      return 0;
    }
    if (t_.compare(i_, 5, "false") == 0) {
      i_ += 5;
      num = 0;
      return 0;
    }
    auto res = std::from_chars(t_.data() + i_, t_.data() + t_.size(), num);
    if (res.ec != std::errc()) fail("expected a value");
    i_ = res.ptr - t_.data();
    return 0;
  }
  size_t i_ = 0;

 private:
  const std::string& t_;
  const std::string& src_;
};

}  // namespace

void read_json_scalars(const std::string& text, const std::string& source,
                       std::map<std::string, double>& numbers,
                       std::map<std::string, std::string>& strings) {
  Reader r(text, source);
  if (!r.eat('{')) r.fail("expected '{'");
  if (r.eat('}')) return;
  do {
    const std::string key = r.str();
    if (!r.eat(':')) r.fail("expected ':'");
    double num = 0;
    std::string s;
    const int kind = r.value(num, s);
    if (kind == 0) numbers[key] = num;
    if (kind == 1) strings[key] = s;
  } while (r.eat(','));
  if (!r.eat('}')) r.fail("expected '}'");
}

}  // namespace cavg
