// The config: scenario defaults, key types and ranges, overrides, the resolved YAML, the keys of
// the interface, the checks across keys and the collected errors (reading files and malformed
// YAML: config_input_test.cpp).
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "config_test_util.hpp"

using cavg::Config;
using cavg::ConfigError;
using cavg::parse_config;
using cavg::config_test::error_of;

TEST(Config, DefaultsFollowTheScenario) {
  const Config ring = parse_config("scenario: {name: ring}", "t");
  EXPECT_EQ(ring.traffic.vehicles, 22);
  EXPECT_EQ(ring.env.horizon, 3000);
  EXPECT_EQ(ring.env.warmup_steps, 750);
  EXPECT_EQ(ring.traffic.max_agents, 4);  // round(0.18 * 22)
  const Config eight = parse_config("scenario: {name: figure_eight}", "t");
  EXPECT_EQ(eight.traffic.vehicles, 14);
  EXPECT_EQ(eight.traffic.max_agents, 7);
  EXPECT_DOUBLE_EQ(eight.env.action_max_mps2, 3.0);
  EXPECT_NEAR(eight.env.target_speed_mps, 25 / 3.6, 1e-12);
  const Config merge = parse_config("scenario: {name: merge}", "t");
  EXPECT_EQ(merge.env.horizon, 600);
  EXPECT_EQ(merge.env.warmup_steps, 3000);
  EXPECT_DOUBLE_EQ(merge.env.w_v, 1.0);
  EXPECT_DOUBLE_EQ(merge.traffic.penetration, 0.25);
}

// scenarios.md section 7: the human vTypes, speed modes and controller of each scenario, and the
// action mode (method.md "Exploration in traffic"); every one a key that a given value beats.
TEST(Config, CalibratedHumansAndActionModePerScenario) {
  using cavg::ActionMode;
  using cavg::HumanController;
  const Config ring = parse_config("scenario: {name: ring}", "t");
  EXPECT_EQ(ring.human.controller, HumanController::kIdm);
  EXPECT_EQ(ring.human.speed_mode, 1);
  EXPECT_EQ(ring.traffic.cav_speed_mode, 1);
  EXPECT_DOUBLE_EQ(ring.human.vtype.min_gap_m, 0.0);
  EXPECT_DOUBLE_EQ(ring.human.vtype.accel_mps2, 1.0);
  EXPECT_DOUBLE_EQ(ring.human.vtype.decel_mps2, 1.5);
  EXPECT_EQ(ring.env.action_mode, ActionMode::kAccel);
  const Config eight = parse_config("scenario: {name: figure_eight}", "t");
  EXPECT_EQ(eight.human.controller, HumanController::kIdm);
  EXPECT_EQ(eight.human.speed_mode, 25);
  EXPECT_EQ(eight.traffic.cav_speed_mode, 1);
  EXPECT_DOUBLE_EQ(eight.human.vtype.min_gap_m, 2.5);
  EXPECT_DOUBLE_EQ(eight.human.vtype.accel_mps2, 1.0);
  EXPECT_EQ(eight.env.action_mode, ActionMode::kIdmResidual);
  EXPECT_DOUBLE_EQ(eight.env.residual_time_headway_s, 0.5);
  EXPECT_DOUBLE_EQ(eight.env.residual_v0_mps, 0.0);  // the human's v0
  EXPECT_DOUBLE_EQ(eight.model.init_log_std, -1.6);
  EXPECT_DOUBLE_EQ(eight.train.lr, 1e-4);
  const Config eight_given = parse_config(
      "scenario: {name: figure_eight}\nenv: {action_mode: accel}\ntrain: {lr: 0.0003}\n", "t");
  EXPECT_EQ(eight_given.env.action_mode, ActionMode::kAccel);
  EXPECT_DOUBLE_EQ(eight_given.train.lr, 3e-4);
  EXPECT_DOUBLE_EQ(ring.train.lr, 3e-4);
  EXPECT_DOUBLE_EQ(ring.env.residual_time_headway_s, 0.0);
  const Config merge = parse_config("scenario: {name: merge}", "t");
  EXPECT_EQ(merge.human.controller, HumanController::kSumo);
  EXPECT_EQ(merge.human.speed_mode, 9);
  EXPECT_EQ(merge.traffic.cav_speed_mode, 9);
  EXPECT_DOUBLE_EQ(merge.human.vtype.accel_mps2, 2.6);
  EXPECT_DOUBLE_EQ(merge.human.vtype.decel_mps2, 4.5);
  EXPECT_DOUBLE_EQ(merge.human.vtype.min_gap_m, 2.5);
  EXPECT_DOUBLE_EQ(merge.human.vtype.speed_dev, 0.1);
  EXPECT_EQ(merge.env.action_mode, ActionMode::kIdmResidual);
  EXPECT_DOUBLE_EQ(merge.env.residual_a_max_mps2, 1.5);
  EXPECT_DOUBLE_EQ(eight.env.residual_a_max_mps2, 0.0);  // the human's a
  const Config given = parse_config(
      "scenario: {name: merge}\nhuman: {controller: idm, vtype: {accel_mps2: 1.0}}\n"
      "env: {action_mode: accel}\n",
      "t");
  EXPECT_EQ(given.human.controller, HumanController::kIdm);
  EXPECT_DOUBLE_EQ(given.human.vtype.accel_mps2, 1.0);
  EXPECT_DOUBLE_EQ(given.human.vtype.decel_mps2, 4.5);
  EXPECT_EQ(given.env.action_mode, ActionMode::kAccel);
  EXPECT_NE(error_of("human: {controller: flow}").find("human.controller"), std::string::npos);
  EXPECT_NE(error_of("human: {vtype: {car_follow_model: W99}}").find("human.vtype.car_follow_model"),
            std::string::npos);
  EXPECT_NE(error_of("train: {noise_anticorrelation: 1.0}").find("train.noise_anticorrelation"),
            std::string::npos);
  EXPECT_NE(error_of("human: {speed_mode: 64}").find("human.speed_mode"), std::string::npos);
}

// MADDPG's shared actor sees every agent slot of each sampled frame, so its gradient step
// defaults to 64 frames (1024 actor rows with 16 CAVs); DDPG's joint actor keeps 256 frames, and
// a batch the config gives is kept.
TEST(Config, MaddpgBatchDefaultsTo64FramesOthersTo256) {
  for (const char* scen : {"ring", "figure_eight", "merge"}) {
    const std::string s = std::string("scenario: {name: ") + scen + "}\n";
    EXPECT_EQ(parse_config(s + "method: {name: maddpg}", "t").train.off_policy.batch_size, 64)
        << scen;
    EXPECT_EQ(parse_config(s + "method: {name: ddpg}", "t").train.off_policy.batch_size, 256)
        << scen;
    EXPECT_EQ(parse_config(s + "method: {name: maddpg}\ntrain: {batch_size: 256}", "t")
                  .train.off_policy.batch_size,
              256)
        << scen;
  }
}

TEST(Config, GivenValuesBeatScenarioDefaults) {
  const Config c = parse_config("scenario: {name: merge}\nenv: {horizon: 50}\n", "t");
  EXPECT_EQ(c.env.horizon, 50);
}

TEST(Config, RingLengthScalarOrRange) {
  Config c = parse_config("scenario: {ring: {length_m: 250}}", "t");
  EXPECT_FALSE(c.scenario.ring.length_is_range());
  EXPECT_DOUBLE_EQ(c.scenario.ring.length_min_m, 250);
  c = parse_config("scenario: {ring: {length_m: [220, 270]}}", "t");
  EXPECT_TRUE(c.scenario.ring.length_is_range());
  EXPECT_DOUBLE_EQ(c.scenario.ring.length_max_m, 270);
  EXPECT_NE(error_of("scenario: {ring: {length_m: [270, 220]}}").find("max < min"),
            std::string::npos);
}

TEST(Config, UnknownKeyIsNamedWithLine) {
  const std::string e = error_of("seed: 1\nenv:\n  horizonn: 5\n");
  EXPECT_NE(e.find("test.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("'env.horizonn'"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
}

TEST(Config, WrongTypeIsNamed) {
  std::string e = error_of("env: {horizon: lots}");
  EXPECT_NE(e.find("'env.horizon'"), std::string::npos) << e;
  EXPECT_NE(e.find("expected an integer"), std::string::npos) << e;
  e = error_of("env: {horizon: 2.5}");
  EXPECT_NE(e.find("expected an integer"), std::string::npos) << e;
  e = error_of("graph: {adjacency: sideways}");
  EXPECT_NE(e.find("allowed: both, position, velocity"), std::string::npos) << e;
  e = error_of("env: {target_speed_mps: [1, 2]}");
  EXPECT_NE(e.find("expected a number"), std::string::npos) << e;
  e = error_of("env: 3");
  EXPECT_NE(e.find("expected a mapping"), std::string::npos) << e;
}

TEST(Config, OutOfRangeIsNamed) {
  const std::string e = error_of("traffic: {penetration: 1.5}");
  EXPECT_NE(e.find("'traffic.penetration'"), std::string::npos) << e;
  EXPECT_NE(e.find("out of range [0.0, 1.0]"), std::string::npos) << e;
  EXPECT_NE(error_of("env: {action_min_mps2: 0, action_max_mps2: 0}").find("env.action_min"),
            std::string::npos);
}

TEST(Config, RewardWaitingAtZeroIsTheMergesOnly) {
  // The default scenario is the ring: nothing waits to enter a closed network.
  const std::string e = error_of("env: {reward_waiting_at_zero: true}");
  EXPECT_NE(e.find("env.reward_waiting_at_zero"), std::string::npos) << e;
  EXPECT_NE(e.find("merge's reward only"), std::string::npos) << e;
  const Config c = parse_config("scenario: {name: merge}\nenv: {reward_waiting_at_zero: true}", "t");
  EXPECT_TRUE(c.env.reward_waiting_at_zero);
  EXPECT_FALSE(parse_config("scenario: {name: merge}", "t").env.reward_waiting_at_zero);
}

TEST(Config, OverridesAreValidatedLikeTheFile) {
  const Config c = parse_config("seed: 1", "t", {"scenario.ring.length_m=[220, 270]", "seed=7",
                                                 "graph.adjacency=position"});
  EXPECT_EQ(c.seed, 7u);
  EXPECT_TRUE(c.scenario.ring.length_is_range());
  EXPECT_EQ(c.graph.adjacency, cavg::AdjacencyMode::kPosition);
  std::string e = error_of("", {"nope.key=1"});
  EXPECT_NE(e.find("--set: key 'nope.key': unknown key"), std::string::npos) << e;
  e = error_of("", {"env.horizon=-3"});
  EXPECT_NE(e.find("--set: key 'env.horizon'"), std::string::npos) << e;
  e = error_of("", {"env.horizon"});
  EXPECT_NE(e.find("expected key=value"), std::string::npos) << e;
}

TEST(Config, ResolvedYamlRoundTrips) {
  const Config a = parse_config("scenario: {name: merge}\nenv: {target_speed_mps: 8.3333}\n", "t",
                                {"seed=42", "sumo.netconvert=\"my netconvert\""});
  const std::string text = cavg::to_yaml(a);
  const Config b = parse_config(text, "resolved");
  EXPECT_EQ(text, cavg::to_yaml(b));
  EXPECT_EQ(cavg::config_hash(a), cavg::config_hash(b));
  EXPECT_EQ(b.sumo.netconvert, "my netconvert");
  EXPECT_EQ(b.seed, 42u);
  // Every schema key appears in the resolved text, except the keys of another scenario (the
  // sumo scenario's own keys).
  const auto& own = cavg::find_scenario_config("sumo")->own_keys;
  for (const auto& k : cavg::config_keys()) {
    const std::string leaf = k.substr(k.rfind('.') + 1);
    const bool sumo_own = std::find(own.begin(), own.end(), k) != own.end();
    const std::string lines = "\n" + text;
    EXPECT_EQ(lines.find("\n" + leaf + ":") == std::string::npos &&
                  lines.find(" " + leaf + ":") == std::string::npos,
              sumo_own)
        << k;
  }
  const Config c = parse_config(text, "resolved", {"seed=43"});
  EXPECT_NE(cavg::config_hash(a), cavg::config_hash(c));
  // A user's scenario lists its own keys too, and round-trips (its paths made absolute once).
  const Config u = parse_config(
      "scenario: {name: sumo, sumo: {net: /n.net.xml, routes: [/r.rou.xml]}}\n"
      "traffic: {cav_vtypes: [car, bus]}\nenv: {lookahead_m: 150}\n",
      "t");
  const std::string ut = cavg::to_yaml(u);
  for (const auto& k : own) EXPECT_NE(ut.find(k.substr(k.rfind('.') + 1) + ":"), std::string::npos) << k;
  const Config u2 = parse_config(ut, "resolved");
  EXPECT_EQ(ut, cavg::to_yaml(u2));
  EXPECT_EQ(u2.traffic.cav_vtypes, (std::vector<std::string>{"car", "bus"}));
  EXPECT_EQ(u2.scenario.sumo.routes, (std::vector<std::string>{"/r.rou.xml"}));
  EXPECT_EQ(u2.env.lookahead_m, 150.0);
}

TEST(Config, EveryInterfaceKeyTakesAnOverride) {
  // The keys interface.md promises, each with a valid value.
  const std::vector<std::pair<std::string, std::string>> keys = {
      {"seed", "9"},
      {"scenario.name", "figure_eight"},
      {"scenario.ring.length_m", "[220, 270]"},
      {"scenario.figure_eight.radius_m", "35"},
      {"scenario.figure_eight.lanes", "2"},
      {"scenario.merge.inflow_vph", "1500"},
      {"scenario.merge.ramp_inflow_vph", "200"},
      {"traffic.vehicles", "20"},
      {"traffic.penetration", "0.5"},
      {"human.noise_std", "0.1"},
      {"env.horizon", "77"},
      {"env.warmup_steps", "5"},
      {"env.sim_step_s", "0.2"},
      {"env.target_speed_mps", "5.5"},
      {"graph.scan_scale_m", "30"},
      {"graph.max_neighbors", "3"},
      {"graph.adjacency", "velocity"},
      {"graph.length_scale_m", "6"},
      {"model.heads", "4"},
      {"method.name", "mappo"},
      {"train.episodes", "12"},
      {"eval.episodes", "2"},
      {"eval.automation_on_s", "3"},
  };
  std::vector<std::string> over;
  for (const auto& [k, v] : keys) over.push_back(k + "=" + v);
  const Config c = parse_config("", "t", over);
  EXPECT_EQ(c.seed, 9u);
  EXPECT_EQ(c.scenario.name, "figure_eight");
  EXPECT_DOUBLE_EQ(c.scenario.ring.length_max_m, 270);
  EXPECT_DOUBLE_EQ(c.scenario.figure_eight.radius_m, 35);
  EXPECT_EQ(c.scenario.figure_eight.lanes, 2);
  EXPECT_DOUBLE_EQ(c.scenario.merge.inflow_vph, 1500);
  EXPECT_DOUBLE_EQ(c.scenario.merge.ramp_inflow_vph, 200);
  EXPECT_EQ(c.traffic.vehicles, 20);
  EXPECT_DOUBLE_EQ(c.traffic.penetration, 0.5);
  EXPECT_DOUBLE_EQ(c.human.noise_std, 0.1);
  EXPECT_EQ(c.env.horizon, 77);
  EXPECT_EQ(c.env.warmup_steps, 5);
  EXPECT_DOUBLE_EQ(c.env.sim_step_s, 0.2);
  EXPECT_DOUBLE_EQ(c.env.target_speed_mps, 5.5);
  EXPECT_DOUBLE_EQ(c.graph.scan_scale_m, 30);
  EXPECT_EQ(c.graph.max_neighbors, 3);
  EXPECT_EQ(c.graph.adjacency, cavg::AdjacencyMode::kVelocity);
  EXPECT_DOUBLE_EQ(c.graph.length_scale_m, 6);
  EXPECT_EQ(c.model.heads, 4);
  EXPECT_EQ(c.method.name, "mappo");
  EXPECT_EQ(c.train.episodes, 12);
  EXPECT_EQ(c.eval.episodes, 2);
  EXPECT_DOUBLE_EQ(c.eval.automation_on_s, 3);
  // And each of them is validated: a bad value names the key.
  for (const auto& [k, v] : keys) {
    if (k == "scenario.name" || k == "method.name" || k == "graph.adjacency") continue;
    const std::string e = error_of("", {k + "=not-a-number"});
    EXPECT_NE(e.find("'" + k + "'"), std::string::npos) << k << ": " << e;
  }
}
// D5: a target speed of 0 passed validation and produced NaN at the first update.
TEST(Config, TargetSpeedMustBePositive) {
  EXPECT_NE(error_of("env: {target_speed_mps: 0}\n").find("test.yaml:1: key 'env.target_speed_mps'"),
            std::string::npos);
  EXPECT_NE(error_of("", {"env.target_speed_mps=0"}).find("out of range (0.0, 100.0]"),
            std::string::npos);
  EXPECT_EQ(error_of("env: {target_speed_mps: 0.01}\n"), "");
}

// The training settings' ranges are checked here only (the trainers do not check them again).
TEST(Config, TrainRangesAreTheSchemas) {
  for (const char* set : {"train.tau=0", "train.tau=1.5", "train.batch_size=0",
                          "train.replay_size=0", "train.warm_start_steps=-1", "train.episodes=0",
                          "train.episodes_per_update=0", "train.update_every_steps=0"}) {
    const std::string key = std::string(set).substr(0, std::string(set).find('='));
    const std::string e = error_of("method: {name: ddpg}\n", {set});
    EXPECT_NE(e.find("'" + key + "'"), std::string::npos) << set << ": " << e;
    EXPECT_NE(e.find("out of range"), std::string::npos) << set << ": " << e;
  }
  EXPECT_NE(error_of("", {"train.tau=0"}).find("out of range (0.0, 1.0]"), std::string::npos);
  EXPECT_EQ(error_of("method: {name: ddpg}\n", {"train.tau=1", "train.warm_start_steps=0"}), "");
}

// D6: training with no CAV "succeeded" with all-zero losses.
TEST(Config, TrainingNeedsAnAgent) {
  auto train_error = [](const std::string& yaml) -> std::string {
    try {
      cavg::validate_for_training(parse_config(yaml, "t.yaml"));
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(train_error("traffic: {penetration: 0}\n").find("t.yaml: key 'traffic.penetration'"),
            std::string::npos);
  EXPECT_NE(train_error("traffic: {penetration: 0.02}\n").find("rounds to 0"), std::string::npos);
  EXPECT_NE(train_error("scenario: {name: merge}\ntraffic: {penetration: 0}\n")
                .find("'traffic.penetration'"),
            std::string::npos);
  EXPECT_NE(train_error("scenario: {name: merge, merge: {inflow_vph: 0}}\n")
                .find("'scenario.merge.inflow_vph'"),
            std::string::npos);
  EXPECT_EQ(train_error("traffic: {penetration: 0.05}\n"), "");  // 1.1 -> 1 CAV
  EXPECT_EQ(train_error("scenario: {name: merge}\n"), "");
}
// Every key-level error of a file and its overrides is reported at once, in one line, the first
// one first (as it was alone), each naming its place and key.
TEST(Config, ValidationCollectsEveryErrorBeforeReporting) {
  const std::string text =
      "scenario: {name: ring}\nenv:\n  horizn: 10\n  horizon: -5\ntrain:\n  lr: fast\nbogus: 1\n";
  try {
    parse_config(text, "multi.yaml", {"seed=x", "nope.key=1"});
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    EXPECT_EQ(m.rfind("multi.yaml:3: key 'env.horizn': unknown key", 0), 0u) << m;
    EXPECT_EQ(e.key(), "env.horizn");
    EXPECT_NE(m.find("and 5 more:"), std::string::npos) << m;
    for (const char* part : {"multi.yaml:7: key 'bogus': unknown key", "key 'env.horizon'",
                             "key 'train.lr'", "--set: key 'nope.key': unknown key",
                             "key 'seed'"})
      EXPECT_NE(m.find(part), std::string::npos) << part << " in: " << m;
  }
  // One error alone reads exactly as before.
  try {
    parse_config("env: {horizn: 10}\n", "one.yaml");
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "one.yaml:1: key 'env.horizn': unknown key");
  }
}
