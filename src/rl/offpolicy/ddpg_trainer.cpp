// The off-policy family (ddpg, maddpg) as an algorithm of the training loop (offpolicy_algorithm.hpp):
// one update and metrics row per episode (per round of one episode on every worker in a
// data-parallel run), gradient steps at env steps.
//
// Checkpoint (checkpoints/latest.ckpt, one nn checkpoint via OffPolicyLearner::save): online and
// target networks, both Adam states, and a blob holding the counters, the two RNG states and the
// whole replay buffer. The replay is stored so that a resumed run equals an uninterrupted one; its
// size is 48 + n * record_floats * 4 bytes for n stored transitions. For ring-v0 (4 slots, 6
// features: 62 floats = 248 bytes per transition) a full default buffer (train.replay_size
// 200000) is about 49.6 MB, reached after 200000 env steps (67 episodes of 3000 steps). A run of
// K > 1 workers appends "ranks K", the lockstep step count and workers 1..K-1's RNG states and
// replays (gathered on worker 0, which alone writes; scattered back on resume).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/seeds.hpp"
#include "cavg/nn/param_store.hpp"
#include "cavg/nn/noise.hpp"
#include "cavg/rl/bench.hpp"
#include "cavg/rl/offpolicy/ddpg.hpp"
#include "cavg/rl/methods.hpp"
#include "rl/offpolicy/offpolicy_algorithm.hpp"
#include "rl/loop/run_files.hpp"
#include "rl/loop/training_loop.hpp"

namespace cavg::rl {

namespace {

const std::vector<std::string> kOffPolicyColumns = {
    "critic_loss",      "actor_loss",      "q_mean",     "target_mean", "critic_grad_norm",
    "actor_grad_norm", "grad_steps",      "replay_size", "exploring"};

}  // namespace

OffPolicyAlgorithm::OffPolicyAlgorithm(const Config& cfg, env::MultiAgentEnv& env,
                                       const OffPolicySettings& settings,
                                       std::unique_ptr<Exploration> exploration,
                                       GradientReducer* reducer)
    : cfg_(cfg),
      off_(cfg.train.off_policy),
      env_(env),
      dims_(env.dims()),
      rank_(reducer ? reducer->rank() : 0),
      ranks_(reducer ? reducer->size() : 1),
      group_(reducer ? reducer : &single_process_),
      learner_(settings, derive_seed(cfg.seed, SeedStream::kInit, 0)),
      replay_(off_.replay_size, dims_.max_agents, dims_.obs_dim),
      act_rng_(derive_seed(cfg.seed, SeedStream::kPolicy, 0, static_cast<std::uint64_t>(rank_))),
      sample_rng_(
          derive_seed(cfg.seed, SeedStream::kMinibatch, 0, static_cast<std::uint64_t>(rank_))),
      exploration_(std::move(exploration)),
      obs_(dims_.max_agents, dims_.obs_dim),
      alive_(dims_.max_agents),
      u_(dims_.max_agents),
      applied_(dims_.max_agents) {
  if (reducer) learner_.set_reducer(reducer);
}

std::vector<std::string> OffPolicyAlgorithm::metrics_columns() const { return kOffPolicyColumns; }

AlgorithmFormat OffPolicyAlgorithm::format() const {
  return {"cavg-rl-offpolicy-state 1",
          "an off-policy",
          learner_.architecture(),
          {{"act_rng", "", false}, {"sample_rng", "", false}, {"replay", "", true}},
          {{"sync_steps", "", false}}};
}

AlgorithmState OffPolicyAlgorithm::state() {
  return {learner_.tensors(),
          {{"act_rng", rng_state(act_rng_), false},
           {"sample_rng", rng_state(sample_rng_), false},
           {"replay", replay_.serialize(), true}},
          {{"sync_steps", std::to_string(sync_steps_), false}}};
}

void OffPolicyAlgorithm::load_state(const AlgorithmState& s, const LoopCounters& c,
                                    const std::string& file) {
  replay_.deserialize(s.worker[2].value, file);
  set_rng_state(act_rng_, s.worker[0].value, file);
  set_rng_state(sample_rng_, s.worker[1].value, file);
  sync_steps_ = c.env_steps;
  if (s.group.empty()) return;
  try {
    sync_steps_ = std::stoll(s.group[0].value);
  } catch (const std::logic_error&) {
    sync_steps_ = -1;
  }
  if (sync_steps_ < 0)
    throw InputError(file + ": not an off-policy training checkpoint (bad ranks)");
}

std::vector<std::string> OffPolicyAlgorithm::metrics_cells(GradientReducer& group) {
  std::vector<double> stored = {static_cast<double>(replay_.size())};
  group.sum(stored);  // every worker's replay
  std::vector<std::string> cells;
  for (double v : {stats_.critic_loss, stats_.actor_loss, stats_.q_mean, stats_.target_mean,
                   stats_.critic_grad_norm, stats_.actor_grad_norm}) {
    cells.push_back(format_number(v));
  }
  cells.push_back(std::to_string(stats_.grad_steps));
  cells.push_back(std::to_string(static_cast<std::int64_t>(stored[0])));
  cells.push_back(exploring_ ? "1" : "0");
  return cells;
}

// The normalised actions u_ (warm start: uniform, or the actor plus noise) and the applied ones.
void OffPolicyAlgorithm::choose_actions(const env::EnvOutput& cur) {
  const int a = dims_.max_agents;
  const float scale = 0.5f * (dims_.action_max - dims_.action_min);
  const float offset = 0.5f * (dims_.action_max + dims_.action_min);
  if (sync_steps_ < off_.warm_start_steps && off_.warm_start_uniform) {
    for (int i = 0; i < a; ++i) u_(i) = 2.0f * nn::uniform01(act_rng_) - 1.0f;
  } else {
    // The warm start (unless uniform) already acts with the untrained actor, whose output is
    // near the action centre, plus the exploration noise.
    learner_.act(cur, u_);
    exploration_->perturb(u_, act_rng_);
  }
  for (int i = 0; i < a; ++i) {
    if (alive_(i) < 0.5f) u_(i) = 0.0f;
    applied_(i) = std::clamp(offset + scale * u_(i), dims_.action_min, dims_.action_max);
  }
}

// After a lockstep env step: a gradient step every train.update_every_steps steps once the warm
// start is over (every worker joins the collective, with or without a batch of its own).
void OffPolicyAlgorithm::gradient_step() {
  if (sync_steps_ <= off_.warm_start_steps ||
      sync_steps_ % off_.update_every_steps != 0)
    return;
  const bool ready = replay_.size() >= off_.batch_size;
  if (ready) replay_.sample(off_.batch_size, sample_rng_, batch_);
  if (ready || ranks_ > 1) {
    const OffPolicyStats step = learner_.update(batch_, ready);
    if (step.grad_steps > 0) stats_.accumulate(step);
  }
}

UpdateData OffPolicyAlgorithm::update(int, int first, int) {
  const int e = first;  // one episode per worker per update
  exploring_ = sync_steps_ < off_.warm_start_steps;
  stats_ = OffPolicyStats();
  const float reward_scale = static_cast<float>(cfg_.train.reward_scale);  // learner's reward
  const std::uint64_t seed = derive_seed(cfg_.seed, SeedStream::kTrainEpisodes,
                                         static_cast<std::uint64_t>(e),
                                         static_cast<std::uint64_t>(rank_));
  const env::EnvOutput* cur = &env_.reset(seed);
  exploration_->reset();
  acc_.begin(seed);
  UpdateData d;
  bool active = true;  // this worker's episode is still running
  for (int t = 0;; ++t) {
    if (active) {
      obs_ = cur->obs;
      alive_ = cur->alive;
      choose_actions(*cur);
      const env::EnvOutput& nx = env_.step(applied_);
      if (!std::isfinite(nx.reward)) {
        throw RuntimeError("off-policy training: non-finite reward at step " +
                           std::to_string(t + 1) + " of episode " + std::to_string(e) +
                           (ranks_ > 1 ? " on worker " + std::to_string(rank_) : ""));
      }
      acc_.add(nx);
      ++d.env_steps;
      const bool terminal = nx.done && nx.collided;
      replay_.add(obs_, alive_, u_, nx.reward * reward_scale, nx.obs, nx.alive, terminal);
      if (nx.done || t + 1 >= dims_.horizon) active = false;
      cur = &nx;
    }
    ++sync_steps_;
    gradient_step();
    if (ranks_ == 1) {
      if (!active) break;
    } else {  // the round ends with the last worker's episode
      flag_[0] = active ? 0.0 : 1.0;
      group_->sum(flag_);
      if (flag_[0] > ranks_ - 0.5) break;
    }
  }
  d.episodes.push_back(acc_.finish(cfg_.env.sim_step_s * cfg_.env.sims_per_step));
  return d;
}

std::string off_policy_metrics_header() { return metrics_header_with(kOffPolicyColumns); }

std::unique_ptr<TrainingAlgorithm> make_off_policy_algorithm(const Config& cfg,
                                                             env::MultiAgentEnv& env,
                                                             GradientReducer* reducer) {
  const OffPolicySettings settings = off_policy_settings_from_config(cfg, env.dims());
  return std::make_unique<OffPolicyAlgorithm>(
      cfg, env, settings, method_entry(cfg).off_policy.exploration(cfg.train), reducer);
}

TrainResult train_off_policy(const Config& cfg, env::MultiAgentEnv& env,
                             const TrainOptions& options) {
  const std::unique_ptr<TrainingAlgorithm> algo =
      make_off_policy_algorithm(cfg, env, options.reducer);
  return run_training(loop_settings(cfg), *algo, options);
}

OffPolicyBenchResult bench_off_policy(const Config& cfg, env::MultiAgentEnv& env,
                                      int timed_episodes) {
  const OffPolicySettings settings = off_policy_settings_from_config(cfg, env.dims());
  OffPolicyAlgorithm algo(cfg, env, settings, method_entry(cfg).off_policy.exploration(cfg.train),
                          nullptr);
  OffPolicyBenchResult r;
  r.method = cfg.method.name;
  // Untimed: episodes until the warm start is over and the replay holds a batch.
  int e = 0;
  for (std::int64_t steps = 0;
       steps <= cfg.train.off_policy.warm_start_steps || steps < cfg.train.off_policy.batch_size;
       ++e)
    steps += algo.update(e, e, 1).env_steps;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < timed_episodes; ++k, ++e) {
    r.env_steps += algo.update(e, e, 1).env_steps;
    r.grad_steps += algo.last_grad_steps();
  }
  r.total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.episodes = timed_episodes;
  r.env_steps_per_s = r.total_s > 0 ? static_cast<double>(r.env_steps) / r.total_s : 0.0;
  return r;
}

run::PolicyFn load_off_policy(const std::string& run_dir, const Config& cfg,
                              const env::EnvDims& dims) {
  auto learner = std::make_shared<OffPolicyLearner>(off_policy_settings_from_config(cfg, dims), 0);
  const std::string file = checkpoint_path(run_dir);
  if (!path_exists(file)) throw InputError(file + ": missing; not a trained run directory");
  learner->load(file);
  auto u = std::make_shared<Eigen::VectorXf>(dims.max_agents);
  const float lo = dims.action_min, hi = dims.action_max;
  const float scale = 0.5f * (hi - lo), offset = 0.5f * (hi + lo);
  return [learner, u, lo, hi, scale, offset](const env::EnvOutput& out, Eigen::VectorXf& actions) {
    learner->act(out, *u);
    actions = ((*u).array() * scale + offset).cwiseMax(lo).cwiseMin(hi).matrix();
  };
}

}  // namespace cavg::rl
