// The method registry's built-in entries and its lookups (cavg/rl/methods.hpp).
#include "cavg/rl/methods.hpp"

#include "cavg/common/error.hpp"
#include "cavg/common/json.hpp"
#include "cavg/common/named_registry.hpp"
#include "rl/policies/policies.hpp"
#include "rl/loop/training_loop.hpp"

namespace cavg::rl {

namespace {

const MethodConfigEntry& builtin_config(const char* name) {
  const MethodConfigEntry* c = find_method_config(name);
  if (!c) throw RuntimeError(std::string("method registry: no config entry for ") + name);
  return *c;
}

// The family's algorithm and loader where the entry gives none.
void fill_family_defaults(MethodEntry& e) {
  if (e.config.family == MethodFamily::kOnPolicy) {
    if (!e.algorithm) e.algorithm = &make_ppo_algorithm;
    if (!e.load) e.load = &load_policy;
  } else if (e.config.family == MethodFamily::kOffPolicy) {
    if (!e.algorithm) e.algorithm = &make_off_policy_algorithm;
    if (!e.load) e.load = &load_off_policy;
  }
}

std::vector<MethodEntry> builtin_entries() {
  std::vector<MethodEntry> r(6);
  r[0].config = builtin_config("idm");
  r[1].config = builtin_config("ppo");
  r[1].policy = &policies::make_central_policy;
  r[2].config = builtin_config("ddpg");
  r[2].off_policy = {&make_joint_actor, &make_gaussian_exploration};
  r[3].config = builtin_config("mappo");
  r[3].policy = &policies::make_mappo_policy;
  r[4].config = builtin_config("maddpg");
  r[4].off_policy = {&make_shared_actor, &make_gaussian_exploration};
  r[5].config = builtin_config("marl_cavg");
  r[5].policy = &policies::make_cavg_policy;
  for (MethodEntry& e : r) fill_family_defaults(e);
  return r;
}

std::vector<MethodEntry>& registry() {
  static std::vector<MethodEntry> r = builtin_entries();
  return r;
}

}  // namespace

constexpr auto kNameOf = [](const MethodEntry& e) { return e.config.name; };

bool register_method(MethodEntry entry) {
  fill_family_defaults(entry);
  register_method_config(entry.config);
  put_by_name(registry(), std::move(entry), kNameOf);
  return true;
}

const MethodEntry& method_entry(const Config& cfg) {
  if (const MethodEntry* e = find_by_name(registry(), cfg.method.name, kNameOf)) return *e;
  throw ConfigError(cfg.source, "method.name", "unknown method '" + cfg.method.name + "'");
}

std::vector<const MethodEntry*> registered_methods() {
  std::vector<const MethodEntry*> out;
  for (const MethodEntry& e : registry()) out.push_back(&e);
  return out;
}

const MethodEntry& training_method(const Config& cfg) {
  const MethodEntry& e = method_entry(cfg);
  if (!e.config.trains || !e.algorithm)
    throw ConfigError(cfg.source, "method.name",
                      cfg.method.name + " does not train; use cavg simulate");
  return e;
}

TrainResult train_method(const Config& cfg, env::MultiAgentEnv& env, const TrainOptions& options) {
  const std::unique_ptr<TrainingAlgorithm> algo =
      training_method(cfg).algorithm(cfg, env, options.reducer);
  return run_training(loop_settings(cfg), *algo, options);
}

std::string methods_json() {
  std::string out = "{\"methods\": [";
  const char* sep = "\n  ";
  for (const MethodEntry* e : registered_methods()) {
    out += sep;
    out += "{\"name\": " + json_escape(e->config.name) + ", \"family\": \"" +
           to_string(e->config.family) + "\", \"trains\": " +
           (e->config.trains ? "true" : "false") +
           ", \"section\": " + json_escape(e->config.section) + "}";
    sep = ",\n  ";
  }
  return out + "\n]}\n";
}

}  // namespace cavg::rl
