#include "rl/loop/training_loop.hpp"

#include <algorithm>
#include <chrono>
#include <utility>

#include "cavg/common/csv.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/run_layout.hpp"
#include "rl/loop/run_files.hpp"

namespace cavg::rl {

namespace {

using Clock = std::chrono::steady_clock;

const std::vector<StateField>& counter_schema() {
  static const std::vector<StateField> schema = {
      {"update", "", false}, {"episodes", "", false}, {"env_steps", "", false},
      {"wall_s", "", false}};
  return schema;
}

std::vector<StateField> counter_fields(const LoopCounters& c) {
  return {{"update", std::to_string(c.update), false},
          {"episodes", std::to_string(c.episodes), false},
          {"env_steps", std::to_string(c.env_steps), false},
          {"wall_s", format_number(c.wall_s), false}};
}

LoopCounters parse_counters(const std::vector<StateField>& f, const std::string& kind,
                            const std::string& file) {
  auto fail = [&](const std::string& why) {
    return InputError(file + ": not " + kind + " training checkpoint (" + why + ")");
  };
  LoopCounters c;
  try {
    c.update = std::stoi(f[0].value);
    c.episodes = std::stoi(f[1].value);
    c.env_steps = std::stoll(f[2].value);
    c.wall_s = std::stod(f[3].value);
  } catch (const std::logic_error&) {
    throw fail("bad counter");
  }
  if (c.update < 0 || c.episodes < 0 || c.env_steps < 0) throw fail("negative counter");
  return c;
}

nn::StateSchema blob_schema(const AlgorithmFormat& f) {
  return {f.magic, f.kind, counter_schema(), f.worker, f.group};
}

/// The checkpoint read back (worker 0): its tensors are in the algorithm, the rest is here.
struct LoopState {
  nn::StateBlob blob;
  LoopCounters counters;
};

LoopState load_checkpoint(const AlgorithmFormat& f, const std::vector<nn::StateTensors>& tensors,
                          const std::string& file) {
  const std::string text = nn::load_state_checkpoint(file, tensors, f.architecture, f.kind);
  LoopState s;
  s.blob = nn::decode_state_blob(blob_schema(f), text, file);
  s.counters = parse_counters(s.blob.head, f.kind, file);
  return s;
}

/// Makes the resumed state every worker's: worker 0 has read the checkpoint into `s` (the others
/// hold nothing yet); each worker gets the counters, the group fields and its own fields, then
/// worker 0's tensors. Returns the counters.
LoopCounters restore(TrainingAlgorithm& algo, const std::vector<nn::StateTensors>& tensors,
                     GradientReducer& group, LoopState& s, const std::string& file) {
  const AlgorithmFormat f = algo.format();
  AlgorithmState mine;
  if (group.size() > 1) {
    const bool writer = group.rank() == 0;
    std::vector<StateField> head = counter_fields(s.counters);
    head.insert(head.end(), s.blob.group.begin(), s.blob.group.end());
    std::string head_text = writer ? nn::pack_state_fields(head) : std::string();
    group.broadcast(head_text);
    std::vector<std::string> parts;
    if (writer)
      for (const auto& w : s.blob.workers) parts.push_back(nn::pack_state_fields(w));
    s.blob.workers.clear();  // the parts hold them now
    const std::string part = group.scatter(parts);
    std::vector<StateField> schema = counter_schema();
    schema.insert(schema.end(), f.group.begin(), f.group.end());
    head = nn::unpack_state_fields(schema, head_text, f.kind, file);
    s.counters = parse_counters(head, f.kind, file);
    mine.group.assign(head.begin() + static_cast<std::ptrdiff_t>(counter_schema().size()),
                      head.end());
    mine.worker = nn::unpack_state_fields(f.worker, part, f.kind, file);
  } else {
    mine.worker = std::move(s.blob.workers[0]);
  }
  algo.load_state(mine, s.counters, file);
  if (group.size() > 1)
    for (const nn::StateTensors& t : tensors) broadcast_parameters(group, *t.params, t.adam);
  return s.counters;
}

/// Collective: every worker's state into the checkpoint, which worker 0 writes.
void save_checkpoint(TrainingAlgorithm& algo, GradientReducer& group, const LoopCounters& c,
                     const std::string& file, const TrainOptions& opt) {
  const AlgorithmFormat f = algo.format();
  AlgorithmState st = algo.state();
  nn::StateBlob s;
  s.run_id = opt.run_id;
  s.config_hash = opt.config_hash;
  s.head = counter_fields(c);
  s.ranks = group.size();
  if (s.ranks > 1) {
    s.group = st.group;
    const std::vector<std::string> all = group.gather(nn::pack_state_fields(st.worker));
    if (group.rank() != 0) return;
    for (const std::string& part : all)
      s.workers.push_back(nn::unpack_state_fields(f.worker, part, f.kind, file));
  } else {
    s.workers.push_back(std::move(st.worker));
  }
  nn::save_state_checkpoint(file, st.tensors, f.architecture, nn::encode_state_blob(f.magic, s));
}

}  // namespace

std::string metrics_header_with(const std::vector<std::string>& columns) {
  std::vector<std::string> names = {"update",          "episodes",          "env_steps",
                                    "wall_s",          "return_mean",       "velocity_mean_mps",
                                    "accel_abs_mean_mps2", "collisions"};
  names.insert(names.end(), columns.begin(), columns.end());
  names.push_back("env_steps_per_s");
  std::string header = csv_row(names);
  header.pop_back();  // '\n'
  return header;
}

namespace {

// One run of the loop: the files of out_dir, the counters and the text of both CSVs.
class TrainingRun {
 public:
  TrainingRun(const LoopSettings& settings, TrainingAlgorithm& algo, const TrainOptions& options,
              GradientReducer& group)
      : settings_(settings),
        algo_(algo),
        options_(options),
        group_(group),
        writer_(group.rank() == 0),  // only worker 0 touches out_dir
        metrics_file_(RunLayout(options.out_dir).metrics()),
        seeds_file_(RunLayout(options.out_dir).seeds()),
        ckpt_file_(checkpoint_path(options.out_dir)),
        per_update_(algo.episodes_per_update()),
        tensors_(algo.state().tensors) {}

  TrainResult run() {
    start();
    while (result_.updates < result_.total_updates) {
      // Stop together, after the same update.
      if (any_worker(group_, options_.stop_requested && options_.stop_requested())) {
        save();
        result_.stopped = true;
        return result_;
      }
      step(result_.updates + 1);
    }
    if (result_.checkpoint.empty()) result_.checkpoint = ckpt_file_;  // resumed a finished run
    return result_;
  }

 private:
  // Validates a resume (worker 0) and restores every worker, or refuses to overwrite a run; then
  // writes the CSVs as they stand at the starting update.
  void start() {
    const std::string header = metrics_header_with(algo_.metrics_columns());
    const int ranks = group_.size();
    LoopState state;
    metrics_text_ = header + "\n";
    if (options_.resume && writer_) {
      const std::vector<std::string> lines = read_resume_metrics(
          options_.out_dir, metrics_file_, ckpt_file_, header, settings_.method);
      // Nothing in out_dir is modified before the resume inputs are validated.
      state = load_checkpoint(algo_.format(), tensors_, ckpt_file_);
      if (state.blob.ranks != ranks) {
        throw InputError(ckpt_file_ + ": written by a run of " + std::to_string(state.blob.ranks) +
                         " process(es); resume it with the same number (this run has " +
                         std::to_string(ranks) + ")");
      }
      metrics_text_ = kept_metrics(lines, state.counters.update, metrics_file_, ckpt_file_);
      if (options_.on_resume) options_.on_resume(state.counters.update);
    }
    if (options_.resume)
      start_ = restore(algo_, tensors_, group_, state, ckpt_file_);
    else if (writer_)
      refuse_existing_run(options_.out_dir, ckpt_file_);
    result_.total_updates = (settings_.episodes + per_update_ - 1) / per_update_;
    result_.updates = start_.update;
    result_.episodes = start_.episodes;
    result_.env_steps = start_.env_steps;
    // seeds.csv: the rows of the updates before a resume are regenerated from the seed
    // derivation (the same values the workers used) rather than read back.
    seeds_text_ =
        regenerated_seeds_csv(settings_.seed, start_.update, per_update_, settings_.episodes, ranks);
    if (writer_) {
      make_dirs(RunLayout(options_.out_dir).checkpoints());
      // On a resume the rows after the checkpoint are dropped.
      write_file_atomic(metrics_file_, metrics_text_);
      write_file_atomic(seeds_file_, seeds_text_);
    }
    session_start_ = Clock::now();
  }

  double wall_now() const {
    return start_.wall_s + std::chrono::duration<double>(Clock::now() - session_start_).count();
  }

  void save() {
    const LoopCounters c{result_.updates, result_.episodes, result_.env_steps, wall_now()};
    save_checkpoint(algo_, group_, c, ckpt_file_, options_);
    result_.checkpoint = ckpt_file_;
  }

  // Update k: the algorithm's update, every worker's episodes, the rows of both CSVs, and the
  // checkpoint when it is due.
  void step(int k) {
    const int first = result_.updates * per_update_;
    const int count = std::min(per_update_, settings_.episodes - first);
    const Clock::time_point t0 = Clock::now();
    const UpdateData data = algo_.update(k, first, count);
    // Every worker's episodes, in rank order.
    all_eps_.clear();
    std::int64_t new_steps = 0;
    for (const std::string& part : group_.all_gather(pack_episodes(data.env_steps, data.episodes)))
      new_steps += unpack_episodes(part, all_eps_);
    const std::vector<std::string> cells = algo_.metrics_cells(group_);
    const double update_wall = std::chrono::duration<double>(Clock::now() - t0).count();
    // Invariant: the workers hold the same parameters.
    std::vector<const nn::ParamStore*> synced;
    for (const nn::StateTensors& t : tensors_) synced.push_back(t.params);
    require_identical_parameters(group_, synced, "update " + std::to_string(k));
    if (options_.after_update)
      for (const nn::ParamStore* p : synced) options_.after_update(k, *p);

    result_.updates = k;
    result_.episodes += count * group_.size();
    result_.env_steps += new_steps;
    const run::Summary sum = run::summarize(all_eps_);
    result_.last_return_mean = sum.return_mean;
    std::vector<std::string> row = {
        std::to_string(k),          std::to_string(result_.episodes),
        std::to_string(result_.env_steps), format_number(wall_now()),
        format_number(sum.return_mean),    format_number(sum.velocity_mean_mps),
        format_number(sum.accel_abs_mean_mps2), std::to_string(sum.collisions)};
    row.insert(row.end(), cells.begin(), cells.end());
    row.push_back(format_number(update_wall > 0 ? new_steps / update_wall : 0.0));
    metrics_text_ += csv_row(row);
    for (std::size_t i = 0; i < all_eps_.size(); ++i) {  // the seeds the workers used
      seeds_text_ += seeds_row(k, static_cast<int>(i) / count,
                               first + static_cast<int>(i) % count, all_eps_[i].seed);
    }
    // metrics.csv first, then the checkpoint: a crash in between leaves extra rows, which a
    // resume drops (never a checkpoint ahead of the metrics).
    if (writer_) {
      write_file_atomic(metrics_file_, metrics_text_);
      write_file_atomic(seeds_file_, seeds_text_);
    }
    if (k % std::max(1, settings_.checkpoint_every) == 0 || k == result_.total_updates) save();
    if (options_.progress) options_.progress(k, result_.total_updates, sum.return_mean);
  }

  const LoopSettings settings_;
  TrainingAlgorithm& algo_;
  const TrainOptions& options_;
  GradientReducer& group_;
  const bool writer_;
  const std::string metrics_file_, seeds_file_, ckpt_file_;
  const int per_update_;
  const std::vector<nn::StateTensors> tensors_;  ///< the algorithm's stores (stable)
  LoopCounters start_;
  TrainResult result_;
  std::string metrics_text_, seeds_text_;
  Clock::time_point session_start_;
  std::vector<run::EpisodeMetrics> all_eps_;
};

}  // namespace

LoopSettings loop_settings(const Config& cfg) {
  return {cfg.seed, cfg.train.episodes, cfg.train.checkpoint_every, cfg.method.name};
}

TrainResult run_training(const LoopSettings& settings, TrainingAlgorithm& algo,
                         const TrainOptions& options) {
  GradientReducer single_process;
  GradientReducer& group = options.reducer ? *options.reducer : single_process;
  return TrainingRun(settings, algo, options, group).run();
}

}  // namespace cavg::rl
