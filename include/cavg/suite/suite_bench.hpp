// `cavg bench --suite FILE [--jobs N]`: the projected wall time of a whole suite, from a few
// measured episodes of each (scenario, method) of it.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "cavg/suite/sweep.hpp"

namespace cavg::suite {

struct SuiteBenchOptions {
  int jobs = 1;            ///< probes run this many at a time, as the projected sweep would
  int probe_episodes = 3;  ///< training episodes of each probe (>= 2)
  std::string executable;  ///< the cavg binary; "" = this one
  std::string work_dir;    ///< probe run directories go below it
  std::function<void(const std::string&)> log;  ///< progress lines ("" = silent)
};

/// What the probe of one (scenario, method) measured. For a learning method: `cavg train` with
/// probe_episodes episodes and 1 evaluation episode, then `cavg eval` of 1 episode; for idm:
/// `cavg simulate` of 1 episode.
struct ProbeResult {
  std::string scenario, method;
  std::string run;                ///< the suite run it stands for (first seed and swept value)
  double train_first_s = 0.0;     ///< wall time to the first update (setup, warm start included)
  double train_episode_s = 0.0;   ///< mean wall time per later training episode, updates included
  double probe_total_s = 0.0;     ///< the probe's `train` (or `simulate`) process, start to exit
  double eval_episode_s = 0.0;    ///< one evaluation episode, process start included
  int runs = 0;                   ///< runs of the suite with this (scenario, method)
  double projected_run_s = 0.0;   ///< mean projected wall time of one of those runs
};

struct SuiteBenchResult {
  std::vector<ProbeResult> probes;
  std::vector<double> run_s;  ///< projected wall time of every run of the suite, in suite order
  double cpu_s = 0.0;         ///< sum of run_s
  double wall_s = 0.0;        ///< project_wall(run_s, jobs)
  double probe_wall_s = 0.0;  ///< how long the probing took
  int jobs = 1;
};

/// The wall time of running tasks of the given durations in order, each on the first free of
/// `jobs` workers (as run_sweep starts them).
double project_wall(const std::vector<double>& durations, int jobs);

/// Projected wall time of one run from its probe, for `episodes` training episodes and
/// `eval_episodes` evaluation episodes (plus `extra_eval_episodes` of extra evaluations):
/// learning methods: probe_total_s + (episodes - probe_episodes) * train_episode_s +
/// (eval_episodes - 1 + extra_eval_episodes) * eval_episode_s; idm: (eval_episodes +
/// extra_eval_episodes) * eval_episode_s.
double project_run(const ProbeResult& p, bool idm, int probe_episodes, int episodes,
                   int eval_episodes, int extra_eval_episodes);

/// Probes every (scenario, method) of `runs` and projects the whole suite. RuntimeError naming
/// the probe and its log if a probe fails.
SuiteBenchResult bench_suite(const Suite& suite, const std::vector<RunSpec>& runs,
                             const SuiteBenchOptions& opt);

}  // namespace cavg::suite
