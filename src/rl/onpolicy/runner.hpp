// Internal to the rl layer: rollout collection + PPO update of one on-policy run, shared by the
// trainer and the throughput benchmark. Owns the policy, the learner, the buffer and the action
// RNG.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/env/multi_agent_env.hpp"
#include "cavg/rl/policies/policy.hpp"
#include "cavg/rl/onpolicy/ppo.hpp"
#include "cavg/rl/onpolicy/rollout.hpp"
#include "cavg/run/episodes.hpp"

namespace cavg::rl {

class OnPolicyRunner {
 public:
  /// Builds the policy (ConfigError for untrainable methods), the learner and the buffer for
  /// train.episodes_per_update episodes of env.dims().horizon steps. Seeds: parameters from
  /// derive_seed(seed, kInit, 0) (the same on every worker), actions from
  /// derive_seed(seed, kPolicy, 0, rank), minibatches from derive_seed(seed, kMinibatch, 0, rank).
  /// `rank` is the data-parallel worker index (0 for a single process).
  OnPolicyRunner(const Config& cfg, env::MultiAgentEnv& env, int rank = 0);

  /// Clears the buffer and collects episodes [first_episode, first_episode + count) (seeds
  /// derive_seed(seed, kTrainEpisodes, e, rank)). max_steps > 0 truncates episodes there.
  std::vector<run::EpisodeMetrics> collect(int first_episode, int count, int max_steps = 0);
  /// One PPO update on the collected rollout.
  PpoStats update(int update_index);

  ActorCritic& policy() { return *policy_; }
  PpoLearner& learner() { return *learner_; }
  std::mt19937_64& act_rng() { return act_rng_; }
  int rank() const { return rank_; }
  const RolloutBuffer& buffer() const { return *buffer_; }

  // Cumulative timing (s) and counts since construction. sim_s: inside env.reset() and
  // env.step(); reset_s: the env.reset() part of it (warm-up included); sumo_s: inside the traffic
  // simulator's calls during env.step() (env.sim_busy_s(), 0 unless the env's sim timing is on),
  // so env.step()'s own code took sim_s - reset_s - sumo_s. inference_s: act() and the critic's
  // passes, of which only the waits count with 2 threads (they run in the background then).
  double sim_s = 0, reset_s = 0, sumo_s = 0, inference_s = 0, update_s = 0;
  std::int64_t steps = 0, samples = 0;

 private:
  void start_values(int frame, const env::EnvOutput& nx, bool terminal);

  const Config& cfg_;
  env::MultiAgentEnv& env_;
  int rank_;
  std::unique_ptr<ActorCritic> policy_;
  std::unique_ptr<PpoLearner> learner_;
  std::unique_ptr<RolloutBuffer> buffer_;
  std::mt19937_64 act_rng_;
  env::EnvOutput cur_;
  ActOutput act_;
  Eigen::VectorXf applied_, umask_, next_mask_;
  // The background critic job's inputs (copies of s_t and s_(t+1)) and outputs.
  env::EnvOutput job_cur_;
  env::RowMatXf job_next_obs_, job_next_central_;
  Eigen::VectorXf next_alive_, value_, nv_;
};

}  // namespace cavg::rl
