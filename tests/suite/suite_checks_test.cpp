// Suites that cannot mislabel (issue 27): keys the runner sets itself, evaluation keys that cannot
// change an evaluation, values that parse to the same setting, and seeds that are not integers.
#include <gtest/gtest.h>

#include <string>

#include "cavg/common/error.hpp"
#include "cavg/suite/sweep.hpp"

namespace {

const std::string kHead = "scenarios: {ring: ring.yaml}\nmethods: [idm, ppo]\nseeds: 2\n";

// The ConfigError message parse_suite() gives for kHead + `rest`; "" when it parses.
std::string error_of(const std::string& rest) {
  try {
    cavg::suite::parse_suite(kHead + rest, "s.yaml", "/nonexistent");
  } catch (const cavg::ConfigError& e) {
    return e.what();
  }
  return "";
}

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

}  // namespace

TEST(SuiteChecks, RunnerKeysAreRefusedWherever) {
  EXPECT_TRUE(has(error_of("sweep: {key: method.name, values: [ppo, mappo]}\n"),
                  "key 'sweep.key': 'method.name' is set by the sweep itself"));
  EXPECT_TRUE(has(error_of("sweep: {key: seed, values: [1, 2]}\n"),
                  "key 'sweep.key': 'seed' is set by the sweep itself"));
  EXPECT_TRUE(has(error_of("set: {seed: 3}\n"), "key 'set.seed'"));
  EXPECT_TRUE(has(error_of("set: {method.name: ppo}\n"), "key 'set.method.name'"));
  EXPECT_TRUE(has(error_of("eval: {key: seed, values: [1, 2]}\n"), "key 'eval.key'"));
  try {
    cavg::suite::parse_suite(
        "scenarios: {ring: {config: r.yaml, set: {seed: 1}}}\n"
        "methods: [idm]\nseeds: 1\n",
        "s.yaml", "/x");
    FAIL() << "a scenario's set of seed was accepted";
  } catch (const cavg::ConfigError& e) {
    EXPECT_TRUE(has(e.what(), "key 'scenarios.ring.set.seed'")) << e.what();
  }
}

TEST(SuiteChecks, EvalKeysMustChangeTheEvaluation) {
  EXPECT_TRUE(has(error_of("eval: {key: train.lr, values: [0.1, 0.2]}\n"),
                  "'train.lr' has no effect on an evaluation"));
  EXPECT_TRUE(has(error_of("eval: {key: model.heads, values: [1, 2]}\n"), "no effect"));
  EXPECT_TRUE(has(error_of("eval: {key: env.target_speed_mps, values: [5, 6], "
                           "set: {train.episodes: 3}}\n"),
                  "key 'eval.set.train.episodes'"));
  EXPECT_TRUE(has(error_of("eval: {key: env.target_speed_mps, values: [5, 6], "
                           "set: {env.target_speed_mps: 3}}\n"),
                  "is eval.key itself"));
  EXPECT_EQ(
      error_of("eval: {key: env.target_speed_mps, values: [5, 6], set: {eval.episodes: 2}}\n"), "");
}

TEST(SuiteChecks, ValuesThatParseAlikeAreDuplicates) {
  EXPECT_TRUE(has(error_of("sweep: {key: env.target_speed_mps, values: [8.0, 8.00, 8]}\n"),
                  "'8.0' and '8.00' are the same value (8.0)"));
  EXPECT_TRUE(
      has(error_of("eval: {key: eval.automation_on_s, values: [5, 5.0]}\n"), "key 'eval.values'"));
  EXPECT_TRUE(has(error_of("sweep: {key: env.horizon, values: [100, 0]}\n"),
                  "key 'sweep.values': value '0'"));
  EXPECT_TRUE(has(error_of("sweep: {key: env.nope, values: [1, 2]}\n"), "unknown config key"));
  EXPECT_EQ(error_of("sweep: {key: env.target_speed_mps, values: [8, 8.5]}\n"), "");
}

TEST(SuiteChecks, SeedsThatAreNotIntegersNameTheKey) {
  try {
    cavg::suite::parse_suite("scenarios: {ring: r.yaml}\nmethods: [idm]\nseeds: 1.5\n", "s.yaml",
                             "/x");
    FAIL() << "seeds: 1.5 was accepted";
  } catch (const cavg::ConfigError& e) {
    EXPECT_TRUE(has(e.what(), "s.yaml: key 'seeds'")) << e.what();
  }
  try {
    cavg::suite::parse_suite("scenarios: {ring: r.yaml}\nmethods: [idm]\nseeds: [1, 2.5]\n",
                             "s.yaml", "/x");
    FAIL() << "seeds: [1, 2.5] was accepted";
  } catch (const cavg::ConfigError& e) {
    EXPECT_TRUE(has(e.what(), "key 'seeds'")) << e.what();
  }
}
