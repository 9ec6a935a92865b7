// The off-policy family (ddpg, maddpg) as an algorithm of the training loop (internal to rl/):
// the learner (actor part, critic, targets), the replay and the exploration part, composed from
// the method's registry entry (OffPolicyParts). An update is one episode per worker, with a
// gradient step every train.update_every_steps env steps once the warm start is over. A worker's
// checkpoint state is its two RNGs and its replay; the group's is the lockstep step count (of
// one worker; equal to env_steps for a single worker).
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/env/multi_agent_env.hpp"
#include "cavg/rl/offpolicy/ddpg.hpp"
#include "cavg/rl/offpolicy/replay.hpp"
#include "cavg/run/episodes.hpp"
#include "rl/loop/training_loop.hpp"

namespace cavg::rl {

class OffPolicyAlgorithm final : public TrainingAlgorithm {
 public:
  /// `settings` and `exploration` from the method's registry entry (make_off_policy_algorithm()).
  OffPolicyAlgorithm(const Config& cfg, env::MultiAgentEnv& env, const OffPolicySettings& settings,
                     std::unique_ptr<Exploration> exploration, GradientReducer* reducer);

  std::vector<std::string> metrics_columns() const override;
  int episodes_per_update() const override { return 1; }
  UpdateData update(int k, int first, int count) override;
  /// The gradient steps of the last update (episode).
  int last_grad_steps() const { return stats_.grad_steps; }
  std::vector<std::string> metrics_cells(GradientReducer& group) override;

  /// Its state: the four networks (the online ones with their Adam states), each worker's two
  /// RNGs and replay, and the group's lockstep step count.
  AlgorithmFormat format() const override;
  AlgorithmState state() override;
  void load_state(const AlgorithmState& s, const LoopCounters& c,
                  const std::string& file) override;

 private:
  void choose_actions(const env::EnvOutput& cur);
  void gradient_step();

  const Config& cfg_;
  const OffPolicyConfig& off_;  ///< cfg_.train.off_policy
  env::MultiAgentEnv& env_;
  const env::EnvDims dims_;
  const int rank_, ranks_;
  GradientReducer single_process_;
  GradientReducer* group_;
  OffPolicyLearner learner_;
  ReplayBuffer replay_;
  std::mt19937_64 act_rng_, sample_rng_;
  std::unique_ptr<Exploration> exploration_;
  std::int64_t sync_steps_ = 0;
  bool exploring_ = false;
  OffPolicyStats stats_;
  env::RowMatXf obs_;
  Eigen::VectorXf alive_, u_, applied_;
  ReplayBatch batch_;
  run::EpisodeAccumulator acc_;
  std::vector<double> flag_ = std::vector<double>(1);  // per-step "episode over" count, reused
};

}  // namespace cavg::rl
