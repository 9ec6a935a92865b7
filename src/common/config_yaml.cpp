// The YAML layer of the config loader: the event-level checks yaml-cpp's node API does not make
// (duplicate keys, non-scalar keys, second documents, tags, quoted numbers, control characters),
// then the node tree.
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cavg/common/error.hpp"
#include "common/config_schema.hpp"

namespace cavg::config_detail {

namespace {

// What yaml-cpp's node API accepts silently but a config must not: a key given twice in one
// mapping (block or flow), a key that is not a scalar (`? [a, b]`), and a second document. The
// event parser reports every node with its mark, so each offence is named with its line.
class StructureCheck : public YAML::EventHandler {
 public:
  explicit StructureCheck(std::string source) : source_(std::move(source)) {}

  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents_ > 1)
      throw ConfigError(at(mark), "",
                        "a second YAML document ('---'); a config is a single document");
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { node(mark, nullptr, false); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { node(mark, nullptr, true); }
  void OnScalar(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t,
                const std::string& value) override {
    const bool is_key = !frames_.empty() && frames_.back().map && frames_.back().expect_key;
    const std::string path = node(mark, &value, false);
    check_scalar(mark, path, tag, value, is_key);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    const std::string path = node(mark, nullptr, true);
    check_collection_tag(mark, path, tag, "tag:yaml.org,2002:seq");
    frames_.push_back({false, true, path, {}, "", 0});
  }
  void OnSequenceEnd() override { frames_.pop_back(); }
  void OnMapStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    const std::string path = node(mark, nullptr, true);
    check_collection_tag(mark, path, tag, "tag:yaml.org,2002:map");
    frames_.push_back({true, true, path, {}, "", 0});
  }
  void OnMapEnd() override { frames_.pop_back(); }

 private:
  struct Frame {
    bool map;
    bool expect_key;   // map: the next node is a key
    std::string path;  // dotted path of this collection
    std::set<std::string> keys;
    std::string key;  // map: the key whose value comes next
    int index;        // sequence: next element index
  };

  std::string at(const YAML::Mark& m) const {
    return m.line >= 0 ? source_ + ":" + std::to_string(m.line + 1) : source_;
  }
  std::string child(const std::string& parent, const std::string& name) const {
    return parent.empty() ? name : parent + "." + name;
  }

  void check_collection_tag(const YAML::Mark& mark, const std::string& path, const std::string& tag,
                            const char* core) const {
    if (tag.empty() || tag == "?" || tag == "!" || tag == core) return;
    throw ConfigError(at(mark), path, "explicit YAML tag '" + tag + "': write the plain value");
  }

  // One spelling per value: no control character (a NUL from "\0" included), no quoted number or
  // boolean, and no explicit tag but the plain scalar type the text already is.
  void check_scalar(const YAML::Mark& mark, const std::string& path, const std::string& tag,
                    const std::string& value, bool is_key) const {
    for (const char ch : value) {
      const auto c = static_cast<unsigned char>(ch);
      if (c < 0x20 || c == 0x7f) {
        char code[8];
        std::snprintf(code, sizeof code, "0x%02x", c);
        throw ConfigError(at(mark), path,
                          std::string("a control character (") + code + ") in a " +
                              (is_key ? "key" : "value") + "; a config holds plain text");
      }
    }
    const std::string plain = plain_type(value);
    if (tag.empty() || tag == "?") return;
    const std::string core = "tag:yaml.org,2002:";
    if (tag == "!" || tag == core + "str") {
      if (is_key || plain == "str") return;
      throw ConfigError(at(mark), path,
                        (tag == "!" ? "a quoted " : "a " + std::string("!!str-tagged ")) + plain +
                            " ('" + value + "'): write it without quotes or tag");
    }
    if (tag == core + plain) return;  // e.g. !!int 100: the type the plain text already has
    throw ConfigError(at(mark), path,
                      "explicit YAML tag '" + tag + "' on '" + value + "': write the plain value");
  }

  // The YAML 1.2 core-schema type of a plain scalar: int, float, bool or str.
  static std::string plain_type(const std::string& v) {
    auto all = [&](std::size_t from, const char* set) {
      return from < v.size() && v.find_first_not_of(set, from) == std::string::npos;
    };
    if (v == "true" || v == "True" || v == "TRUE" || v == "false" || v == "False" || v == "FALSE")
      return "bool";
    const std::size_t sign = !v.empty() && (v[0] == '+' || v[0] == '-') ? 1 : 0;
    if (all(sign, "0123456789")) return "int";
    if (v.rfind("0x", 0) == 0 && all(2, "0123456789abcdefABCDEF")) return "int";
    if (v.rfind("0o", 0) == 0 && all(2, "01234567")) return "int";
    const std::string rest = v.substr(sign);
    if (rest == ".inf" || rest == ".Inf" || rest == ".INF" || v == ".nan" || v == ".NaN" ||
        v == ".NAN")
      return "float";
    char* end = nullptr;
    if (!rest.empty() && (std::isdigit(static_cast<unsigned char>(rest[0])) || rest[0] == '.')) {
      std::strtod(rest.c_str(), &end);
      if (end && *end == '\0' && rest.find_first_of("xXpP") == std::string::npos) return "float";
    }
    return "str";
  }

  // A node starts: checks it as a key when it is one; returns the path of a value node.
  std::string node(const YAML::Mark& mark, const std::string* scalar, bool complex) {
    if (frames_.empty()) return "";
    Frame& f = frames_.back();
    if (!f.map) return f.path + "[" + std::to_string(f.index++) + "]";
    if (f.expect_key) {
      f.expect_key = false;
      if (complex || !scalar) {
        throw ConfigError(at(mark), f.path,
                          complex ? "a key must be a plain name, not a list, mapping or alias"
                                  : "a key must be a plain name, not empty or null");
      }
      const std::string key = child(f.path, *scalar);
      if (!f.keys.insert(*scalar).second) throw ConfigError(at(mark), key, "duplicate key");
      f.key = key;
      return key;
    }
    f.expect_key = true;
    return f.key;
  }

  std::string source_;
  int documents_ = 0;
  std::vector<Frame> frames_;
};

}  // namespace

YAML::Node load_yaml(const std::string& text, const std::string& source) {
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    StructureCheck check(source);
    while (parser.HandleNextDocument(check)) {
    }
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(e.mark.line >= 0 ? source + ":" + std::to_string(e.mark.line + 1) : source,
                      "", "YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source, "", std::string("YAML error: ") + e.what());
  }
}

}  // namespace cavg::config_detail
