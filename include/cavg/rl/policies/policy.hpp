// On-policy actor-critics behind one interface: MARL-CAVG (graph actor and critic), MAPPO (MLP
// actor on the local observation, MLP critic on [local obs, central obs]) and the centralised
// single-agent PPO (one MLP on the central observation emitting every slot's acceleration).
//
// Samples ("units"). A multi-agent policy has one unit per agent slot (units_per_frame() =
// max_agents, unit mask = alive); the centralised policy has one unit per frame (units_per_frame()
// = 1, unit mask = 1 when any CAV is present). Log-probabilities, values and entropies are per
// unit; the centralised policy's log-probability is the sum over the ALIVE slots' action dimensions
// (dead slots' actions are ignored), its entropy likewise.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <random>
#include <string>

#include "cavg/common/config.hpp"
#include "cavg/env/multi_agent_env.hpp"
#include "cavg/nn/noise.hpp"
#include "cavg/nn/param_store.hpp"
#include "cavg/nn/types.hpp"

namespace cavg::rl {

/// A minibatch of whole frames (time steps), so that every frame's graph is intact.
/// Row r = f * max_agents + slot for the per-slot matrices.
struct FrameBatch {
  int frames = 0;
  int max_agents = 0;
  nn::Mat obs;          ///< (frames*max_agents x obs_dim), zeros for dead slots
  nn::MatI nbr_idx;     ///< (frames*max_agents x K) ROW indices into this batch; dead rows all -1
  nn::Mat nbr_w;        ///< (frames*max_agents x K), 0 for empty slots
  nn::Mat central_obs;  ///< (frames x central_obs_dim)
  nn::Mat alive;        ///< (frames*max_agents x 1) 1 = slot alive
  nn::Mat actions;      ///< (frames*max_agents x 1) the UNCLIPPED sampled actions
  /// Resizes every member for `frames` frames of `dims` (no-op when the sizes already match).
  void resize(const env::EnvDims& dims, int frames);
};

/// Non-owning view of the inputs of one frame that a policy reads (shapes as in env::EnvOutput).
/// Lets a caller combine parts of different outputs (e.g. the observations of s_(t+1) with the
/// graph of s_t) without copying them.
struct FrameInputs {
  const env::RowMatXf* obs = nullptr;          ///< (max_agents x obs_dim)
  const env::RowMatXf* central_obs = nullptr;  ///< (1 x central_obs_dim)
  const Eigen::VectorXf* alive = nullptr;      ///< (max_agents)
  const env::RowMatXi* nbr_idx = nullptr;      ///< (max_agents x K) agent slots
  const env::RowMatXf* nbr_w = nullptr;        ///< (max_agents x K)
  static FrameInputs of(const env::EnvOutput& out) {
    return {&out.obs, &out.central_obs, &out.alive, &out.nbr_idx, &out.nbr_w};
  }
};

/// Result of act() for one frame.
struct ActOutput {
  Eigen::VectorXf actions;   ///< (max_agents) unclipped sample, or the mean when deterministic
  Eigen::VectorXf log_prob;  ///< (units_per_frame) log-prob of `actions` (masked, see above)
  Eigen::VectorXf value;     ///< (units_per_frame) critic values (empty without with_value)
};

/// Result of evaluate() on a FrameBatch.
struct EvalOutput {
  Eigen::VectorXf log_prob;  ///< (frames*units_per_frame) log-prob of batch.actions
  Eigen::VectorXf value;     ///< (frames*units_per_frame)
  Eigen::VectorXf entropy;   ///< (frames*units_per_frame) entropy of each unit's distribution
};

/// Shared-parameter actor-critic. One ParamStore holds actor and critic (one optimiser, one loss).
/// Not thread-safe, with one exception: the one-frame values() may run on another thread beside
/// act(rng, result, with_value = false) (they touch disjoint layers and buffers; the rollout
/// runs its critic passes so). Otherwise forward/backward reuse internal buffers. The multi-agent policies run act()
/// and values() (one frame) on their own layer objects bound to the same parameters, so the
/// minibatch-sized buffers of evaluate()/backward() are never resized by the rollout in between.
class ActorCritic {
 public:
  virtual ~ActorCritic() = default;
  virtual const env::EnvDims& dims() const = 0;
  /// max_agents (multi-agent policies) or 1 (centralised).
  virtual int units_per_frame() const = 0;
  /// unit mask (units_per_frame) from the alive mask (max_agents).
  virtual void unit_mask(const Eigen::Ref<const Eigen::VectorXf>& alive,
                         Eigen::Ref<Eigen::VectorXf> mask) const = 0;
  /// Acts on one env output. `rng` null = deterministic (the mean action). Dead slots get the
  /// action of their (zero) observation; the env ignores them. out.nbr_idx holds agent slots.
  /// With_value false skips the critic (evaluation needs no value): result.value is then empty,
  /// and the actions and log-probabilities are the same bits. The values are values()'s.
  void act(const env::EnvOutput& out, std::mt19937_64* rng, ActOutput& result,
           bool with_value = true) {
    sample_actions(out, rng, result);
    if (with_value) {
      values(out, result.value);
    } else {
      result.value.resize(0);
    }
  }
  /// Critic values only (units_per_frame) of one env output (graph taken from out.nbr_idx/nbr_w).
  void values(const env::EnvOutput& out, Eigen::VectorXf& value) {
    values(FrameInputs::of(out), value);
  }
  /// The same on a view of one frame's inputs (every pointer set).
  virtual void values(const FrameInputs& in, Eigen::VectorXf& value) = 0;
  /// Forward of actor and critic over a minibatch (caches for backward()).
  virtual void evaluate(const FrameBatch& batch, EvalOutput& result) = 0;
  /// Backward of the last evaluate(): d(loss)/d(log_prob), d(loss)/d(value), d(loss)/d(entropy),
  /// each (frames*units_per_frame). ADDS into the parameter gradients.
  virtual void backward(const FrameBatch& batch,
                        const Eigen::Ref<const Eigen::VectorXf>& d_log_prob,
                        const Eigen::Ref<const Eigen::VectorXf>& d_value,
                        const Eigen::Ref<const Eigen::VectorXf>& d_entropy) = 0;
  virtual nn::ParamStore& params() = 0;
  /// Architecture description (method, sizes, dims) for checkpoint fingerprints.
  virtual std::string architecture() const = 0;
  /// Mean of the actor's log-std parameter (a statistic for metrics.csv).
  virtual float log_std_mean() const = 0;
  /// GEMM FLOPs (2 m n k per matrix product) of one evaluate() + backward() on `batch`, counting
  /// its present rows only: the arithmetic a minibatch step needs, for the update benchmark.
  virtual double gemm_flops(const FrameBatch& batch) const = 0;

  /// The training-time exploration noise of act() with an rng (train.noise_anticorrelation);
  /// reset it at every episode start.
  nn::TemporalNoise& noise() { return noise_; }

 protected:
  /// act()'s actor part: result.actions and result.log_prob.
  virtual void sample_actions(const env::EnvOutput& out, std::mt19937_64* rng,
                              ActOutput& result) = 0;
  nn::TemporalNoise noise_;
};

/// Builds the policy of cfg.method.name (the policy factory of its method registry entry:
/// marl_cavg, mappo, ppo) for `dims`, parameters initialised from `init_seed`. Sizes: model.hidden (encoder/GCN/MLP width), model.heads (0 = no attention),
/// attention width model.heads * model.head_dim, model.init_log_std.
/// ConfigError naming method.name for idm (not trainable) and methods without a policy factory
/// (the off-policy ones: ddpg, maddpg).
std::unique_ptr<ActorCritic> make_policy(const Config& cfg, const env::EnvDims& dims,
                                         std::uint64_t init_seed);

/// Converts one frame's neighbour slots (max_agents x K, agent slots) into batch row indices
/// (row_offset + slot), writing -1 for dead rows (alive == 0) and for slots naming a dead agent;
/// weights of such slots become 0. `idx_out`/`w_out` are row blocks of the batch matrices.
void slots_to_rows(const Eigen::Ref<const Eigen::VectorXf>& alive,
                   const Eigen::Ref<const env::RowMatXi>& nbr_slots,
                   const Eigen::Ref<const env::RowMatXf>& nbr_w, int row_offset,
                   Eigen::Ref<nn::MatI> idx_out, Eigen::Ref<nn::Mat> w_out);

}  // namespace cavg::rl
