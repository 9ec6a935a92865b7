// Rollout storage for on-policy learners and generalised advantage estimation.
//
// A rollout is a sequence of frames (decision steps, possibly spanning several whole episodes).
// Per frame the buffer keeps the agent-slot data the policy saw (obs, graph in agent slots, central
// obs, alive mask), the unclipped actions, and per UNIT (agent slot for multi-agent policies, the
// frame itself for the centralised one; see policy.hpp) the log-prob, value, mask, next value and
// whether the unit's trajectory continues into the next frame.
#pragma once

#include <Eigen/Core>

#include "cavg/env/multi_agent_env.hpp"
#include "cavg/rl/policies/policy.hpp"

namespace cavg::rl {

using RowMatXf = env::RowMatXf;
using RowMatXi = env::RowMatXi;

/// Generalised advantage estimation by the lambda-return recursion, per unit (columns), over T
/// frames (rows):
///   cont(t,u) = 1: G(t,u) = r(t) + gamma * ((1 - lambda) * next_value(t,u) + lambda * G(t+1,u))
///   cont(t,u) = 0: G(t,u) = r(t) + gamma * next_value(t,u)
///   advantages = mask * (G - values), returns = mask * G  (0 where mask = 0).
/// next_value(t,u) is the critic's value of s_(t+1) for unit u (computed with the graph of s_t held
/// fixed), 0 when u is absent at t+1 or the episode terminated (collision); at a horizon truncation
/// it is V(s_T) (bootstrap). cont(t,u) = 1 requires mask(t+1,u) = 1 and no episode end at t.
/// When next_value(t,u) equals values(t+1,u) wherever cont = 1, this is exactly standard GAE
/// (delta = r + gamma V' - V, A = delta + gamma lambda A'); lambda = 1 gives the Monte-Carlo return
/// (bootstrapped only at a truncation), lambda = 0 the one-step TD target. rewards (T), the others
/// (T x U); outputs are resized.
struct GaeInputs {
  Eigen::Ref<const Eigen::VectorXf> rewards;
  Eigen::Ref<const RowMatXf> values, next_values, mask, cont;
};
void compute_gae(const GaeInputs& in, double gamma, double lambda, RowMatXf& advantages,
                 RowMatXf& returns);

/// Frames of a rollout, preallocated for `capacity_frames`; add() never allocates.
class RolloutBuffer {
 public:
  RolloutBuffer(const env::EnvDims& dims, int units_per_frame, int capacity_frames);

  /// Forgets every frame (capacity kept).
  void clear() { frames_ = 0; }
  int frames() const { return frames_; }
  int capacity() const { return capacity_; }
  int units_per_frame() const { return units_; }
  const env::EnvDims& dims() const { return dims_; }

  /// Appends the frame observed in `out` (before the step) with the policy's act() result and the
  /// unit mask; its values come later (set_values). Returns the frame index. RuntimeError when
  /// full.
  int add(const env::EnvOutput& out, const ActOutput& act,
          const Eigen::Ref<const Eigen::VectorXf>& unit_mask);
  /// Records the step's outcome for `frame`: the shared reward, whether the episode ended after
  /// it and the unit mask of the next state (for cont = mask_t * next_mask * !episode_end).
  void set_outcome(int frame, float reward, bool episode_end,
                   const Eigen::Ref<const Eigen::VectorXf>& next_mask);
  /// Records the critic's values of `frame` (after set_outcome): V(s_t) per unit and the next
  /// values (see compute_gae; the caller zeroes them on a terminal; units absent at t+1 get 0).
  /// Writes only row `frame`, so it may run on another thread while add() appends later frames.
  void set_values(int frame, const Eigen::Ref<const Eigen::VectorXf>& value,
                  const Eigen::Ref<const Eigen::VectorXf>& next_value);

  /// Runs compute_gae over the stored frames; fills advantages() and returns().
  void compute_advantages(double gamma, double lambda);

  /// Copies the listed frames (in order) into `batch` (resized to frame_ids.size() frames), with
  /// neighbour slots turned into batch row indices. Per-unit arrays of those frames, in the same
  /// order, can be read with gather_units(). A frame id of -1 adds an empty padding frame (no
  /// agents: every row absent, all zeros) so that minibatches can share one size.
  void gather(const std::vector<int>& frame_ids, FrameBatch& batch) const;
  /// Gathers (frame_ids.size() * units) entries of a (capacity x units) per-unit array (zeros for
  /// padding ids -1).
  void gather_units(const RowMatXf& src, const std::vector<int>& frame_ids,
                    Eigen::VectorXf& out) const;

  // Stored data (rows beyond frames() are stale).
  const RowMatXf& log_prob() const { return log_prob_; }      ///< (capacity x units)
  const RowMatXf& value() const { return value_; }            ///< (capacity x units)
  const RowMatXf& mask() const { return mask_; }              ///< (capacity x units)
  const RowMatXf& next_value() const { return next_value_; }  ///< (capacity x units)
  const RowMatXf& cont() const { return cont_; }              ///< (capacity x units)
  const Eigen::VectorXf& reward() const { return reward_; }   ///< (capacity)
  const RowMatXf& advantages() const { return adv_; }         ///< (capacity x units) after GAE
  RowMatXf& advantages() { return adv_; }
  const RowMatXf& returns() const { return ret_; }      ///< (capacity x units) after GAE
  const RowMatXf& actions() const { return actions_; }  ///< (capacity x max_agents)
  const RowMatXf& alive() const { return alive_; }      ///< (capacity x max_agents)

 private:
  env::EnvDims dims_;
  int units_, capacity_, frames_ = 0;
  RowMatXf obs_;              // (capacity*max_agents x obs_dim)
  RowMatXi nbr_idx_;          // (capacity*max_agents x K) agent slots
  RowMatXf nbr_w_;            // (capacity*max_agents x K)
  RowMatXf central_;          // (capacity x central_obs_dim)
  RowMatXf alive_, actions_;  // (capacity x max_agents)
  RowMatXf log_prob_, value_, mask_, next_value_, next_mask_, cont_, adv_, ret_;  // (capacity x U)
  Eigen::VectorXf reward_;                                                        // (capacity)
  Eigen::VectorXi episode_end_;                                                   // (capacity)
};

}  // namespace cavg::rl
