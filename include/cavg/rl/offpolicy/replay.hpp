// Replay buffer of the off-policy methods (DDPG, MADDPG; method.md section 4): a ring of the last
// `capacity` transitions of the multi-agent env, sampled uniformly with replacement.
//
// One transition ("record") holds, for max_agents slots A and observation width D:
//   obs (A*D, slot-major: slot i's features at [i*D, (i+1)*D)), alive (A), actions (A, in the
//   NORMALISED action space [-1, 1]), reward, next_obs (A*D), next_alive (A), terminal (1 = no
//   bootstrap: the episode ended by a collision; horizon truncation is not terminal).
// Dead slots are masked at insertion: their obs/next_obs entries and actions are stored as 0.
// The centralised observation is not stored separately: by the env contract it is exactly
// [obs flattened slot-major, alive], which the networks rebuild from obs and alive.
// Memory grows with the number of stored transitions (record_floats() * 4 bytes each) up to the
// capacity, so a large train.replay_size costs nothing in a short run.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cavg/env/multi_agent_env.hpp"
#include "cavg/nn/types.hpp"

namespace cavg::rl {

/// A sampled minibatch; row b is one transition. Shapes for batch B, slots A, obs width D.
struct ReplayBatch {
  int max_agents = 0, obs_dim = 0;
  nn::Mat obs;         ///< (B x A*D) slot-major, zeros for dead slots
  nn::Mat alive;       ///< (B x A)
  nn::Mat actions;     ///< (B x A) normalised actions, 0 for dead slots
  nn::Mat reward;      ///< (B x 1)
  nn::Mat next_obs;    ///< (B x A*D)
  nn::Mat next_alive;  ///< (B x A)
  nn::Mat terminal;    ///< (B x 1) 1 = no bootstrap
  int rows() const { return static_cast<int>(obs.rows()); }
};

class ReplayBuffer {
 public:
  /// capacity >= 1, max_agents >= 1, obs_dim >= 1 (std::invalid_argument otherwise).
  ReplayBuffer(int capacity, int max_agents, int obs_dim);

  /// Stores one transition, overwriting the oldest when full. `obs`/`next_obs` are
  /// (A x D) row-major env matrices, `actions` (A) normalised actions. Entries of dead slots
  /// (alive < 0.5, resp. next_alive < 0.5) are stored as 0. Allocates only while growing.
  void add(const Eigen::Ref<const env::RowMatXf>& obs, const Eigen::Ref<const Eigen::VectorXf>& alive,
           const Eigen::Ref<const Eigen::VectorXf>& actions, float reward,
           const Eigen::Ref<const env::RowMatXf>& next_obs,
           const Eigen::Ref<const Eigen::VectorXf>& next_alive, bool terminal);

  /// `batch` indices drawn uniformly from [0, size()) with replacement (size() >= 1 required;
  /// std::logic_error otherwise). Draw: floor((rng() >> 32) * size / 2^32), portable.
  void sample_indices(int batch, std::mt19937_64& rng, std::vector<int>& indices) const;
  /// Copies the records at `indices` (storage positions, 0 <= index < size()) into `out`.
  void gather(const std::vector<int>& indices, ReplayBatch& out) const;
  /// sample_indices() + gather().
  void sample(int batch, std::mt19937_64& rng, ReplayBatch& out);

  int capacity() const { return capacity_; }
  int size() const { return size_; }
  /// Storage position the next add() writes (oldest record once full).
  int next_index() const { return next_; }
  /// Transitions ever added.
  std::int64_t total_added() const { return total_added_; }
  int max_agents() const { return max_agents_; }
  int obs_dim() const { return obs_dim_; }
  /// Floats per record: 2*A*D + 3*A + 2.
  int record_floats() const { return record_floats_; }
  /// Read access to record `index` (record_floats() floats, layout as in the file comment).
  const float* record(int index) const { return data_.data() + static_cast<std::size_t>(index) * record_floats_; }

  /// Binary image of the whole state (header + the stored records), for checkpoints. Its size is
  /// 48 + size() * record_floats() * 4 bytes.
  std::string serialize() const;
  /// Restores a serialize() image. InputError naming `where` when it is malformed or was made by
  /// a buffer of another capacity or shape (train.replay_size or the env changed).
  void deserialize(const std::string& image, const std::string& where);

 private:
  int capacity_, max_agents_, obs_dim_, record_floats_;
  int size_ = 0, next_ = 0;
  std::int64_t total_added_ = 0;
  std::vector<float> data_;  // size_ * record_floats_ floats
  std::vector<int> scratch_;
};

}  // namespace cavg::rl
