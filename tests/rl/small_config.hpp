// The small config of the rl tests (tiny networks, short training), for the fake env of
// tests/support/fake_env.hpp.
#pragma once

#include "cavg/common/config.hpp"
#include "../support/fake_env.hpp"

namespace cavg::rl::test {

/// A small config for the fake env: tiny networks, short training.
inline Config small_config(const std::string& method) {
  Config cfg;
  cfg.source = "rl_test.yaml";
  cfg.seed = 7;
  cfg.method.name = method;
  cfg.model.hidden = 8;
  cfg.model.heads = 2;
  cfg.model.head_dim = 4;
  cfg.model.init_log_std = -0.5;
  cfg.train.episodes = 6;
  cfg.train.episodes_per_update = 1;
  cfg.train.ppo.epochs = 2;
  cfg.train.ppo.minibatch = 8;
  cfg.train.lr = 3e-3;
  cfg.train.checkpoint_every = 2;
  cfg.env.sim_step_s = 0.1;
  cfg.env.sims_per_step = 1;
  return cfg;
}

}  // namespace cavg::rl::test
