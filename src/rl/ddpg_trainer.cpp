// The off-policy training loop (ddpg, maddpg): one metrics row and one update per episode.
//
// Checkpoint (checkpoints/latest.ckpt, one nn checkpoint via OffPolicyLearner::save): online and
// target networks, both Adam states, and a blob holding the counters, the two RNG states and the
// whole replay buffer. The replay is stored so that a resumed run equals an uninterrupted one; its
// size is 48 + n * record_floats * 4 bytes for n stored transitions. For ring-v0 (4 slots, 6
// features: 62 floats = 248 bytes per transition) a full default buffer (train.replay_size
// 200000) is about 49.6 MB, reached after 200000 env steps (67 episodes of 3000 steps).

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/seeds.hpp"
#include "cavg/nn/param_store.hpp"
#include "cavg/rl/ddpg.hpp"
#include "run_files.hpp"

namespace cavg::rl {

namespace {

using Clock = std::chrono::steady_clock;
constexpr const char* kBlobMagic = "cavg-rl-offpolicy-state 1";

struct RunState {
  int update = 0;
  int episodes = 0;
  std::int64_t env_steps = 0;
  double wall_s = 0.0;
  std::string act_rng, sample_rng;
  std::string replay;  // ReplayBuffer::serialize() image
};

std::string encode_state(const RunState& s) {
  std::ostringstream os;
  os << kBlobMagic << "\nupdate " << s.update << "\nepisodes " << s.episodes << "\nenv_steps "
     << s.env_steps << "\nwall_s " << format_number(s.wall_s) << "\nact_rng " << s.act_rng
     << "\nsample_rng " << s.sample_rng << "\nreplay " << s.replay.size() << "\n";
  return os.str() + s.replay;
}

RunState decode_state(const std::string& blob, const std::string& file) {
  auto fail = [&](const std::string& why) {
    return InputError(file + ": not an off-policy training checkpoint (" + why + ")");
  };
  std::size_t pos = 0;
  auto line = [&]() {
    const std::size_t nl = blob.find('\n', pos);
    if (nl == std::string::npos) throw fail("truncated state");
    std::string l = blob.substr(pos, nl - pos);
    pos = nl + 1;
    return l;
  };
  auto field = [&](const char* key) {
    const std::string l = line();
    const std::string prefix = std::string(key) + " ";
    if (l.compare(0, prefix.size(), prefix) != 0) throw fail(std::string("missing ") + key);
    return l.substr(prefix.size());
  };
  if (line() != kBlobMagic) throw fail("bad state header");
  RunState s;
  std::size_t replay_bytes = 0;
  try {
    s.update = std::stoi(field("update"));
    s.episodes = std::stoi(field("episodes"));
    s.env_steps = std::stoll(field("env_steps"));
    s.wall_s = std::stod(field("wall_s"));
    s.act_rng = field("act_rng");
    s.sample_rng = field("sample_rng");
    replay_bytes = std::stoull(field("replay"));
  } catch (const std::logic_error&) {
    throw fail("bad counter");
  }
  if (s.update < 0 || s.episodes < 0 || s.env_steps < 0) throw fail("negative counter");
  if (blob.size() - pos != replay_bytes) throw fail("replay buffer size mismatch");
  s.replay = blob.substr(pos);
  return s;
}

void validate_train_config(const Config& cfg) {
  if (cfg.train.episodes < 1) {
    throw ConfigError(cfg.source, "train.episodes", "must be >= 1");
  }
  if (cfg.train.batch_size < 1) {
    throw ConfigError(cfg.source, "train.batch_size",
                      "must be >= 1 for " + std::string(to_string(cfg.method.name)));
  }
  if (cfg.train.replay_size < 1) {
    throw ConfigError(cfg.source, "train.replay_size", "must be >= 1");
  }
  if (!(cfg.train.tau > 0.0 && cfg.train.tau <= 1.0)) {
    throw ConfigError(cfg.source, "train.tau", "must lie in (0, 1]");
  }
  if (cfg.train.warm_start_steps < 0) {
    throw ConfigError(cfg.source, "train.warm_start_steps", "must be >= 0");
  }
}

}  // namespace

std::string off_policy_metrics_header() {
  return "update,episodes,env_steps,wall_s,return_mean,velocity_mean_mps,accel_abs_mean_mps2,"
         "collisions,critic_loss,actor_loss,q_mean,target_mean,critic_grad_norm,actor_grad_norm,"
         "grad_steps,replay_size,exploring,env_steps_per_s";
}

TrainResult train_off_policy(const Config& cfg, env::MultiAgentEnv& env,
                             const TrainOptions& options) {
  const env::EnvDims& dims = env.dims();
  const OffPolicySettings settings = off_policy_settings_from_config(cfg, dims);  // method check
  validate_train_config(cfg);
  const std::string& out = options.out_dir;
  const std::string metrics_file = path_join(out, "metrics.csv");
  const std::string ckpt_file = checkpoint_path(out);
  const std::string header = off_policy_metrics_header();

  OffPolicyLearner learner(settings, derive_seed(cfg.seed, SeedStream::kInit, 0));
  ReplayBuffer replay(cfg.train.replay_size, dims.max_agents, dims.obs_dim);
  std::mt19937_64 act_rng(derive_seed(cfg.seed, SeedStream::kPolicy, 0));
  std::mt19937_64 sample_rng(derive_seed(cfg.seed, SeedStream::kMinibatch, 0));

  RunState state;
  std::string metrics_text = header + "\n";
  if (options.resume) {
    const std::vector<std::string> lines =
        read_resume_metrics(out, metrics_file, ckpt_file, header, cfg.method.name);
    // Nothing in out_dir is modified before the resume inputs are validated.
    const std::string blob = learner.load(ckpt_file);
    state = decode_state(blob, ckpt_file);
    replay.deserialize(state.replay, ckpt_file);
    state.replay.clear();
    set_rng_state(act_rng, state.act_rng, ckpt_file);
    set_rng_state(sample_rng, state.sample_rng, ckpt_file);
    metrics_text = kept_metrics(lines, state.update, metrics_file, ckpt_file);
  } else {
    refuse_existing_run(out, metrics_file, ckpt_file);
  }
  make_dirs(path_join(out, "checkpoints"));
  write_file_atomic(metrics_file, metrics_text);

  TrainResult result;
  result.total_updates = cfg.train.episodes;
  result.updates = state.update;
  result.episodes = state.episodes;
  result.env_steps = state.env_steps;

  const Clock::time_point session_start = Clock::now();
  const double wall_base = state.wall_s;
  auto wall_now = [&]() {
    return wall_base + std::chrono::duration<double>(Clock::now() - session_start).count();
  };
  auto save = [&]() {
    RunState s;
    s.update = result.updates;
    s.episodes = result.episodes;
    s.env_steps = result.env_steps;
    s.wall_s = wall_now();
    s.act_rng = rng_state(act_rng);
    s.sample_rng = rng_state(sample_rng);
    s.replay = replay.serialize();
    learner.save(ckpt_file, encode_state(s));
    result.checkpoint = ckpt_file;
  };

  const int a = dims.max_agents;
  const float scale = 0.5f * (dims.action_max - dims.action_min);
  const float offset = 0.5f * (dims.action_max + dims.action_min);
  const float noise_std = static_cast<float>(cfg.train.exploration_std);
  const float reward_scale = static_cast<float>(cfg.train.reward_scale);  // learner's reward
  const double step_s = cfg.env.sim_step_s * cfg.env.sims_per_step;
  env::RowMatXf obs(a, dims.obs_dim);
  Eigen::VectorXf alive(a), u(a), applied(a);
  ReplayBatch batch;
  run::EpisodeAccumulator acc;

  while (result.updates < result.total_updates) {
    if (options.stop_requested && options.stop_requested()) {
      save();
      result.stopped = true;
      return result;
    }
    const int e = result.updates;  // one episode per update
    const Clock::time_point t0 = Clock::now();
    const bool exploring = result.env_steps < cfg.train.warm_start_steps;
    OffPolicyStats stats;
    const std::uint64_t seed = derive_seed(cfg.seed, SeedStream::kTrainEpisodes, e);
    const env::EnvOutput* cur = &env.reset(seed);
    acc.begin(seed);
    std::int64_t new_steps = 0;
    for (int t = 0;; ++t) {
      obs = cur->obs;
      alive = cur->alive;
      if (result.env_steps < cfg.train.warm_start_steps) {
        for (int i = 0; i < a; ++i) u(i) = 2.0f * nn::uniform01(act_rng) - 1.0f;
      } else {
        learner.act(*cur, u);
        for (int i = 0; i < a; ++i) {
          u(i) = std::clamp(u(i) + noise_std * nn::standard_normal(act_rng), -1.0f, 1.0f);
        }
      }
      for (int i = 0; i < a; ++i) {
        if (alive(i) < 0.5f) u(i) = 0.0f;
        applied(i) = std::clamp(offset + scale * u(i), dims.action_min, dims.action_max);
      }
      const env::EnvOutput& nx = env.step(applied);
      if (!std::isfinite(nx.reward)) {
        throw RuntimeError("off-policy training: non-finite reward at step " +
                           std::to_string(t + 1) + " of episode " + std::to_string(e));
      }
      acc.add(nx);
      ++result.env_steps;
      ++new_steps;
      const bool terminal = nx.done && nx.collided;
      replay.add(obs, alive, u, nx.reward * reward_scale, nx.obs, nx.alive, terminal);
      if (result.env_steps > cfg.train.warm_start_steps && replay.size() >= cfg.train.batch_size &&
          result.env_steps % cfg.train.update_every_steps == 0) {
        replay.sample(cfg.train.batch_size, sample_rng, batch);
        stats.accumulate(learner.update(batch));
      }
      if (nx.done || t + 1 >= dims.horizon) break;
      cur = &nx;
    }
    const double update_wall = std::chrono::duration<double>(Clock::now() - t0).count();
    const run::EpisodeMetrics m = acc.finish(step_s);
    result.updates += 1;
    result.episodes += 1;
    result.last_return_mean = m.return_sum;
    const int k = result.updates;

    std::string row = std::to_string(k) + "," + std::to_string(result.episodes) + "," +
                      std::to_string(result.env_steps) + "," + format_number(wall_now()) + "," +
                      format_number(m.return_sum) + "," + format_number(m.velocity_mean_mps) + "," +
                      format_number(m.accel_abs_mean_mps2) + "," + std::to_string(m.collisions);
    for (double v : {stats.critic_loss, stats.actor_loss, stats.q_mean, stats.target_mean,
                     stats.critic_grad_norm, stats.actor_grad_norm}) {
      row += "," + format_number(v);
    }
    row += "," + std::to_string(stats.grad_steps) + "," + std::to_string(replay.size()) + "," +
           (exploring ? "1" : "0");
    row += "," + format_number(update_wall > 0 ? new_steps / update_wall : 0.0);
    metrics_text += row + "\n";
    write_file_atomic(metrics_file, metrics_text);
    if (k % std::max(1, cfg.train.checkpoint_every) == 0 || k == result.total_updates) save();
    if (options.progress) options.progress(k, result.total_updates, m.return_sum);
  }
  if (result.checkpoint.empty()) result.checkpoint = ckpt_file;  // resumed an already finished run
  return result;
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
