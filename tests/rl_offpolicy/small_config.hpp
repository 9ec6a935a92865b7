// The small config of the off-policy tests, for the fake env of tests/support/fake_env.hpp
// with offpolicy_settings().
#pragma once

#include "cavg/common/config.hpp"
#include "../support/fake_env.hpp"

namespace cavg::rl::offtest {

using test::FakeEnv;
using test::FakeEnvSettings;
using test::offpolicy_settings;

/// A small off-policy config for the fake env.
inline Config small_config(const std::string& method) {
  Config cfg;
  cfg.source = "offpolicy_test.yaml";
  cfg.seed = 11;
  cfg.method.name = method;
  cfg.model.hidden = 16;
  cfg.train.episodes = 6;
  cfg.train.lr = 3e-3;
  cfg.train.gamma = 0.9;
  cfg.train.off_policy.tau = 0.05;
  cfg.train.off_policy.batch_size = 8;
  cfg.train.off_policy.replay_size = 20;
  cfg.train.off_policy.exploration_std = 0.2;
  cfg.train.off_policy.warm_start_steps = 10;
  // a gradient step per env step (the tests count them)
  cfg.train.off_policy.update_every_steps = 1;
  cfg.train.max_grad_norm = 1.0;
  cfg.train.checkpoint_every = 2;
  cfg.train.reward_scale = 1.0;  // the fake rewards are O(1) already
  cfg.env.sim_step_s = 0.1;
  cfg.env.sims_per_step = 1;
  return cfg;
}

}  // namespace cavg::rl::offtest
