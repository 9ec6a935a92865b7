#include "rl/loop/run_files.hpp"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <sstream>
#include <type_traits>

#include "cavg/common/csv.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/seeds.hpp"
#include "cavg/nn/checkpoint.hpp"
#include "cavg/rl/onpolicy/trainer.hpp"

namespace cavg::rl {

std::string format_number(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, res.ptr);
}

std::string rng_state(const std::mt19937_64& rng) {
  std::ostringstream os;
  os << rng;
  return os.str();
}

void set_rng_state(std::mt19937_64& rng, const std::string& state, const std::string& file) {
  std::istringstream is(state);
  std::mt19937_64 tmp;
  is >> tmp;
  if (is.fail())
    throw InputError(file + ": not a training checkpoint of this method (bad RNG state)");
  rng = tmp;
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::string::size_type pos = 0;
  while (pos < text.size()) {
    const std::string::size_type nl = text.find('\n', pos);
    if (nl == std::string::npos) {
      lines.push_back(text.substr(pos));
      break;
    }
    lines.push_back(text.substr(pos, nl - pos));
    pos = nl + 1;
  }
  return lines;
}

std::vector<std::string> read_resume_metrics(const std::string& out,
                                             const std::string& metrics_file,
                                             const std::string& ckpt_file,
                                             const std::string& header, const std::string& method) {
  if (!is_directory(out))
    throw InputError("--resume " + out + ": not a run directory (it does not exist)");
  if (!path_exists(metrics_file))
    throw InputError(metrics_file + ": missing; --resume needs a training run directory");
  std::vector<std::string> lines = split_lines(read_text_file(metrics_file));
  if (lines.empty() || lines[0] != header)
    throw InputError(metrics_file + ": not the metrics of a " + method +
                     " training run (header differs)");
  if (!path_exists(ckpt_file))
    throw InputError(ckpt_file + ": missing; --resume needs a checkpoint");
  return lines;
}

std::string kept_metrics(const std::vector<std::string>& lines, int update,
                         const std::string& metrics_file, const std::string& ckpt_file) {
  // Every line is a complete row: metrics.csv is written atomically.
  if (static_cast<int>(lines.size()) - 1 < update)
    throw InputError(metrics_file + ": holds " + std::to_string(lines.size() - 1) +
                     " rows but the checkpoint " + ckpt_file + " is at update " +
                     std::to_string(update));
  std::string text = lines[0] + "\n";
  for (int i = 1; i <= update; ++i) text += lines[i] + "\n";
  return text;
}

void refuse_existing_run(const std::string& out, const std::string& ckpt_file) {
  // A run that never wrote a checkpoint cannot be continued: its metrics.csv and seeds.csv are
  // rewritten from update 0.
  if (path_exists(ckpt_file))
    throw InputError(out +
                     ": already holds a training run with a checkpoint; use --resume or another "
                     "--out");
}

static_assert(std::is_trivially_copyable_v<run::EpisodeMetrics>);

std::string pack_episodes(std::int64_t steps, const std::vector<run::EpisodeMetrics>& eps) {
  std::string out(sizeof(steps) + eps.size() * sizeof(run::EpisodeMetrics), '\0');
  std::memcpy(out.data(), &steps, sizeof(steps));
  if (!eps.empty())
    std::memcpy(out.data() + sizeof(steps), eps.data(), eps.size() * sizeof(eps[0]));
  return out;
}

std::int64_t unpack_episodes(const std::string& in, std::vector<run::EpisodeMetrics>& eps) {
  std::int64_t steps = 0;
  std::memcpy(&steps, in.data(), sizeof(steps));
  const std::size_t n = (in.size() - sizeof(steps)) / sizeof(run::EpisodeMetrics);
  const std::size_t old = eps.size();
  eps.resize(old + n);
  if (n > 0) std::memcpy(eps.data() + old, in.data() + sizeof(steps), n * sizeof(eps[0]));
  return steps;
}

std::string seeds_row(int update, int rank, int episode, std::uint64_t seed) {
  return csv_row({std::to_string(update), std::to_string(rank), std::to_string(episode),
                  std::to_string(seed)});
}

std::string regenerated_seeds_csv(std::uint64_t run_seed, int updates, int per_update,
                                  int total_episodes, int ranks) {
  std::string text = "update,rank,episode,seed\n";
  for (int k = 1; k <= updates; ++k) {
    const int first = (k - 1) * per_update;
    const int count = std::min(per_update, total_episodes - first);
    for (int r = 0; r < ranks; ++r) {
      for (int e = first; e < first + count; ++e) {
        text += seeds_row(k, r, e,
                          derive_seed(run_seed, SeedStream::kTrainEpisodes,
                                      static_cast<std::uint64_t>(e), static_cast<std::uint64_t>(r)));
      }
    }
  }
  return text;
}

CheckpointIdentity read_checkpoint_identity(const std::string& file) {
  const std::string blob = nn::read_checkpoint_blob(file);
  // The identity lines follow the state header (after the off-policy learner's step line), before
  // the counters: only the first lines are looked at, never the sized blocks after them.
  CheckpointIdentity id;
  std::size_t pos = 0;
  for (int i = 0; i < 4 && pos < blob.size(); ++i) {
    const std::size_t nl = blob.find('\n', pos);
    if (nl == std::string::npos) break;
    const std::string line = blob.substr(pos, nl - pos);
    pos = nl + 1;
    if (line.rfind("run_id ", 0) == 0)
      id.run_id = line.substr(7);
    else if (line.rfind("config_hash ", 0) == 0)
      id.config_hash = line.substr(12);
    else if (line.rfind("update ", 0) == 0)
      break;
  }
  return id;
}

}  // namespace cavg::rl
