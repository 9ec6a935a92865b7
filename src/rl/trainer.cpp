#include "cavg/rl/trainer.hpp"

#include <charconv>
#include <chrono>
#include <cstring>
#include <memory>
#include <sstream>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/seeds.hpp"
#include "cavg/nn/checkpoint.hpp"
#include "run_files.hpp"
#include "runner.hpp"

namespace cavg::rl {

namespace {

using Clock = std::chrono::steady_clock;
constexpr const char* kBlobMagic = "cavg-rl-ppo-state 1";

/// Counters and RNG states stored in the checkpoint blob. act_rng/mb_rng are worker 0's (the only
/// ones of a single-process run); a data-parallel run adds "ranks K" and the states of workers
/// 1..K-1 as "act_rng.<r>"/"mb_rng.<r>" lines.
struct RunState {
  int update = 0;
  int episodes = 0;
  std::int64_t env_steps = 0;
  double wall_s = 0.0;
  std::string act_rng, mb_rng;
  int ranks = 1;
  std::vector<std::string> rank_act_rngs, rank_mb_rngs;  ///< workers 1..ranks-1
};

std::string encode_state(const RunState& s) {
  std::ostringstream os;
  os << kBlobMagic << "\n"
     << "update " << s.update << "\nepisodes " << s.episodes << "\nenv_steps " << s.env_steps
     << "\nwall_s " << format_number(s.wall_s) << "\nact_rng " << s.act_rng << "\nmb_rng "
     << s.mb_rng << "\n";
  if (s.ranks > 1) {
    os << "ranks " << s.ranks << "\n";
    for (int r = 1; r < s.ranks; ++r) {
      os << "act_rng." << r << " " << s.rank_act_rngs[r - 1] << "\nmb_rng." << r << " "
         << s.rank_mb_rngs[r - 1] << "\n";
    }
  }
  return os.str();
}

RunState decode_state(const std::string& blob, const std::string& file) {
  std::istringstream is(blob);
  std::string line;
  RunState s;
  auto fail = [&](const std::string& why) {
    return InputError(file + ": not a PPO training checkpoint (" + why + ")");
  };
  if (!std::getline(is, line) || line != kBlobMagic) throw fail("bad state header");
  auto field = [&](const char* key) {
    if (!std::getline(is, line)) throw fail(std::string("missing ") + key);
    const std::string prefix = std::string(key) + " ";
    if (line.compare(0, prefix.size(), prefix) != 0) throw fail(std::string("missing ") + key);
    return line.substr(prefix.size());
  };
  try {
    s.update = std::stoi(field("update"));
    s.episodes = std::stoi(field("episodes"));
    s.env_steps = std::stoll(field("env_steps"));
    s.wall_s = std::stod(field("wall_s"));
  } catch (const std::logic_error&) {
    throw fail("bad counter");
  }
  s.act_rng = field("act_rng");
  s.mb_rng = field("mb_rng");
  if (s.update < 0 || s.episodes < 0 || s.env_steps < 0) throw fail("negative counter");
  if (is.peek() != std::char_traits<char>::eof()) {
    try {
      s.ranks = std::stoi(field("ranks"));
    } catch (const std::logic_error&) {
      throw fail("bad ranks");
    }
    if (s.ranks < 1) throw fail("bad ranks");
    for (int r = 1; r < s.ranks; ++r) {
      s.rank_act_rngs.push_back(field(("act_rng." + std::to_string(r)).c_str()));
      s.rank_mb_rngs.push_back(field(("mb_rng." + std::to_string(r)).c_str()));
    }
  }
  return s;
}

}  // namespace

std::string metrics_header() {
  std::string h =
      "update,episodes,env_steps,wall_s,return_mean,velocity_mean_mps,"
      "accel_abs_mean_mps2,collisions";
  for (const std::string& n : PpoStats::names()) h += "," + n;
  h += ",log_std_mean,env_steps_per_s";
  return h;
}

std::string checkpoint_path(const std::string& run_dir) {
  return path_join(path_join(run_dir, "checkpoints"), "latest.ckpt");
}

TrainResult train(const Config& cfg, env::MultiAgentEnv& env, const TrainOptions& options) {
  if (!is_on_policy_method(cfg.method.name)) {
    make_policy(cfg, env.dims(), 0);  // throws the ConfigError naming method.name
  }
  if (cfg.train.episodes_per_update < 1 || cfg.train.episodes < 1) {
    throw ConfigError(cfg.source, "train.episodes_per_update",
                      "train.episodes and train.episodes_per_update must be >= 1");
  }
  GradientReducer single_process;
  GradientReducer& group = options.reducer ? *options.reducer : single_process;
  const int rank = group.rank(), ranks = group.size();
  const bool writer = rank == 0;  // only worker 0 touches out_dir
  const std::string& out = options.out_dir;
  const std::string metrics_file = path_join(out, "metrics.csv");
  const std::string seeds_file = path_join(out, "seeds.csv");
  const std::string ckpt_file = checkpoint_path(out);
  const std::string header = metrics_header();
  const int per_update = cfg.train.episodes_per_update;

  OnPolicyRunner runner(cfg, env, rank);
  if (options.reducer) runner.learner().set_reducer(options.reducer);
  ActorCritic& policy = runner.policy();
  const std::string arch = policy.architecture();

  RunState state;
  std::string metrics_text = header + "\n";
  if (options.resume && writer) {
    const std::vector<std::string> lines =
        read_resume_metrics(out, metrics_file, ckpt_file, header, cfg.method.name);
    const std::string blob =
        nn::load_checkpoint(ckpt_file, policy.params(), &runner.learner().adam(), arch);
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
    if (ranks > 1) {  // worker 0 validated and loaded; the others receive its state
      std::string blob = writer ? encode_state(state) : std::string();
      group.broadcast(blob);
      if (!writer) state = decode_state(blob, ckpt_file);
      broadcast_parameters(group, policy.params(), &runner.learner().adam());
    }
    set_rng_state(runner.act_rng(), rank == 0 ? state.act_rng : state.rank_act_rngs[rank - 1],
                  ckpt_file);
    set_rng_state(runner.learner().rng(), rank == 0 ? state.mb_rng : state.rank_mb_rngs[rank - 1],
                  ckpt_file);
  } else if (writer) {
    refuse_existing_run(out, ckpt_file);
  }

  TrainResult result;
  result.total_updates = (cfg.train.episodes + per_update - 1) / per_update;
  result.updates = state.update;
  result.episodes = state.episodes;
  result.env_steps = state.env_steps;

  // seeds.csv: the rows of the updates before a resume are regenerated from the seed derivation
  // (the same values the workers used) rather than read back.
  std::string seeds_text =
      regenerated_seeds_csv(cfg.seed, state.update, per_update, cfg.train.episodes, ranks);
  if (writer) {
    make_dirs(path_join(out, "checkpoints"));
    // On a resume the rows after the checkpoint are dropped.
    write_file_atomic(metrics_file, metrics_text);
    write_file_atomic(seeds_file, seeds_text);
  }

  const Clock::time_point session_start = Clock::now();
  const double wall_base = state.wall_s;
  auto wall_now = [&]() {
    return wall_base + std::chrono::duration<double>(Clock::now() - session_start).count();
  };
  // Collective: every worker's RNG states go into worker 0's checkpoint.
  auto save = [&]() {
    RunState s;
    s.update = result.updates;
    s.episodes = result.episodes;
    s.env_steps = result.env_steps;
    s.wall_s = wall_now();
    s.act_rng = rng_state(runner.act_rng());
    s.mb_rng = rng_state(runner.learner().rng());
    s.ranks = ranks;
    if (ranks > 1) {
      const std::vector<std::string> all = group.all_gather(s.act_rng + "\n" + s.mb_rng);
      for (int r = 1; r < ranks; ++r) {
        const std::string::size_type nl = all[r].find('\n');
        s.rank_act_rngs.push_back(all[r].substr(0, nl));
        s.rank_mb_rngs.push_back(all[r].substr(nl + 1));
      }
    }
    if (writer) {
      nn::save_checkpoint(ckpt_file, policy.params(), &runner.learner().adam(), arch,
                          encode_state(s));
    }
    result.checkpoint = ckpt_file;
  };

  std::vector<run::EpisodeMetrics> all_eps;
  while (result.updates < result.total_updates) {
    // Stop together, after the same update.
    const bool stop = any_worker(group, options.stop_requested && options.stop_requested());
    if (stop) {
      save();
      result.stopped = true;
      return result;
    }
    const int k = result.updates + 1;
    const int first = result.updates * per_update;
    const int count = std::min(per_update, cfg.train.episodes - first);
    const Clock::time_point t0 = Clock::now();
    const std::int64_t steps_before = runner.steps;
    const std::vector<run::EpisodeMetrics> eps = runner.collect(first, count);
    const PpoStats stats = runner.update(k);

    // Every worker's episodes, in rank order.
    all_eps.clear();
    std::int64_t new_steps = 0;
    for (const std::string& part :
         group.all_gather(pack_episodes(runner.steps - steps_before, eps)))
      new_steps += unpack_episodes(part, all_eps);
    const double update_wall = std::chrono::duration<double>(Clock::now() - t0).count();
    // Invariant: the workers hold the same parameters.
    require_identical_parameters(group, {&policy.params()}, "update " + std::to_string(k));
    if (options.after_update) options.after_update(k, policy.params());

    result.updates = k;
    result.episodes += count * ranks;
    result.env_steps += new_steps;
    const run::Summary sum = run::summarize(all_eps);
    result.last_return_mean = sum.return_mean;

    std::string row = std::to_string(k) + "," + std::to_string(result.episodes) + "," +
                      std::to_string(result.env_steps) + "," + format_number(wall_now()) + "," +
                      format_number(sum.return_mean) + "," + format_number(sum.velocity_mean_mps) +
                      "," + format_number(sum.accel_abs_mean_mps2) + "," +
                      std::to_string(sum.collisions);
    for (double v : stats.values()) row += "," + format_number(v);
    row += "," + format_number(policy.log_std_mean());
    row += "," + format_number(update_wall > 0 ? new_steps / update_wall : 0.0);
    metrics_text += row + "\n";
    for (std::size_t i = 0; i < all_eps.size(); ++i) {  // the seeds the workers used
      seeds_text += seeds_row(k, static_cast<int>(i) / count, first + static_cast<int>(i) % count,
                              all_eps[i].seed);
    }
    // metrics.csv first, then the checkpoint: a crash in between leaves extra rows, which a
    // resume drops (never a checkpoint ahead of the metrics).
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

run::PolicyFn load_policy(const std::string& run_dir, const Config& cfg, const env::EnvDims& dims) {
  std::shared_ptr<ActorCritic> policy = make_policy(cfg, dims, 0);
  const std::string file = checkpoint_path(run_dir);
  if (!path_exists(file)) throw InputError(file + ": missing; not a trained run directory");
  nn::load_checkpoint(file, policy->params(), nullptr, policy->architecture());
  auto scratch = std::make_shared<ActOutput>();
  const float lo = dims.action_min, hi = dims.action_max;
  return [policy, scratch, lo, hi](const env::EnvOutput& out, Eigen::VectorXf& actions) {
    policy->act(out, nullptr, *scratch);
    actions = scratch->actions.cwiseMax(lo).cwiseMin(hi);
  };
}

}  // namespace cavg::rl
