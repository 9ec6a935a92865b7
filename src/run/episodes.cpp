#include "cavg/run/episodes.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

#include "cavg/common/csv.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/json.hpp"
#include "cavg/common/seeds.hpp"
#include "cavg/scenario/registry.hpp"

namespace cavg::run {

void EpisodeAccumulator::begin(std::uint64_t seed) {
  m_ = EpisodeMetrics{};
  m_.seed = seed;
  speed_sum_ = accel_sum_ = 0;
  arrived_ = 0;
  travel_sum_s_ = 0;
  waiting_sum_ = speed_waiting_sum_ = 0;
  have_headway_ = false;
}

void EpisodeAccumulator::add(const env::EnvOutput& out) {
  ++m_.steps;
  speed_sum_ += out.info.mean_speed_mps;
  accel_sum_ += out.info.cav_accel_abs_mps2;
  m_.return_sum += out.reward;
  m_.collisions += out.info.collisions;
  arrived_ += out.info.arrived;
  travel_sum_s_ += out.info.arrived_travel_s;
  m_.teleports += out.info.teleports;
  waiting_sum_ += out.info.waiting;
  speed_waiting_sum_ += env::speed_with_waiting_mps(out.info);
  if (out.info.min_time_headway_s > 0) {
    m_.min_time_headway_s = have_headway_ ? std::min(m_.min_time_headway_s,
                                                     out.info.min_time_headway_s)
                                          : out.info.min_time_headway_s;
    have_headway_ = true;
  }
}

EpisodeMetrics EpisodeAccumulator::finish(double step_s) const {
  EpisodeMetrics m = m_;
  if (m.steps > 0) {
    m.velocity_mean_mps = speed_sum_ / m.steps;
    m.accel_abs_mean_mps2 = accel_sum_ / m.steps;
    m.outflow_vph = static_cast<double>(arrived_) / (m.steps * step_s) * 3600.0;
    m.waiting_mean = waiting_sum_ / m.steps;
    m.velocity_with_waiting_mps = speed_waiting_sum_ / m.steps;
  }
  m.arrived = arrived_;
  m.travel_time_mean_s = arrived_ > 0 ? travel_sum_s_ / arrived_ : 0.0;
  return m;
}

namespace {

void mean_std(const std::vector<EpisodeMetrics>& eps, double EpisodeMetrics::*field, double& mean,
              double& stddev) {
  mean = stddev = 0;
  if (eps.empty()) return;
  for (const auto& e : eps) mean += e.*field;
  mean /= eps.size();
  for (const auto& e : eps) stddev += (e.*field - mean) * (e.*field - mean);
  stddev = std::sqrt(stddev / eps.size());
}

}  // namespace

Summary summarize(const std::vector<EpisodeMetrics>& eps) {
  Summary s;
  s.episodes = static_cast<int>(eps.size());
  s.per_episode = eps;
  mean_std(eps, &EpisodeMetrics::velocity_mean_mps, s.velocity_mean_mps, s.velocity_std_mps);
  mean_std(eps, &EpisodeMetrics::accel_abs_mean_mps2, s.accel_abs_mean_mps2,
           s.accel_abs_std_mps2);
  mean_std(eps, &EpisodeMetrics::return_sum, s.return_mean, s.return_std);
  double unused = 0;
  mean_std(eps, &EpisodeMetrics::outflow_vph, s.outflow_vph, unused);
  mean_std(eps, &EpisodeMetrics::waiting_mean, s.waiting_mean, unused);
  mean_std(eps, &EpisodeMetrics::velocity_with_waiting_mps, s.velocity_with_waiting_mps, unused);
  bool have = false;
  long arrived = 0;
  double travel_sum_s = 0;
  for (const auto& e : eps) {
    s.collisions += e.collisions;
    s.teleports += e.teleports;
    arrived += e.arrived;
    travel_sum_s += e.travel_time_mean_s * e.arrived;
    if (e.min_time_headway_s > 0) {
      s.min_time_headway_s = have ? std::min(s.min_time_headway_s, e.min_time_headway_s)
                                  : e.min_time_headway_s;
      have = true;
    }
  }
  s.travel_time_mean_s = arrived > 0 ? travel_sum_s / arrived : 0.0;
  return s;
}

SpacetimeWriter::SpacetimeWriter(const std::string& path, int every)
    : out_(path), every_(std::max(1, every)) {
  out_.stream() << kHeader << '\n';
  line_.reserve(256);
}

namespace {

void append_number(std::string& s, double v, int decimals) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::fixed, decimals);
  s.append(buf, res.ptr);
}

}  // namespace

void SpacetimeWriter::record(int episode, int step, double time_s,
                             const env::MultiAgentEnv& env) {
  if (step % every_ != 0) return;
  const auto& vehicles = env.vehicles();
  const int n = env.vehicle_count();
  std::ostream& os = out_.stream();
  for (int i = 0; i < n; ++i) {
    const env::VehicleRecord& v = vehicles[i];
    line_.clear();
    line_ += std::to_string(episode);
    line_ += ',';
    append_number(line_, time_s, 2);
    line_ += ',';
    append_csv_field(line_, v.id);
    line_ += v.cav ? ",cav," : ",human,";
    append_csv_field(line_, v.edge);
    line_ += ',';
    line_ += std::to_string(v.lane);
    line_ += ',';
    append_number(line_, v.position_m, 3);
    line_ += ',';
    append_number(line_, v.x_m, 3);
    line_ += ',';
    append_number(line_, v.y_m, 3);
    line_ += ',';
    append_number(line_, v.speed_mps, 4);
    line_ += ',';
    append_number(line_, v.accel_mps2, 4);
    line_ += '\n';
    os << line_;
  }
}

std::vector<EpisodeMetrics> run_episodes(env::MultiAgentEnv& env, const EpisodePlan& plan,
                                         const PolicyFn& policy, SpacetimeWriter* spacetime) {
  if (static_cast<int>(plan.seeds.size()) < plan.episodes)
    throw RuntimeError("episode plan has fewer seeds than episodes");
  std::vector<EpisodeMetrics> result;
  Eigen::VectorXf actions = Eigen::VectorXf::Zero(env.dims().max_agents);
  EpisodeAccumulator acc;
  for (int ep = 0; ep < plan.episodes; ++ep) {
    const bool switch_later = plan.cav_control && plan.automation_on_s > 0;
    env.set_cav_control(plan.cav_control && !switch_later);
    const env::EnvOutput* out = &env.reset(plan.seeds[ep]);
    acc.begin(plan.seeds[ep]);
    int step = 0;
    if (plan.on_step) plan.on_step(ep, step, *out);
    while (!out->done) {
      if (plan.stop_requested && plan.stop_requested())
        throw Stopped("stopped in episode " + std::to_string(ep + 1) + " of " +
                          std::to_string(plan.episodes),
                      130);
      const double t_s = step * plan.step_s;
      if (switch_later && t_s + 1e-9 >= plan.automation_on_s) env.set_cav_control(true);
      if (plan.cav_control && (!switch_later || t_s + 1e-9 >= plan.automation_on_s)) {
        policy(*out, actions);
      } else {
        actions.setZero();
      }
      out = &env.step(actions);
      ++step;
      acc.add(*out);
      if (spacetime) spacetime->record(ep, step, step * plan.step_s, env);
      if (plan.on_step) plan.on_step(ep, step, *out);
    }
    result.push_back(acc.finish(plan.step_s));
  }
  return result;
}

std::vector<std::uint64_t> eval_seeds(std::uint64_t run_seed, int episodes) {
  std::vector<std::uint64_t> s(episodes);
  for (int i = 0; i < episodes; ++i) s[i] = derive_seed(run_seed, SeedStream::kEvalEpisodes, i);
  return s;
}

std::string summary_json(const Summary& s, const Config& cfg, const std::string& method,
                         const std::string& sumo_version, const SummaryIds& ids) {
  JsonObject j;
  j.set("scenario", cfg.scenario.name)
      .set("method", method)
      .set("seed", static_cast<long long>(cfg.seed))
      .set("episodes", s.episodes)
      .set("velocity_mean_mps", s.velocity_mean_mps)
      .set("velocity_std_mps", s.velocity_std_mps)
      .set("accel_abs_mean_mps2", s.accel_abs_mean_mps2)
      .set("accel_abs_std_mps2", s.accel_abs_std_mps2)
      .set("return_mean", s.return_mean)
      .set("return_std", s.return_std)
      .set("collisions", s.collisions)
      .set("outflow_vph", s.outflow_vph)
      .set("waiting_to_enter_mean", s.waiting_mean)
      .set("velocity_with_waiting_mps", s.velocity_with_waiting_mps)
      .set("min_time_headway_s", s.min_time_headway_s)
      .set("target_speed_mps", cfg.env.target_speed_mps)
      .set("penetration", cfg.traffic.penetration)
      .set("automation_on_s", cfg.eval.automation_on_s)
      .set("sumo_version", sumo_version)
      .set("config_hash", config_hash(cfg));
  const scenario::ScenarioEntry& entry = scenario::scenario_entry(cfg);
  if (entry.config.open)  // the open networks' figures (scenarios.md section 8)
    j.set("travel_time_mean_s", s.travel_time_mean_s)
        .set("teleports", static_cast<long long>(s.teleports));
  if (entry.summary_fields)
    for (const auto& [key, value] : entry.summary_fields(cfg)) j.set(key, value);
  std::vector<double> returns, speeds;
  for (const auto& e : s.per_episode) {
    returns.push_back(e.return_sum);
    speeds.push_back(e.velocity_mean_mps);
  }
  j.set("episode_returns", returns).set("episode_velocity_mps", speeds);
  if (!ids.run_id.empty()) j.set("run_id", ids.run_id);
  if (!ids.policy_run_id.empty()) j.set("policy_run_id", ids.policy_run_id);
  return j.dump();
}

std::string sumo_record(const std::string& version, const std::vector<std::string>& args) {
  std::string s = "version: " + version + "\nargs:";
  for (const auto& a : args) s += " " + a;
  s += "\n";
  for (const auto& a : args) s += a + "\n";
  return s;
}

}  // namespace cavg::run
