// Off-policy baselines of method.md section 4: DDPG (centralised single agent) and MADDPG (shared
// deterministic actor on the local observation, centralised critic), with a replay buffer, target
// networks (Polyak averaging), Gaussian exploration noise and uniform-random warm-start steps.
//
// Action space. The networks work in the NORMALISED action u in [-1, 1]; the applied acceleration
// is a = offset + scale * u with scale = (a_max - a_min) / 2, offset = (a_max + a_min) / 2 (m/s^2).
// Exploration N(0, exploration_std * scale) on a is therefore N(0, exploration_std) on u; the noisy
// u is clipped to [-1, 1] and that clipped value is what the replay stores.
//
// Networks (sizes: H = model.hidden, two hidden ReLU layers each; A slots, D obs features):
//   DDPG actor    mu([obs (A*D), alive (A)]) -> tanh -> u (A), one output per slot
//   MADDPG actor  mu(o_i) (D) -> tanh -> u_i, one network shared by every slot
//   critic (both) Q([obs (A*D), alive (A), u .* alive (A)]) -> scalar; the input's first A*D + A
//                 entries are the env's central_obs, dead slots' actions are masked to 0.
// Every actor output of a dead slot is 0 and receives no gradient.
//
// One gradient step on a replay batch of B transitions:
//   y = r + gamma * (1 - terminal) * Q'(s', mu'(s'))                (target networks, no gradient)
//   critic: L_Q = (1/B) sum_b (Q(s_b, u_b) - y_b)^2
//   actor:  L_mu = -(1/B) sum_b Q(s_b, mu(s_b))   (after the critic step). For MADDPG every alive
//           slot's action comes from the current shared actor, so dL/dtheta sums each agent's
//           dQ/du_i * du_i/dtheta: the exact gradient of the shared-parameter objective.
//   each network: global gradient clipping at train.max_grad_norm (<= 0: none), its own Adam
//   (lr = train.lr); then target <- (1 - tau) target + tau online for both networks.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <string>

#include <Eigen/Core>

#include "cavg/common/config.hpp"
#include "cavg/env/multi_agent_env.hpp"
#include "cavg/nn/adam.hpp"
#include "cavg/nn/layers.hpp"
#include "cavg/nn/param_store.hpp"
#include "cavg/nn/state_codec.hpp"
#include "cavg/nn/trunks.hpp"
#include "cavg/rl/parallel/grad_reducer.hpp"
#include "cavg/rl/offpolicy/replay.hpp"
#include "cavg/rl/onpolicy/trainer.hpp"
#include "cavg/run/episodes.hpp"

namespace cavg::rl {

struct OffPolicySettings;

/// A deterministic actor in the normalised action space: one part of the off-policy learner.
/// Parameters "<prefix>.trunk.l<k>", "<prefix>.out" (output layer initialised with gain 0.1, so
/// initial actions are near 0).
class OffPolicyActor {
 public:
  virtual ~OffPolicyActor() = default;
  /// obs (B x A*D) slot-major, alive (B x A) -> u (B x A) in (-1, 1), exactly 0 on dead slots.
  virtual const nn::Mat& forward(const Eigen::Ref<const nn::Mat>& obs,
                                 const Eigen::Ref<const nn::Mat>& alive) = 0;
  /// forward() without keeping what backward() needs (the shared actor: the trunk's activations
  /// stay in panel scratch); bit-identical output. No backward() may follow.
  virtual const nn::Mat& infer(const Eigen::Ref<const nn::Mat>& obs,
                               const Eigen::Ref<const nn::Mat>& alive) = 0;
  /// du = dL/du (B x A) at the last forward; adds parameter gradients (dead slots contribute 0).
  virtual void backward(const Eigen::Ref<const nn::Mat>& du) = 0;
  /// Re-points the actor at the same-named parameters of `store` (nn::Linear::bind_params).
  virtual void bind_params(nn::ParamStore& store) = 0;
};

/// Builds an actor into `store` (parameters drawn from `rng`).
using ActorFactory = std::function<std::unique_ptr<OffPolicyActor>(
    nn::ParamStore& store, const std::string& prefix, const OffPolicySettings& s,
    std::mt19937_64& rng)>;
/// DDPG's joint actor mu([obs (A*D), alive (A)]) -> tanh -> u (A), one output per slot.
std::unique_ptr<OffPolicyActor> make_joint_actor(nn::ParamStore& store, const std::string& prefix,
                                                 const OffPolicySettings& s, std::mt19937_64& rng);
/// MADDPG's shared actor mu(o_i) (D) -> tanh -> u_i, one network run on every slot.
std::unique_ptr<OffPolicyActor> make_shared_actor(nn::ParamStore& store, const std::string& prefix,
                                                  const OffPolicySettings& s,
                                                  std::mt19937_64& rng);

/// The exploration of the training-time actions: the other part a method chooses.
class Exploration {
 public:
  virtual ~Exploration() = default;
  /// At every episode start.
  virtual void reset() = 0;
  /// Perturbs the actor's normalised actions u (max_agents) in place, within [-1, 1].
  virtual void perturb(Eigen::VectorXf& u, std::mt19937_64& rng) = 0;
};
using ExplorationFactory = std::function<std::unique_ptr<Exploration>(const TrainConfig& train)>;
/// u_i <- clip(u_i + train.exploration_std * n_i, -1, 1), n the unit temporal noise of
/// train.noise_anticorrelation (nn::TemporalNoise, one stream per slot).
std::unique_ptr<Exploration> make_gaussian_exploration(const TrainConfig& train);

/// What an off-policy method is made of (its method registry entry): DDPG and MADDPG are the
/// same learner, critic and replay with a joint or a shared actor.
struct OffPolicyParts {
  ActorFactory actor;
  ExplorationFactory exploration;
};

struct OffPolicySettings {
  std::string name = "maddpg";  ///< the method, first word of architecture()
  ActorFactory actor;           ///< the actor part (online, target and act() copies)
  int max_agents = 1;
  int obs_dim = 1;
  int hidden = 64;
  float action_min = -1.0f;  ///< m/s^2
  float action_max = 1.0f;   ///< m/s^2
  double gamma = 0.99;
  double tau = 0.005;        ///< Polyak rate, (0, 1]
  double lr = 3e-4;
  double max_grad_norm = 0.5;  ///< <= 0: no clipping
};

/// From cfg (the method registry entry of method.name, model.hidden, train.gamma/tau/lr/
/// max_grad_norm) and the env dims. ConfigError naming method.name for a method that is not
/// off-policy.
OffPolicySettings off_policy_settings_from_config(const Config& cfg, const env::EnvDims& dims);

/// Centralised critic Q(central obs, masked actions). Parameters "<prefix>.trunk.l<k>",
/// "<prefix>.out".
class CentralCritic {
 public:
  CentralCritic(nn::ParamStore& store, const std::string& prefix, const OffPolicySettings& s,
                std::mt19937_64& rng);
  /// obs (B x A*D), alive (B x A), u (B x A) -> q (B x 1). u entries of dead slots are ignored.
  const nn::Mat& forward(const Eigen::Ref<const nn::Mat>& obs, const Eigen::Ref<const nn::Mat>& alive,
                         const Eigen::Ref<const nn::Mat>& u);
  /// dq = dL/dq (B x 1) at the last forward; adds parameter gradients (unless param_grads is
  /// false) and, when need_du, returns dL/du (B x A), 0 on dead slots (else an empty matrix).
  const nn::Mat& backward(const Eigen::Ref<const nn::Mat>& dq, bool need_du,
                          bool param_grads = true);

 private:
  int agents_, obs_dim_;
  nn::MlpTrunk trunk_;
  nn::Linear out_;
  nn::Mat in_, alive_, du_;
};

/// Statistics of gradient steps (means over the steps they cover).
struct OffPolicyStats {
  double critic_loss = 0, actor_loss = 0, q_mean = 0, target_mean = 0;
  double critic_grad_norm = 0, actor_grad_norm = 0;  ///< before clipping
  int grad_steps = 0;
  /// Adds one step's statistics (running mean).
  void accumulate(const OffPolicyStats& step);
};

/// Online and target actor/critic, their optimisers and the gradient step. Not thread-safe.
class OffPolicyLearner {
 public:
  /// Parameters initialised from `init_seed` (actor first, then critic); targets start as copies.
  OffPolicyLearner(const OffPolicySettings& settings, std::uint64_t init_seed);

  /// Deterministic normalised actions u (max_agents) of one env output (0 on dead slots).
  void act(const env::EnvOutput& out, Eigen::VectorXf& u);

  /// Zeroes the critic gradients, then adds dL_Q/dtheta_Q of `batch` (targets from the target
  /// networks). Returns L_Q; fills q_mean and target_mean of `stats` when non-null.
  double critic_loss_grad(const ReplayBatch& batch, OffPolicyStats* stats);
  /// Zeroes the actor gradients, then adds dL_mu/dtheta_mu. The backward through the critic
  /// computes dL_mu/du only and leaves the critic's gradients untouched. Returns L_mu.
  double actor_loss_grad(const ReplayBatch& batch);
  /// target <- (1 - tau) target + tau online, for actor and critic.
  void soft_update_targets();
  /// One full step (see the file comment). RuntimeError when a loss or gradient norm is not
  /// finite (then no parameter has been changed by the failing network's step). With a reducer
  /// it is a collective: a worker whose replay cannot fill a batch yet passes participate =
  /// false (its `batch` is not read) and applies the others' mean gradient; when no worker
  /// participates nobody steps and grad_steps is 0. Without a reducer, participate = false is a
  /// no-op returning grad_steps 0.
  OffPolicyStats update(const ReplayBatch& batch, bool participate = true);
  /// Data-parallel hook (not owned; nullptr = single process, the default): update() becomes a
  /// collective in which the critic's and then the actor's gradients (and the step's loss, q_mean
  /// and target_mean) are averaged over the workers before clipping and the Adam step, so
  /// workers starting from equal parameters stay bit-identical (train_off_policy with
  /// TrainOptions::reducer).
  void set_reducer(GradientReducer* reducer) { reducer_ = reducer; }

  const OffPolicySettings& settings() const { return settings_; }
  OffPolicyActor& actor() { return *actor_; }
  CentralCritic& critic() { return *critic_; }
  OffPolicyActor& target_actor() { return *actor_targ_; }
  CentralCritic& target_critic() { return *critic_targ_; }
  nn::ParamStore& actor_params() { return actor_store_; }
  nn::ParamStore& critic_params() { return critic_store_; }
  nn::ParamStore& target_actor_params() { return actor_targ_store_; }
  nn::ParamStore& target_critic_params() { return critic_targ_store_; }
  nn::Adam& actor_adam() { return *actor_adam_; }
  nn::Adam& critic_adam() { return *critic_adam_; }
  /// "ddpg(agents=..,obs=..,hidden=..,a=[..])" or "maddpg(...)", for checkpoint fingerprints.
  std::string architecture() const;

  /// The state's tensors: actor, critic (with their Adam states), target_actor, target_critic.
  std::vector<nn::StateTensors> tensors();
  /// Writes every network (online and target) and both Adam states plus `blob` into one
  /// checkpoint (nn::save_state_checkpoint; atomic; RuntimeError on I/O failure).
  void save(const std::string& file, const std::string& blob);
  /// Loads a save() file (InputError naming it when missing, corrupt or of another architecture;
  /// nothing is modified then) and returns its blob.
  std::string load(const std::string& file);

 private:

  OffPolicySettings settings_;
  GradientReducer* reducer_ = nullptr;
  nn::ParamStore actor_store_, critic_store_, actor_targ_store_, critic_targ_store_;
  std::unique_ptr<OffPolicyActor> actor_, actor_targ_;
  // act()'s single-frame actor: the online actor's parameters, its own buffers, so that the
  // batch-sized buffers of actor_ are not shrunk and re-grown (page faults) at every env step.
  nn::ParamStore act_scratch_store_;
  std::unique_ptr<OffPolicyActor> act_actor_;
  std::unique_ptr<CentralCritic> critic_, critic_targ_;
  std::unique_ptr<nn::Adam> actor_adam_, critic_adam_;
  nn::Mat obs1_, alive1_, target_, dq_;
};

/// metrics.csv header of the off-policy trainer: the interface.md columns, then critic_loss,
/// actor_loss, q_mean, target_mean, critic_grad_norm, actor_grad_norm, grad_steps, replay_size,
/// exploring (1 while warm-start steps remain at the episode start), then env_steps_per_s.
std::string off_policy_metrics_header();

/// Trains an off-policy method (ddpg, maddpg) on `env`. One update = one episode (total updates = train.episodes): the
/// episode e (0-based) uses seed derive_seed(cfg.seed, kTrainEpisodes, e); at every env step the
/// transition is stored and, once train.warm_start_steps env steps have been taken in the run and
/// the replay holds >= train.batch_size transitions, one gradient step is made on a uniform
/// replay batch every train.update_every_steps env steps. The replay (and so the critic) sees
/// reward * train.reward_scale; metrics.csv reports the unscaled env reward. Warm-start steps
/// take uniform random actions in the bounds. Seeds: parameters kInit, actions/noise kPolicy,
/// replay sampling kMinibatch. Run directory and resume exactly as train() (trainer.hpp); the
/// checkpoint also holds the target networks, both Adam states, the RNG states and the whole
/// replay buffer, so a resumed run equals an uninterrupted one. seeds.csv records every
/// episode's seed.
///
/// Data-parallel (options.reducer with K workers, all calling together): update k is a round in
/// which every worker r runs its own episode k-1 (seed derive_seed(cfg.seed, kTrainEpisodes,
/// k-1, r)) into its own replay (actions kPolicy and sampling kMinibatch streams of rank r). The
/// workers step in lockstep: a worker whose episode ended early (collision) waits for the round's
/// longest episode. The warm start and the gradient-step schedule count these lockstep steps, so
/// every worker makes the same gradient steps, each averaging the gradients of the workers whose
/// replay fills a batch (OffPolicyLearner::update); the four networks stay bit-identical, checked
/// after every round. metrics.csv rows cover all workers' episodes (episodes and env_steps are
/// totals, replay_size is summed over the workers). Worker 0 writes the run directory; the
/// checkpoint holds every worker's RNG states and replay. K = 1 equals the reducer-less run.
/// options.after_update is called after every update with the actor, the critic, the target
/// actor and the target critic, in that order.
/// Errors: ConfigError for other methods or a bad train.batch_size/tau; InputError for resume
/// problems (as train(), including a checkpoint of another worker count); RuntimeError on a
/// non-finite reward, loss or gradient.
TrainResult train_off_policy(const Config& cfg, env::MultiAgentEnv& env, const TrainOptions& options);

/// Loads <run_dir>/checkpoints/latest.ckpt of a ddpg/maddpg run and returns the deterministic
/// actor (no noise), mapped to m/s^2 and clipped to the bounds. InputError naming the file when it
/// is missing, corrupt or of another architecture.
run::PolicyFn load_off_policy(const std::string& run_dir, const Config& cfg,
                              const env::EnvDims& dims);

}  // namespace cavg::rl
