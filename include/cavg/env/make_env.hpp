// The factory of the project's environment: callers get the MultiAgentEnv interface and never
// name the concrete class (SumoMultiAgentEnv, cavg/env/sumo_env.hpp).
#pragma once

#include <memory>
#include <string>

#include "cavg/common/config.hpp"
#include "cavg/env/multi_agent_env.hpp"
#include "cavg/scenario/compiled.hpp"
#include "cavg/sim/traffic_sim.hpp"

namespace cavg::env {

/// The SUMO env of `scenario` (compiled from the same `cfg`) on its own in-process libsumo
/// session (at most one per process); `scenario` must outlive the env.
std::unique_ptr<MultiAgentEnv> make_sumo_env(const Config& cfg,
                                             const scenario::CompiledScenario& scenario);

/// The SUMO env of cfg's scenario, compiled into `work_dir` (the env owns the compiled
/// scenario), on its own in-process libsumo session.
std::unique_ptr<MultiAgentEnv> make_sumo_env(const Config& cfg, const std::string& work_dir);

/// The same on the traffic-simulator port `sim` (a libtraci session for sumo-gui, or a test's
/// decorator); `sim` must outlive the env.
std::unique_ptr<MultiAgentEnv> make_sumo_env(const Config& cfg, const std::string& work_dir,
                                             sim::TrafficSim& sim);

}  // namespace cavg::env
