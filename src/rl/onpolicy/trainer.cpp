#include "cavg/rl/onpolicy/trainer.hpp"

#include <memory>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/run_layout.hpp"
#include "cavg/common/seeds.hpp"
#include "cavg/nn/checkpoint.hpp"
#include "cavg/rl/methods.hpp"
#include "rl/loop/run_files.hpp"
#include "rl/onpolicy/runner.hpp"
#include "rl/loop/training_loop.hpp"

namespace cavg::rl {

namespace {

constexpr const char* kBlobMagic = "cavg-rl-ppo-state 1";

std::vector<std::string> ppo_metrics_columns() {
  std::vector<std::string> names = PpoStats::names();
  names.push_back("log_std_mean");
  return names;
}

// The PPO family (marl_cavg, mappo, ppo) for the training loop: an update collects
// train.episodes_per_update whole episodes and runs one PPO update on them. Its state: the
// policy's parameters with their Adam state, and each worker's action and minibatch RNGs.
class PpoAlgorithm final : public TrainingAlgorithm {
 public:
  PpoAlgorithm(const Config& cfg, env::MultiAgentEnv& env, GradientReducer* reducer, int rank)
      : cfg_(cfg), runner_(cfg, env, rank), architecture_(runner_.policy().architecture()) {
    if (reducer) runner_.learner().set_reducer(reducer);
  }

  std::vector<std::string> metrics_columns() const override { return ppo_metrics_columns(); }
  int episodes_per_update() const override { return cfg_.train.episodes_per_update; }

  AlgorithmFormat format() const override {
    return {kBlobMagic, "a PPO", architecture_,
            {{"act_rng", "", false}, {"mb_rng", "", false}}, {}};
  }
  AlgorithmState state() override {
    return {{{"", &runner_.policy().params(), &runner_.learner().adam()}},
            {{"act_rng", rng_state(runner_.act_rng()), false},
             {"mb_rng", rng_state(runner_.learner().rng()), false}},
            {}};
  }
  void load_state(const AlgorithmState& s, const LoopCounters&, const std::string& file) override {
    set_rng_state(runner_.act_rng(), s.worker[0].value, file);
    set_rng_state(runner_.learner().rng(), s.worker[1].value, file);
  }

  UpdateData update(int k, int first, int count) override {
    UpdateData d;
    const std::int64_t steps_before = runner_.steps;
    d.episodes = runner_.collect(first, count);
    stats_ = runner_.update(k);
    d.env_steps = runner_.steps - steps_before;
    return d;
  }
  std::vector<std::string> metrics_cells(GradientReducer&) override {
    std::vector<std::string> cells;
    for (double v : stats_.values()) cells.push_back(format_number(v));
    cells.push_back(format_number(runner_.policy().log_std_mean()));
    return cells;
  }

 private:
  const Config& cfg_;
  OnPolicyRunner runner_;
  const std::string architecture_;
  PpoStats stats_;
};

}  // namespace

std::string metrics_header() { return metrics_header_with(ppo_metrics_columns()); }

std::string checkpoint_path(const std::string& run_dir) {
  return RunLayout(run_dir).latest_checkpoint();
}

std::unique_ptr<TrainingAlgorithm> make_ppo_algorithm(const Config& cfg, env::MultiAgentEnv& env,
                                                      GradientReducer* reducer) {
  if (!method_entry(cfg).policy) make_policy(cfg, env.dims(), 0);  // the ConfigError naming it
  return std::make_unique<PpoAlgorithm>(cfg, env, reducer, reducer ? reducer->rank() : 0);
}

TrainResult train(const Config& cfg, env::MultiAgentEnv& env, const TrainOptions& options) {
  const std::unique_ptr<TrainingAlgorithm> algo = make_ppo_algorithm(cfg, env, options.reducer);
  return run_training(loop_settings(cfg), *algo, options);
}

run::PolicyFn load_policy(const std::string& run_dir, const Config& cfg, const env::EnvDims& dims) {
  std::shared_ptr<ActorCritic> policy = make_policy(cfg, dims, 0);
  const std::string file = checkpoint_path(run_dir);
  if (!path_exists(file)) throw InputError(file + ": missing; not a trained run directory");
  nn::load_checkpoint(file, policy->params(), nullptr, policy->architecture());
  auto scratch = std::make_shared<ActOutput>();
  const float lo = dims.action_min, hi = dims.action_max;
  return [policy, scratch, lo, hi](const env::EnvOutput& out, Eigen::VectorXf& actions) {
    policy->act(out, nullptr, *scratch, /*with_value=*/false);  // evaluation needs no critic
    actions = scratch->actions.cwiseMax(lo).cwiseMin(hi);
  };
}

}  // namespace cavg::rl
