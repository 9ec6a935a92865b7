// The helpers the policy classes share and the factory of the one that lives in its own file
// (internal to rl/): policy.cpp holds marl_cavg's and mappo's policies, central_policy.cpp the
// centralised PPO's.
#pragma once

#include <cstdint>
#include <memory>
#include <sstream>
#include <string>

#include "cavg/nn/heads.hpp"
#include "cavg/rl/policies/policy.hpp"

namespace cavg::rl::policies {

constexpr float kHalfLog2Pi = 0.91893853320467274f;  // 0.5 * log(2 pi)

inline nn::GaussianHeadSettings head_settings(const ModelConfig& model, const env::EnvDims& dims,
                                              int action_dim) {
  nn::GaussianHeadSettings s;
  s.action_dim = action_dim;
  s.action_min = dims.action_min;
  s.action_max = dims.action_max;
  s.init_log_std = static_cast<float>(model.init_log_std);
  return s;
}

/// "<method>(agents=..,obs=..,K=..,a=[min,max])": the dimensions part of an architecture string.
inline std::string dims_string(const char* method, const env::EnvDims& d) {
  std::ostringstream os;
  os << method << "(agents=" << d.max_agents << ",obs=" << d.obs_dim << ",K=" << d.neighbor_slots()
     << ",a=[" << d.action_min << "," << d.action_max << "])";
  return os.str();
}

/// MARL-CAVG (method marl_cavg): graph actor and critic, one unit per agent slot.
std::unique_ptr<ActorCritic> make_cavg_policy(const ModelConfig& model, const env::EnvDims& dims,
                                              std::uint64_t seed);
/// MAPPO (method mappo): MLP actor on the local observation, MLP critic on [local, central].
std::unique_ptr<ActorCritic> make_mappo_policy(const ModelConfig& model, const env::EnvDims& dims,
                                               std::uint64_t seed);
/// Centralised single-agent PPO (method ppo): one unit per frame, action_dim = max_agents.
std::unique_ptr<ActorCritic> make_central_policy(const ModelConfig& model,
                                                 const env::EnvDims& dims,
                                                 std::uint64_t seed);

}  // namespace cavg::rl::policies
