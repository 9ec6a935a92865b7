#include "cavg/rl/bench.hpp"

#include <algorithm>
#include <chrono>
#include <iterator>
#include <utility>
#include <string>
#include <vector>

#include "cavg/nn/backend.hpp"
#include "cavg/nn/bench.hpp"
#include "rl/onpolicy/runner.hpp"

namespace cavg::rl {

namespace {

// Forwards to another reducer and accumulates the wall time spent in its collectives (waiting
// for the slowest worker included).
class TimedReducer : public GradientReducer {
 public:
  explicit TimedReducer(GradientReducer& inner) : inner_(inner) {}
  int rank() const override { return inner_.rank(); }
  int size() const override { return inner_.size(); }
  void sum(std::vector<double>& values) override {
    const auto t0 = std::chrono::steady_clock::now();
    inner_.sum(values);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  void broadcast(std::string& bytes) override {
    const auto t0 = std::chrono::steady_clock::now();
    inner_.broadcast(bytes);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  std::vector<std::string> all_gather(const std::string& bytes) override {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::string> out = inner_.all_gather(bytes);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  }
  double seconds = 0.0;

 private:
  GradientReducer& inner_;
};

}  // namespace

const char* largest_cost(const TrainBenchResult& r) {
  const std::pair<const char*, double> parts[] = {{"simulation", r.sumo_s},
                                                  {"env", r.env_s},
                                                  {"inference", r.inference_s},
                                                  {"update", r.update_s},
                                                  {"reset", r.reset_s}};
  const auto* best = std::max_element(std::begin(parts), std::end(parts),
                                      [](const auto& a, const auto& b) { return a.second < b.second; });
  return best->first;
}

// A data-parallel bench's figures over every worker: counts summed, times averaged, the wall
// time of the slowest worker.
void sum_over_workers(GradientReducer& group, TrainBenchResult& r) {
  const int k = group.size();
  // [steps, samples, sim_s, inference_s, update_s, collective_s, reset_s, sumo_s,
  //  total_s of worker 0..k-1]
  constexpr int kFixed = 8;
  std::vector<double> v(kFixed + k, 0.0);
  v[0] = static_cast<double>(r.env_steps);
  v[1] = static_cast<double>(r.samples);
  v[2] = r.sim_s;
  v[3] = r.inference_s;
  v[4] = r.update_s;
  v[5] = r.collective_s;
  v[6] = r.reset_s;
  v[7] = r.sumo_s;
  v[kFixed + group.rank()] = r.total_s;
  group.sum(v);
  r.env_steps = static_cast<std::int64_t>(v[0]);
  r.samples = static_cast<std::int64_t>(v[1]);
  r.sim_s = v[2] / k;
  r.inference_s = v[3] / k;
  r.update_s = v[4] / k;
  r.collective_s = v[5] / k;
  r.reset_s = v[6] / k;
  r.sumo_s = v[7] / k;
  r.total_s = *std::max_element(v.begin() + kFixed, v.end());
}

TrainBenchResult bench_training(const Config& cfg, env::MultiAgentEnv& env,
                                const TrainBenchSettings& settings) {
  GradientReducer single_process;
  GradientReducer& group = settings.reducer ? *settings.reducer : single_process;
  TimedReducer timed(group);
  OnPolicyRunner runner(cfg, env, group.rank());
  if (settings.reducer) runner.learner().set_reducer(&timed);
  TrainBenchResult r;
  env.set_sim_timing(true);
  const int per_update = std::max(1, cfg.train.episodes_per_update);
  group.all_gather(std::string());  // start the clocks together
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < settings.updates; ++k) {
    runner.collect(k * per_update, per_update, settings.max_steps_per_episode);
    const double c0 = nn::process_cpu_seconds(), p0 = nn::product_seconds();
    nn::set_product_timing(true);
    r.update_gemm_flops += runner.update(k + 1).gemm_flops;
    nn::set_product_timing(false);
    r.update_cpu_s += nn::process_cpu_seconds() - c0;  // both lanes (nn/lanes.hpp)
    r.update_product_s += nn::product_seconds() - p0;
  }
  r.total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.update_gflops = r.update_cpu_s > 0 ? r.update_gemm_flops / r.update_cpu_s * 1e-9 : 0.0;
  r.gemm_gflops = nn::plain_gemm_gflops(4096, 128, 64, 0.5, 1, /*thread_cpu_clock=*/true);
  r.update_gemm_ratio = r.gemm_gflops > 0 ? r.update_gflops / r.gemm_gflops : 0.0;
  r.update_product_share = r.update_cpu_s > 0 ? r.update_product_s / r.update_cpu_s : 0.0;
  r.product_gflops = r.update_product_s > 0 ? r.update_gemm_flops / r.update_product_s * 1e-9 : 0.0;
  env.set_sim_timing(false);
  r.collective_s = timed.seconds;
  r.updates = settings.updates;
  r.env_steps = runner.steps;
  r.samples = runner.samples;
  r.sim_s = runner.sim_s;
  r.reset_s = runner.reset_s;
  r.sumo_s = runner.sumo_s;
  r.inference_s = runner.inference_s;
  r.update_s = runner.update_s;
  if (group.size() > 1) sum_over_workers(group, r);
  r.env_s = std::max(0.0, r.sim_s - r.reset_s - r.sumo_s);
  r.ranks = group.size();
  r.env_steps_per_s = r.total_s > 0 ? static_cast<double>(r.env_steps) / r.total_s : 0.0;
  return r;
}

}  // namespace cavg::rl
