// Run-directory plumbing shared by the on-policy and off-policy trainers: number formatting for
// metrics.csv, RNG state text for checkpoints, and the checks of --resume (internal header).
#pragma once

#include <random>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/run/episodes.hpp"

namespace cavg::rl {

/// Shortest round-trip text of a double (metrics.csv cells).
std::string format_number(double v);

/// The engine's state as text / read back (InputError naming `file` on a malformed state).
std::string rng_state(const std::mt19937_64& rng);
void set_rng_state(std::mt19937_64& rng, const std::string& state, const std::string& file);

/// Splits text into lines (without the '\n'); a trailing partial line is kept.
std::vector<std::string> split_lines(const std::string& text);

/// --resume checks that change nothing: `out` is a directory holding a metrics.csv with `header`
/// (a training run of `method`) and a checkpoint. Returns metrics.csv's lines. InputError naming
/// the file otherwise.
std::vector<std::string> read_resume_metrics(const std::string& out,
                                             const std::string& metrics_file,
                                             const std::string& ckpt_file,
                                             const std::string& header, const std::string& method);

/// metrics.csv text kept on resume: the header line and the first `update` data rows (rows after
/// the checkpoint are dropped and redone). InputError if the file holds fewer rows.
std::string kept_metrics(const std::vector<std::string>& lines, int update,
                         const std::string& metrics_file, const std::string& ckpt_file);

/// A fresh run refuses a directory that holds a training run with a checkpoint (InputError).
void refuse_existing_run(const std::string& out, const std::string& ckpt_file);

/// One worker's episodes of an update as bytes for GradientReducer::all_gather (exact; the same
/// binary runs on every worker): `steps` (its env steps), then the EpisodeMetrics structs.
std::string pack_episodes(std::int64_t steps, const std::vector<run::EpisodeMetrics>& eps);
/// Appends the episodes of a pack_episodes() string to `eps` and returns its step count.
std::int64_t unpack_episodes(const std::string& in, std::vector<run::EpisodeMetrics>& eps);

/// A seeds.csv row "update,rank,episode,seed\n".
std::string seeds_row(int update, int rank, int episode, std::uint64_t seed);

/// seeds.csv up to and including update `updates` (header first), regenerated from the seed
/// derivation rather than read back: update k holds episodes (k-1)*per_update .. (capped at
/// total_episodes) of every rank r, with seed derive_seed(run_seed, kTrainEpisodes, e, r).
std::string regenerated_seeds_csv(std::uint64_t run_seed, int updates, int per_update,
                                  int total_episodes, int ranks);

}  // namespace cavg::rl
