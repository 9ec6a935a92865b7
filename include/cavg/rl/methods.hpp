// The registry of the trainable methods: for each, its training loop and how a trained run's
// policy is loaded for evaluation. The CLI picks a method here rather than branching on its
// family.
#pragma once

#include <string>

#include "cavg/common/config.hpp"
#include "cavg/env/multi_agent_env.hpp"
#include "cavg/rl/trainer.hpp"
#include "cavg/run/episodes.hpp"

namespace cavg::rl {

struct TrainingMethod {
  MethodName name;
  bool off_policy;  ///< ddpg family (replay, one episode per update) rather than the PPO family
  /// Trains the method (train() or train_off_policy()).
  TrainResult (*train)(const Config& cfg, env::MultiAgentEnv& env, const TrainOptions& options);
  /// The deterministic policy of a trained run (load_policy() or load_off_policy()).
  run::PolicyFn (*load)(const std::string& run_dir, const Config& cfg, const env::EnvDims& dims);
};

/// The entry of cfg.method.name; ConfigError naming method.name for idm, which does not train.
const TrainingMethod& training_method(const Config& cfg);

}  // namespace cavg::rl
