// Helpers of the off-policy learner tests (learner_test.cpp, gradients_test.cpp): small learner
// settings and a hand-made replay batch with dead slots and a terminal row.
#pragma once

#include <cstdint>
#include <random>

#include <string>

#include "cavg/rl/offpolicy/ddpg.hpp"
#include "cavg/rl/methods.hpp"
#include "cavg/rl/offpolicy/replay.hpp"

namespace cavg::rl::offtest {

/// A small learner: 3 agent slots of 2 features, 8 hidden units, actions in [-2, 1].
/// `method` (ddpg, maddpg) names the actor part, taken from its method registry entry.
inline OffPolicySettings small_settings(const std::string& method) {
  Config cfg;
  cfg.method.name = method;
  OffPolicySettings s;
  s.name = method;
  s.actor = method_entry(cfg).off_policy.actor;
  s.max_agents = 3;
  s.obs_dim = 2;
  s.hidden = 8;
  s.action_min = -2.0f;
  s.action_max = 1.0f;
  s.gamma = 0.9;
  s.tau = 0.25;
  s.lr = 1e-2;
  s.max_grad_norm = 0.0;
  return s;
}

/// A batch of B transitions with random features; slot 1 is dead in rows 1 and 3, slot 2 dead
/// in row 2 and at the next step of rows 0 and 3, row 3 terminal. Dead entries are zero, as the
/// replay stores them, except the dead actions, which hold garbage the networks must ignore.
inline ReplayBatch make_batch(int b, int a, int d, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto rnd = [&](nn::Mat& m, int rows, int cols) {
    m.resize(rows, cols);
    for (int i = 0; i < m.size(); ++i) m.data()[i] = 2.0f * nn::uniform01(rng) - 1.0f;
  };
  ReplayBatch batch;
  batch.max_agents = a;
  batch.obs_dim = d;
  rnd(batch.obs, b, a * d);
  rnd(batch.next_obs, b, a * d);
  rnd(batch.actions, b, a);
  rnd(batch.reward, b, 1);
  batch.alive.setOnes(b, a);
  batch.next_alive.setOnes(b, a);
  batch.terminal.setZero(b, 1);
  auto kill = [&](nn::Mat& alive, nn::Mat& obs, int row, int slot) {
    alive(row, slot) = 0.0f;
    obs.block(row, slot * d, 1, d).setZero();
  };
  kill(batch.alive, batch.obs, 1, 1);
  kill(batch.alive, batch.obs, 3, 1);
  kill(batch.alive, batch.obs, 2, 2);
  kill(batch.next_alive, batch.next_obs, 0, 2);
  kill(batch.next_alive, batch.next_obs, 3, 2);
  batch.terminal(3, 0) = 1.0f;
  return batch;
}

}  // namespace cavg::rl::offtest
