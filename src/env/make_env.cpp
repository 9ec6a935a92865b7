#include "cavg/env/make_env.hpp"

#include "cavg/env/sumo_env.hpp"

namespace cavg::env {

std::unique_ptr<MultiAgentEnv> make_sumo_env(const Config& cfg,
                                             const scenario::CompiledScenario& scenario) {
  return std::make_unique<SumoMultiAgentEnv>(cfg, scenario);
}

std::unique_ptr<MultiAgentEnv> make_sumo_env(const Config& cfg, const std::string& work_dir) {
  return std::make_unique<SumoMultiAgentEnv>(cfg, work_dir);
}

std::unique_ptr<MultiAgentEnv> make_sumo_env(const Config& cfg, const std::string& work_dir,
                                             sim::TrafficSim& sim) {
  return std::make_unique<SumoMultiAgentEnv>(cfg, work_dir, sim);
}

}  // namespace cavg::env
