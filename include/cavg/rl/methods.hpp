// The open registry of methods: each entry is its config half (MethodConfigEntry: name, family,
// whether it trains, the train.* section it reads, its defaults; what config parsing knows) plus
// the factories of the rl layer: the on-policy actor-critic, the off-policy parts (actor and
// exploration), the training algorithm of the loop, and how a trained run's policy is loaded.
// Every layer asks the registry rather than branching on a method's name; `cavg methods --json`
// prints it for the tools.
//
// Built-in entries: idm (a fixed controller: it does not train), ppo, mappo, marl_cavg (the PPO
// family), ddpg and maddpg (the off-policy family: the same learner with a joint or a shared
// actor). Adding one is one register_method() call (tests/cli/test_method_test.cpp registers a
// test-only method that way): an on-policy entry needs only its policy factory, an off-policy one
// its parts; register_method() fills in the family's algorithm and loader.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/env/multi_agent_env.hpp"
#include "cavg/rl/offpolicy/ddpg.hpp"
#include "cavg/rl/policies/policy.hpp"
#include "cavg/rl/onpolicy/trainer.hpp"
#include "cavg/run/episodes.hpp"

namespace cavg::rl {

class TrainingAlgorithm;

struct MethodEntry {
  MethodConfigEntry config;  ///< name, family, trains, section, defaults (to config parsing)
  /// On-policy: the actor-critic of `model` for `dims`, parameters from `init_seed`
  /// (make_policy() calls it). Empty for the other families.
  std::function<std::unique_ptr<ActorCritic>(const ModelConfig& model, const env::EnvDims& dims,
                                             std::uint64_t init_seed)>
      policy;
  /// Off-policy: the learner's parts (empty for the other families).
  OffPolicyParts off_policy;
  /// The training loop's algorithm for this method (the family's when empty).
  std::function<std::unique_ptr<TrainingAlgorithm>(const Config& cfg, env::MultiAgentEnv& env,
                                                   GradientReducer* reducer)>
      algorithm;
  /// The deterministic policy of a trained run (the family's loader when empty).
  std::function<run::PolicyFn(const std::string& run_dir, const Config& cfg,
                              const env::EnvDims& dims)>
      load;
};

/// Adds `entry` (replacing one of the same name) and its config half to config parsing, with the
/// family's algorithm and loader where it gives none; returns true (so that a file can register
/// an entry in a static initialiser).
bool register_method(MethodEntry entry);
/// The entry of cfg.method.name; ConfigError naming method.name when none is registered.
const MethodEntry& method_entry(const Config& cfg);
/// Every registered entry, built-ins first, in registration order.
std::vector<const MethodEntry*> registered_methods();
/// The entry of cfg.method.name when it trains; ConfigError naming method.name for one that does
/// not (idm).
const MethodEntry& training_method(const Config& cfg);
/// Trains cfg.method.name with its entry's algorithm in the one training loop (train() and
/// train_off_policy() of trainer.hpp and ddpg.hpp are this for their families).
TrainResult train_method(const Config& cfg, env::MultiAgentEnv& env, const TrainOptions& options);
/// The registry as JSON (`cavg methods --json`): {"methods": [{"name", "family", "trains",
/// "section"}, ...]} in registration order.
std::string methods_json();

}  // namespace cavg::rl
