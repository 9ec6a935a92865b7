// One spelling per key and value (issue 27): a dotted key beside a nested one, an empty config,
// quoted numbers, explicit tags, control characters, a repeated --set; the canonical value of a
// key and the merge of overrides the sweep relies on.
#include <gtest/gtest.h>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "config_test_util.hpp"

using cavg::config_test::error_of;

namespace {

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

}  // namespace

TEST(Spelling, DottedKeyBesideNestedIsADuplicate) {
  const std::string e = error_of("scenario: {name: ring}\nenv.horizon: 120\nenv: {horizon: 100}\n");
  EXPECT_TRUE(has(e, "test.yaml:3: key 'env.horizon': duplicate key")) << e;
  EXPECT_TRUE(has(e, "also given at test.yaml:2")) << e;
  // A dotted section beside the nested one, and the order reversed.
  EXPECT_TRUE(has(error_of("scenario.ring: {length_m: 230}\nscenario: {ring: {length_m: 240}}\n"),
                  "key 'scenario.ring.length_m': duplicate key"));
  EXPECT_TRUE(has(error_of("env: {horizon: 100}\nenv.horizon: 120\n"), "duplicate key"));
  // Each spelling alone is fine, and gives the same config.
  EXPECT_EQ(cavg::parse_config("env.horizon: 120\n", "t").env.horizon, 120);
  EXPECT_EQ(cavg::parse_config("env: {horizon: 120}\n", "t").env.horizon, 120);
}

TEST(Spelling, AnEmptyConfigIsAnError) {
  for (const char* text : {"", "# a comment only\n", "~\n", "{}\n"})
    EXPECT_TRUE(has(error_of(text), "test.yaml: empty config (no key)")) << text;
  // An empty file with an override states something: allowed.
  EXPECT_EQ(error_of("", {"seed=3"}), "");
}

TEST(Spelling, QuotedNumbersAndTagsAreErrors) {
  EXPECT_TRUE(
      has(error_of("env: {horizon: \"100\"}\n"), "key 'env.horizon': a quoted int ('100')"));
  EXPECT_TRUE(has(error_of("train: {lr: '0.001'}\n"), "a quoted float"));
  EXPECT_TRUE(has(error_of("env: {cav_relative_features: \"true\"}\n"), "a quoted bool"));
  EXPECT_TRUE(has(error_of("env: {horizon: !!str 100}\n"), "a !!str-tagged int"));
  EXPECT_TRUE(
      has(error_of("env: {horizon: !python/object 100}\n"), "explicit YAML tag '!python/object'"));
  EXPECT_TRUE(has(error_of("env: {horizon: !!float 100}\n"), "explicit YAML tag"));
  EXPECT_TRUE(has(error_of("env: !!python/dict {horizon: 100}\n"), "explicit YAML tag"));
  // The tag of the type the plain text already is, quoted text and quoted keys are fine.
  EXPECT_EQ(error_of("env: {horizon: !!int 100}\n"), "");
  EXPECT_EQ(error_of("scenario: {name: \"ring\"}\nsumo: {netconvert: 'netconvert'}\n"), "");
  EXPECT_EQ(error_of("\"seed\": 4\n"), "");
  EXPECT_EQ(error_of("sumo: {network_dir: \"\"}\n"), "");
}

TEST(Spelling, ControlCharactersInStringsAreErrors) {
  EXPECT_TRUE(has(error_of("sumo: {netconvert: \"netconvert\\0\"}\n"),
                  "key 'sumo.netconvert': a control character (0x00)"));
  EXPECT_TRUE(has(error_of("sumo: {network_dir: \"a\\x1bb\"}\n"), "a control character (0x1b)"));
  EXPECT_TRUE(has(error_of("sumo: {netconvert: \"a\\tb\"}\n"), "a control character (0x09)"));
}

TEST(Spelling, RepeatedSetIsAnError) {
  EXPECT_TRUE(has(error_of("seed: 1\n", {"seed=2", "seed=3"}), "key 'seed': given twice"));
  EXPECT_EQ(error_of("seed: 1\n", {"seed=2", "env.horizon=50"}), "");
}

TEST(Spelling, CanonicalValuesAndMergedOverrides) {
  EXPECT_EQ(cavg::canonical_value("env.target_speed_mps", "8.00"),
            cavg::canonical_value("env.target_speed_mps", "8"));
  EXPECT_NE(cavg::canonical_value("env.target_speed_mps", "8.01"),
            cavg::canonical_value("env.target_speed_mps", "8"));
  EXPECT_THROW(cavg::canonical_value("env.horizon", "0"), cavg::ConfigError);
  EXPECT_THROW(cavg::canonical_value("env.nope", "1"), cavg::ConfigError);
  const std::vector<std::string> merged =
      cavg::merge_overrides({"eval.episodes=3", "seed=1", "eval.episodes=5"});
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_EQ(merged[0], "eval.episodes=5");
  EXPECT_EQ(merged[1], "seed=1");
  // The merged list configures what the list itself does (the later override wins).
  const auto a = cavg::parse_config("seed: 1\n", "t", {"eval.episodes=3"});
  EXPECT_EQ(cavg::parse_config("seed: 1\n", "t", merged).eval.episodes, 5);
  EXPECT_EQ(a.eval.episodes, 3);
}
