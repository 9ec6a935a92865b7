// cavg methods [--json]: the method registry (rl::registered_methods()), for people and for the
// tools that must know the methods (tools/compare_runs.py, tools/gen_config_fuzz.py).
#include <cstdio>
#include <cstring>
#include <string>

#include "cavg/common/error.hpp"
#include "cavg/rl/methods.hpp"
#include "cli/args.hpp"

namespace cavg::cli {

namespace {

const char* kMethodsHelp =
    "usage: cavg methods [--json]\n"
    "\n"
    "Lists the registered methods: name, family (fixed, on_policy, off_policy), whether it\n"
    "trains, and the train.* section it reads. --json prints\n"
    "{\"methods\": [{\"name\", \"family\", \"trains\", \"section\"}, ...]} in registration order.\n";

}  // namespace

int cmd_methods(int argc, char** argv) {
  bool json = false;
  for (int i = 2; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      std::fputs(kMethodsHelp, stdout);
      return 0;
    }
    if (std::strcmp(argv[i], "--json") != 0)
      throw UsageError(std::string("unknown option '") + argv[i] + "' (see cavg methods --help)");
    json = true;
  }
  if (json) {
    std::fputs(rl::methods_json().c_str(), stdout);
    return 0;
  }
  std::printf("%-12s %-11s %-7s %s\n", "method", "family", "trains", "section");
  for (const rl::MethodEntry* e : rl::registered_methods()) {
    const MethodConfigEntry& c = e->config;
    std::printf("%-12s %-11s %-7s %s\n", c.name.c_str(), to_string(c.family),
                c.trains ? "yes" : "no", c.section.empty() ? "-" : c.section.c_str());
  }
  return 0;
}

}  // namespace cavg::cli
