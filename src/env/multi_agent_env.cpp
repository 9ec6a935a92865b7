#include "cavg/env/multi_agent_env.hpp"

namespace cavg::env {

const std::string& MultiAgentEnv::sim_version() const {
  static const std::string none;
  return none;
}

const std::vector<std::string>& MultiAgentEnv::sim_args() const {
  static const std::vector<std::string> none;
  return none;
}

}  // namespace cavg::env
