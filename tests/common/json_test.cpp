// cavg/common/json.hpp: the writer's bytes, and the reader (nlohmann-json) on what it writes and
// on text it did not write.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>

#include "cavg/common/error.hpp"
#include "cavg/common/json.hpp"

namespace {

struct Scalars {
  std::map<std::string, double> num;
  std::map<std::string, std::string> str;
};

Scalars read(const std::string& text) {
  Scalars s;
  cavg::read_json_scalars(text, "x/summary.json", s.num, s.str);
  return s;
}

std::string error_of(const std::string& text) {
  try {
    read(text);
  } catch (const cavg::InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(Json, WriterBytesAreFixed) {
  cavg::JsonObject inner;
  inner.set("k", 2);
  cavg::JsonObject o;
  o.set("name", "ring \"v0\"").set("x", 0.1).set("n", 3).set("nan", NAN).set("ok", true);
  o.set("list", std::vector<double>{1.5, 2}).set("inner", inner);
  EXPECT_EQ(o.dump(),
            "{\n  \"name\": \"ring \\\"v0\\\"\",\n  \"x\": 0.1,\n  \"n\": 3,\n  \"nan\": null,\n"
            "  \"ok\": true,\n  \"list\": [1.5, 2],\n  \"inner\": {\n    \"k\": 2\n  }\n}\n");
}

TEST(Json, ReaderReadsBackTheWritersScalars) {
  cavg::JsonObject o;
  o.set("method", "marl_cavg").set("return_mean", -1155.6276836395264).set("episodes", 2);
  o.set("missing", NAN).set("list", std::vector<double>{1, 2});
  const Scalars s = read(o.dump());
  EXPECT_EQ(s.str.at("method"), "marl_cavg");
  EXPECT_EQ(s.num.at("return_mean"), -1155.6276836395264);
  EXPECT_EQ(s.num.at("episodes"), 2);
  EXPECT_TRUE(std::isnan(s.num.at("missing")));
  EXPECT_EQ(s.num.count("list"), 0u);  // arrays are skipped
}

TEST(Json, UnicodeEscapesAreDecodedToUtf8) {
  const Scalars s = read("{\"name\": \"caf\\u00e9 \\u2192 \\\"x\\\"\\n\"}");
  EXPECT_EQ(s.str.at("name"), "caf\xc3\xa9 \xe2\x86\x92 \"x\"\n");
}

TEST(Json, MalformedTextOrANonObjectNamesTheSource) {
  EXPECT_NE(error_of("{\"a\": 1,").find("x/summary.json: malformed JSON at offset"),
            std::string::npos);
  EXPECT_NE(error_of("[1, 2]").find("x/summary.json: malformed JSON: expected an object"),
            std::string::npos);
  EXPECT_EQ(error_of("{\"a\": 1}\n"), "no error");
}
