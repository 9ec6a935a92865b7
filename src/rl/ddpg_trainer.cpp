// The off-policy training loop (ddpg, maddpg): one metrics row per episode (per round of one
// episode on every worker in a data-parallel run), gradient steps at env steps.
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
#include <charconv>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/seeds.hpp"
#include "cavg/nn/param_store.hpp"
#include "cavg/nn/noise.hpp"
#include "cavg/rl/ddpg.hpp"
#include "run_files.hpp"

namespace cavg::rl {

namespace {

using Clock = std::chrono::steady_clock;
constexpr const char* kBlobMagic = "cavg-rl-offpolicy-state 1";

/// One worker's part of the checkpoint.
struct WorkerState {
  std::string act_rng, sample_rng;
  std::string replay;  // ReplayBuffer::serialize() image
};

struct RunState {
  int update = 0;
  int episodes = 0;
  std::int64_t env_steps = 0;
  std::int64_t sync_steps = 0;  ///< lockstep steps of one worker (= env_steps for one worker)
  double wall_s = 0.0;
  int ranks = 1;
  std::vector<WorkerState> workers{1};  ///< worker 0 first
};

std::string encode_state(const RunState& s) {
  std::ostringstream os;
  const WorkerState& w0 = s.workers[0];
  os << kBlobMagic << "\nupdate " << s.update << "\nepisodes " << s.episodes << "\nenv_steps "
     << s.env_steps << "\nwall_s " << format_number(s.wall_s) << "\nact_rng " << w0.act_rng
     << "\nsample_rng " << w0.sample_rng << "\nreplay " << w0.replay.size() << "\n";
  std::string out = os.str() + w0.replay;
  if (s.ranks > 1) {
    out += "ranks " + std::to_string(s.ranks) + "\nsync_steps " + std::to_string(s.sync_steps) +
           "\n";
    for (int r = 1; r < s.ranks; ++r) {
      const WorkerState& w = s.workers[r];
      const std::string tag = "." + std::to_string(r);
      out += "act_rng" + tag + " " + w.act_rng + "\nsample_rng" + tag + " " + w.sample_rng +
             "\nreplay" + tag + " " + std::to_string(w.replay.size()) + "\n" + w.replay;
    }
  }
  return out;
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
  auto field = [&](const std::string& key) {
    const std::string l = line();
    const std::string prefix = key + " ";
    if (l.compare(0, prefix.size(), prefix) != 0) throw fail("missing " + key);
    return l.substr(prefix.size());
  };
  auto bytes = [&](const std::string& key) {
    std::size_t n = 0;
    try {
      n = std::stoull(field(key));
    } catch (const std::logic_error&) {
      throw fail("bad " + key + " size");
    }
    if (blob.size() - pos < n) throw fail("replay buffer size mismatch");
    std::string b = blob.substr(pos, n);
    pos += n;
    return b;
  };
  if (line() != kBlobMagic) throw fail("bad state header");
  RunState s;
  try {
    s.update = std::stoi(field("update"));
    s.episodes = std::stoi(field("episodes"));
    s.env_steps = std::stoll(field("env_steps"));
    s.wall_s = std::stod(field("wall_s"));
    s.workers[0].act_rng = field("act_rng");
    s.workers[0].sample_rng = field("sample_rng");
  } catch (const std::logic_error&) {
    throw fail("bad counter");
  }
  s.workers[0].replay = bytes("replay");
  s.sync_steps = s.env_steps;
  if (pos < blob.size()) {  // a data-parallel run's workers 1..K-1
    try {
      s.ranks = std::stoi(field("ranks"));
      s.sync_steps = std::stoll(field("sync_steps"));
    } catch (const std::logic_error&) {
      throw fail("bad ranks");
    }
    if (s.ranks < 2 || s.sync_steps < 0) throw fail("bad ranks");
    for (int r = 1; r < s.ranks; ++r) {
      const std::string tag = "." + std::to_string(r);
      WorkerState w;
      w.act_rng = field("act_rng" + tag);
      w.sample_rng = field("sample_rng" + tag);
      w.replay = bytes("replay" + tag);
      s.workers.push_back(std::move(w));
    }
    if (pos != blob.size()) throw fail("trailing bytes");
  }
  if (s.update < 0 || s.episodes < 0 || s.env_steps < 0) throw fail("negative counter");
  return s;
}

// A worker's RNG states and replay as one string (for gather/scatter) and back.
std::string pack_worker(const WorkerState& w) {
  return w.act_rng + "\n" + w.sample_rng + "\n" + w.replay;
}

WorkerState unpack_worker(const std::string& in, const std::string& file) {
  const std::size_t a = in.find('\n');
  const std::size_t b = a == std::string::npos ? a : in.find('\n', a + 1);
  if (b == std::string::npos) throw InputError(file + ": malformed worker state");
  return WorkerState{in.substr(0, a), in.substr(a + 1, b - a - 1), in.substr(b + 1)};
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
  GradientReducer single_process;
  GradientReducer& group = options.reducer ? *options.reducer : single_process;
  const int rank = group.rank(), ranks = group.size();
  const bool writer = rank == 0;  // only worker 0 touches out_dir
  const std::string& out = options.out_dir;
  const std::string metrics_file = path_join(out, "metrics.csv");
  const std::string seeds_file = path_join(out, "seeds.csv");
  const std::string ckpt_file = checkpoint_path(out);
  const std::string header = off_policy_metrics_header();
  const auto r64 = static_cast<std::uint64_t>(rank);

  OffPolicyLearner learner(settings, derive_seed(cfg.seed, SeedStream::kInit, 0));
  if (options.reducer) learner.set_reducer(options.reducer);
  ReplayBuffer replay(cfg.train.replay_size, dims.max_agents, dims.obs_dim);
  std::mt19937_64 act_rng(derive_seed(cfg.seed, SeedStream::kPolicy, 0, r64));
  std::mt19937_64 sample_rng(derive_seed(cfg.seed, SeedStream::kMinibatch, 0, r64));

  RunState state;
  std::string metrics_text = header + "\n";
  if (options.resume && writer) {
    const std::vector<std::string> lines =
        read_resume_metrics(out, metrics_file, ckpt_file, header, cfg.method.name);
    // Nothing in out_dir is modified before the resume inputs are validated.
    const std::string blob = learner.load(ckpt_file);
    state = decode_state(blob, ckpt_file);
    if (state.ranks != ranks) {
      throw InputError(ckpt_file + ": written by a run of " + std::to_string(state.ranks) +
                       " process(es); resume it with the same number (this run has " +
                       std::to_string(ranks) + ")");
    }
    metrics_text = kept_metrics(lines, state.update, metrics_file, ckpt_file);
    if (options.on_resume) options.on_resume(state.update);
  }
  if (options.resume) {
    WorkerState mine;
    if (ranks > 1) {  // worker 0 validated and loaded; the others receive its counters and theirs
      std::vector<std::string> parts;
      if (writer) {
        for (const WorkerState& w : state.workers) parts.push_back(pack_worker(w));
        state.workers.clear();  // the parts hold them now
      }
      mine = unpack_worker(group.scatter(parts), ckpt_file);
      // The counters: worker 0's values, the others add zeros (exact).
      std::vector<double> c = {static_cast<double>(state.update),
                               static_cast<double>(state.episodes),
                               static_cast<double>(state.env_steps),
                               static_cast<double>(state.sync_steps), state.wall_s};
      if (!writer) std::fill(c.begin(), c.end(), 0.0);
      group.sum(c);
      state.update = static_cast<int>(c[0]);
      state.episodes = static_cast<int>(c[1]);
      state.env_steps = static_cast<std::int64_t>(c[2]);
      state.sync_steps = static_cast<std::int64_t>(c[3]);
      state.wall_s = c[4];
      broadcast_parameters(group, learner.actor_params(), &learner.actor_adam());
      broadcast_parameters(group, learner.critic_params(), &learner.critic_adam());
      broadcast_parameters(group, learner.target_actor_params(), nullptr);
      broadcast_parameters(group, learner.target_critic_params(), nullptr);
    } else {
      mine = std::move(state.workers[0]);
    }
    replay.deserialize(mine.replay, ckpt_file);
    set_rng_state(act_rng, mine.act_rng, ckpt_file);
    set_rng_state(sample_rng, mine.sample_rng, ckpt_file);
  } else if (writer) {
    refuse_existing_run(out, ckpt_file);
  }

  TrainResult result;
  result.total_updates = cfg.train.episodes;
  result.updates = state.update;
  result.episodes = state.episodes;
  result.env_steps = state.env_steps;
  std::int64_t sync_steps = state.sync_steps;

  // seeds.csv: the rows before a resume are regenerated from the seed derivation.
  std::string seeds_text = regenerated_seeds_csv(cfg.seed, state.update, 1, cfg.train.episodes,
                                                 ranks);
  if (writer) {
    make_dirs(path_join(out, "checkpoints"));
    write_file_atomic(metrics_file, metrics_text);
    write_file_atomic(seeds_file, seeds_text);
  }

  const Clock::time_point session_start = Clock::now();
  const double wall_base = state.wall_s;
  auto wall_now = [&]() {
    return wall_base + std::chrono::duration<double>(Clock::now() - session_start).count();
  };
  // Collective: every worker's RNG states and replay go into worker 0's checkpoint.
  auto save = [&]() {
    RunState s;
    s.update = result.updates;
    s.episodes = result.episodes;
    s.env_steps = result.env_steps;
    s.sync_steps = sync_steps;
    s.wall_s = wall_now();
    s.ranks = ranks;
    WorkerState w{rng_state(act_rng), rng_state(sample_rng), replay.serialize()};
    if (ranks > 1) {
      std::vector<std::string> all = group.gather(pack_worker(w));
      if (writer) {
        s.workers.clear();
        for (const std::string& part : all) s.workers.push_back(unpack_worker(part, ckpt_file));
      }
    } else {
      s.workers[0] = std::move(w);
    }
    if (writer) learner.save(ckpt_file, encode_state(s));
    result.checkpoint = ckpt_file;
  };

  const int a = dims.max_agents;
  const float scale = 0.5f * (dims.action_max - dims.action_min);
  const float offset = 0.5f * (dims.action_max + dims.action_min);
  const float noise_std = static_cast<float>(cfg.train.exploration_std);
  nn::TemporalNoise noise(cfg.train.noise_anticorrelation);
  const float reward_scale = static_cast<float>(cfg.train.reward_scale);  // learner's reward
  const double step_s = cfg.env.sim_step_s * cfg.env.sims_per_step;
  env::RowMatXf obs(a, dims.obs_dim);
  Eigen::VectorXf alive(a), u(a), applied(a);
  ReplayBatch batch;
  run::EpisodeAccumulator acc;
  std::vector<run::EpisodeMetrics> all_eps;
  std::vector<double> flag(1);  // the per-step "episode over" count, reused (no allocation)

  while (result.updates < result.total_updates) {
    // Stop together, after the same update.
    const bool stop = any_worker(group, options.stop_requested && options.stop_requested());
    if (stop) {
      save();
      result.stopped = true;
      return result;
    }
    const int e = result.updates;  // one episode per worker per update
    const int k = e + 1;
    const Clock::time_point t0 = Clock::now();
    const bool exploring = sync_steps < cfg.train.warm_start_steps;
    OffPolicyStats stats;
    const std::uint64_t seed =
        derive_seed(cfg.seed, SeedStream::kTrainEpisodes, static_cast<std::uint64_t>(e), r64);
    const env::EnvOutput* cur = &env.reset(seed);
    noise.reset();
    acc.begin(seed);
    std::int64_t new_steps = 0;
    bool active = true;  // this worker's episode is still running
    for (int t = 0;; ++t) {
      if (active) {
        obs = cur->obs;
        alive = cur->alive;
        if (sync_steps < cfg.train.warm_start_steps && cfg.train.warm_start_uniform) {
          for (int i = 0; i < a; ++i) u(i) = 2.0f * nn::uniform01(act_rng) - 1.0f;
        } else {
          // The warm start (unless uniform) already acts with the untrained actor, whose output
          // is near the action centre, plus the exploration noise.
          learner.act(*cur, u);
          for (int i = 0; i < a; ++i) {
            u(i) = std::clamp(u(i) + noise_std * noise.next(act_rng, static_cast<std::size_t>(i)),
                              -1.0f, 1.0f);
          }
        }
        for (int i = 0; i < a; ++i) {
          if (alive(i) < 0.5f) u(i) = 0.0f;
          applied(i) = std::clamp(offset + scale * u(i), dims.action_min, dims.action_max);
        }
        const env::EnvOutput& nx = env.step(applied);
        if (!std::isfinite(nx.reward)) {
          throw RuntimeError("off-policy training: non-finite reward at step " +
                             std::to_string(t + 1) + " of episode " + std::to_string(e) +
                             (ranks > 1 ? " on worker " + std::to_string(rank) : ""));
        }
        acc.add(nx);
        ++new_steps;
        const bool terminal = nx.done && nx.collided;
        replay.add(obs, alive, u, nx.reward * reward_scale, nx.obs, nx.alive, terminal);
        if (nx.done || t + 1 >= dims.horizon) active = false;
        cur = &nx;
      }
      ++sync_steps;
      if (sync_steps > cfg.train.warm_start_steps &&
          sync_steps % cfg.train.update_every_steps == 0) {
        const bool ready = replay.size() >= cfg.train.batch_size;
        if (ready) replay.sample(cfg.train.batch_size, sample_rng, batch);
        if (ready || ranks > 1) {
          const OffPolicyStats step = learner.update(batch, ready);
          if (step.grad_steps > 0) stats.accumulate(step);
        }
      }
      if (ranks == 1) {
        if (!active) break;
      } else {  // the round ends with the last worker's episode
        flag[0] = active ? 0.0 : 1.0;
        group.sum(flag);
        if (flag[0] > ranks - 0.5) break;
      }
    }
    const run::EpisodeMetrics m = acc.finish(step_s);
    // Every worker's episode, in rank order, and the replay sizes summed.
    all_eps.clear();
    std::int64_t round_steps = 0;
    for (const std::string& part : group.all_gather(pack_episodes(new_steps, {m})))
      round_steps += unpack_episodes(part, all_eps);
    std::vector<double> stored = {static_cast<double>(replay.size())};
    group.sum(stored);
    require_identical_parameters(group,
                                 {&learner.actor_params(), &learner.critic_params(),
                                  &learner.target_actor_params(), &learner.target_critic_params()},
                                 "update " + std::to_string(k));
    const double update_wall = std::chrono::duration<double>(Clock::now() - t0).count();
    if (options.after_update) {
      options.after_update(k, learner.actor_params());
      options.after_update(k, learner.critic_params());
      options.after_update(k, learner.target_actor_params());
      options.after_update(k, learner.target_critic_params());
    }
    result.updates = k;
    result.episodes += ranks;
    result.env_steps += round_steps;
    const run::Summary sum = run::summarize(all_eps);
    result.last_return_mean = sum.return_mean;

    std::string row = std::to_string(k) + "," + std::to_string(result.episodes) + "," +
                      std::to_string(result.env_steps) + "," + format_number(wall_now()) + "," +
                      format_number(sum.return_mean) + "," + format_number(sum.velocity_mean_mps) +
                      "," + format_number(sum.accel_abs_mean_mps2) + "," +
                      std::to_string(sum.collisions);
    for (double v : {stats.critic_loss, stats.actor_loss, stats.q_mean, stats.target_mean,
                     stats.critic_grad_norm, stats.actor_grad_norm}) {
      row += "," + format_number(v);
    }
    row += "," + std::to_string(stats.grad_steps) + "," +
           std::to_string(static_cast<std::int64_t>(stored[0])) + "," + (exploring ? "1" : "0");
    row += "," + format_number(update_wall > 0 ? round_steps / update_wall : 0.0);
    metrics_text += row + "\n";
    for (const run::EpisodeMetrics& ep : all_eps) {
      seeds_text += seeds_row(k, static_cast<int>(&ep - all_eps.data()), e, ep.seed);
    }
    // metrics.csv first, then the checkpoint (a resume drops rows after the checkpoint).
    if (writer) {
      write_file_atomic(metrics_file, metrics_text);
      write_file_atomic(seeds_file, seeds_text);
    }
    if (k % std::max(1, cfg.train.checkpoint_every) == 0 || k == result.total_updates) save();
    if (options.progress) options.progress(k, result.total_updates, sum.return_mean);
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
