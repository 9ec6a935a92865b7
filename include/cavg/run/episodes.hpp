// Running episodes with a fixed controller and turning them into the metrics of method.md
// section 5; the space-time recorder of interface.md.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/common/files.hpp"
#include "cavg/env/multi_agent_env.hpp"

namespace cavg::run {

/// Metrics of one episode over its controlled horizon (after warm-up).
struct EpisodeMetrics {
  std::uint64_t seed = 0;
  int steps = 0;
  double velocity_mean_mps = 0.0;    ///< time mean of the all-vehicle mean speed
  double accel_abs_mean_mps2 = 0.0;  ///< time mean of the CAVs' mean |acceleration|
  double return_sum = 0.0;           ///< undiscounted sum of the shared reward
  int collisions = 0;
  double outflow_vph = 0.0;          ///< vehicles leaving the network per hour
  double waiting_mean = 0.0;         ///< time mean of the vehicles waiting to enter (StepInfo)
  /// Time mean of the mean speed with the vehicles waiting to enter counted at 0 m/s: on open
  /// networks holding traffic outside cannot raise it (equal to velocity_mean_mps when none wait).
  double velocity_with_waiting_mps = 0.0;
  double min_time_headway_s = 0.0;   ///< minimum CAV time headway seen (0 = none measured)
  long arrived = 0;                  ///< vehicles that left the network
  double travel_time_mean_s = 0.0;   ///< mean travel time of those (0 = none arrived)
  int teleports = 0;                 ///< vehicles SUMO teleported
};

/// Accumulates EpisodeMetrics step by step.
class EpisodeAccumulator {
 public:
  void begin(std::uint64_t seed);
  /// Adds the step that produced `out`.
  void add(const env::EnvOutput& out);
  /// Metrics so far; `step_s` converts steps into time for the outflow.
  EpisodeMetrics finish(double step_s) const;

 private:
  EpisodeMetrics m_;
  double speed_sum_ = 0, accel_sum_ = 0;
  long arrived_ = 0;
  double travel_sum_s_ = 0;
  double waiting_sum_ = 0, speed_waiting_sum_ = 0;
  bool have_headway_ = false;
};

/// Aggregate over episodes (mean and population std across episodes).
struct Summary {
  int episodes = 0;
  double velocity_mean_mps = 0, velocity_std_mps = 0;
  double accel_abs_mean_mps2 = 0, accel_abs_std_mps2 = 0;
  double return_mean = 0, return_std = 0;
  int collisions = 0;
  double outflow_vph = 0;
  double waiting_mean = 0;  ///< mean over episodes of EpisodeMetrics::waiting_mean
  double velocity_with_waiting_mps = 0;  ///< mean over episodes of the same field
  double min_time_headway_s = 0;
  /// Mean travel time of the vehicles that arrived, over every episode's arrivals together.
  double travel_time_mean_s = 0;
  int teleports = 0;
  std::vector<EpisodeMetrics> per_episode;
};
Summary summarize(const std::vector<EpisodeMetrics>& eps);

/// spacetime.csv writer: the exact header of interface.md, one row per vehicle per recorded step.
/// `time_s` is the time since control started (end of warm-up). The file appears under its final
/// name only on commit().
class SpacetimeWriter {
 public:
  static constexpr const char* kHeader =
      "episode,time_s,vehicle_id,kind,edge,lane,position_m,x_m,y_m,speed_mps,accel_mps2";
  /// `every` thins the output to every N-th step (N >= 1).
  SpacetimeWriter(const std::string& path, int every);
  void record(int episode, int step, double time_s, const env::MultiAgentEnv& env);
  void commit() { out_.commit(); }

 private:
  AtomicOutput out_;
  int every_;
  std::string line_;
};

/// Chooses the actions (max_agents) for the current output; not called while CAV control is off.
using PolicyFn = std::function<void(const env::EnvOutput&, Eigen::VectorXf& actions)>;

struct EpisodePlan {
  int episodes = 1;
  std::vector<std::uint64_t> seeds;  ///< one per episode
  double automation_on_s = 0.0;      ///< CAV control switches on at this time after warm-up
  bool cav_control = true;           ///< false: CAVs drive as humans throughout (IDM baseline)
  double step_s = 0.1;               ///< decision step (s)
  /// Polled every step; when it returns true, run_episodes() throws cavg::Stopped (nothing is
  /// committed). May be empty.
  std::function<bool()> stop_requested;
  /// Optional observer, called after each reset (step 0) and each step (e.g. `cavg replay`).
  std::function<void(int episode, int step, const env::EnvOutput& out)> on_step;
};

/// Runs the plan's episodes on `env`, recording into `spacetime` when given.
std::vector<EpisodeMetrics> run_episodes(env::MultiAgentEnv& env, const EpisodePlan& plan,
                                         const PolicyFn& policy, SpacetimeWriter* spacetime);

/// Episode seeds of a plan for evaluation: fresh seeds, distinct from training's.
std::vector<std::uint64_t> eval_seeds(std::uint64_t run_seed, int episodes);

/// Whose results a summary holds (cavg/common/identity.hpp): `run_id` of the directory the results
/// belong to (a training run for its eval/, else the results directory), `policy_run_id` of the
/// trained run whose policy was evaluated. Empty members are left out of summary.json.
struct SummaryIds {
  std::string run_id, policy_run_id;
};

/// summary.json text (interface.md keys), ending with the members of `ids`.
std::string summary_json(const Summary& s, const Config& cfg, const std::string& method,
                         const std::string& sumo_version, const SummaryIds& ids = {});

/// sumo.txt text: version and the exact argument list, one per line.
std::string sumo_record(const std::string& version, const std::vector<std::string>& args);

}  // namespace cavg::run
