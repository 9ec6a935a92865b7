#include "cavg/rl/methods.hpp"

#include "cavg/common/error.hpp"
#include "cavg/rl/ddpg.hpp"

namespace cavg::rl {

namespace {

const TrainingMethod kMethods[] = {
    {MethodName::kPpo, false, &train, &load_policy},
    {MethodName::kMappo, false, &train, &load_policy},
    {MethodName::kMarlCavg, false, &train, &load_policy},
    {MethodName::kDdpg, true, &train_off_policy, &load_off_policy},
    {MethodName::kMaddpg, true, &train_off_policy, &load_off_policy},
};

}  // namespace

const TrainingMethod& training_method(const Config& cfg) {
  for (const TrainingMethod& m : kMethods)
    if (m.name == cfg.method.name) return m;
  throw ConfigError(cfg.source, "method.name", "idm does not train; use cavg simulate");
}

}  // namespace cavg::rl
