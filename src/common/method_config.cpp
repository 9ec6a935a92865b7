// The config half of the method registry: the built-in methods' names, families, sections and
// defaults, and the lookups config parsing, the suite layer and the rl layer's registry use.
#include <algorithm>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/named_registry.hpp"
#include "common/config_schema.hpp"

namespace cavg {

namespace {

// MADDPG's shared actor runs on every agent slot of each sampled frame: 64 frames are 1024
// actor rows with 16 CAVs (a PPO-family minibatch on that ring is about 1500), a quarter of
// what 256 frames cost (README, "Optimisation budget"). DDPG's joint actor keeps 256 frames.
void maddpg_defaults(Config& c, const std::set<std::string>& given) {
  if (!given.count("train.batch_size")) c.train.off_policy.batch_size = 64;
}

MethodConfigEntry on_policy(const char* name) {
  return {name, MethodFamily::kOnPolicy, true, "train.ppo", nullptr};
}
MethodConfigEntry off_policy(const char* name,
                             std::function<void(Config&, const std::set<std::string>&)> d) {
  return {name, MethodFamily::kOffPolicy, true, "train.off_policy", std::move(d)};
}

std::vector<MethodConfigEntry>& registry() {
  static std::vector<MethodConfigEntry> r = {
      {"idm", MethodFamily::kFixed, false, "", nullptr},
      on_policy("ppo"),
      off_policy("ddpg", nullptr),
      on_policy("mappo"),
      off_policy("maddpg", maddpg_defaults),
      on_policy("marl_cavg"),
  };
  return r;
}

}  // namespace

const char* to_string(MethodFamily v) {
  static const std::vector<config_detail::EnumChoice<MethodFamily>> kFamilies = {
      {"fixed", MethodFamily::kFixed},
      {"on_policy", MethodFamily::kOnPolicy},
      {"off_policy", MethodFamily::kOffPolicy}};
  return config_detail::choice_name(kFamilies, v);
}

void register_method_config(MethodConfigEntry entry) {
  put_by_name(registry(), std::move(entry), [](const MethodConfigEntry& e) { return e.name; });
}

const MethodConfigEntry* find_method_config(const std::string& name) {
  return find_by_name(registry(), name, [](const MethodConfigEntry& e) { return e.name; });
}

const MethodConfigEntry& method_config(const Config& cfg) {
  const MethodConfigEntry* e = find_method_config(cfg.method.name);
  if (!e) throw ConfigError(cfg.source, "method.name", "unknown method '" + cfg.method.name + "'");
  return *e;
}

std::vector<std::string> method_config_names() {
  std::vector<std::string> out;
  for (const auto& e : registry()) out.push_back(e.name);
  return out;
}

bool method_trains(const std::string& name) {
  const MethodConfigEntry* e = find_method_config(name);
  return !e || e->trains;
}

}  // namespace cavg

namespace cavg::config_detail {

// Method-dependent defaults for keys the user did not give.
void apply_method_defaults(Config& c, const std::set<std::string>& given) {
  const MethodConfigEntry* e = find_method_config(c.method.name);
  if (e && e->defaults) e->defaults(c, given);
}

}  // namespace cavg::config_detail
