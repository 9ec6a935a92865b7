// cavg netgen: writes the SUMO network and config files of a scenario.
#include <spdlog/spdlog.h>

#include <cstdio>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "cavg/scenario/scenario.hpp"
#include "cli/args.hpp"

namespace cavg::cli {

namespace {
const char* kNetgenUsage =
    "usage: cavg netgen --config F --out DIR [--set key=value ...]\n"
    "Writes <name>.nod.xml, .edg.xml, .con.xml, .net.xml (via netconvert), .rou.xml and .sumocfg\n"
    "of the configured scenario into DIR. A ring with a length range uses its lower bound.\n";
}

int cmd_netgen(int argc, char** argv) {
  const Args a = parse_args(argc, argv, "netgen", {"config", "out", "set"});
  if (print_help_if_asked(a, kNetgenUsage)) return 0;
  if (a.config.empty()) throw UsageError("cavg netgen: --config F is required");
  if (a.out.empty()) throw UsageError("cavg netgen: --out DIR is required");
  const Config cfg = load_config(a.config, a.sets);
  const scenario::ScenarioSpec spec = scenario::build_scenario(cfg);
  scenario::WriteOptions opt;
  opt.net_dir = a.out;
  opt.netconvert = cfg.sumo.netconvert;
  opt.sim_step_s = cfg.env.sim_step_s;
  const scenario::GeneratedFiles files = scenario::write_scenario(spec, opt);
  std::printf("network: %s\nroutes:  %s\nsumocfg: %s\n", files.net_xml.c_str(),
              files.rou_xml.c_str(), files.sumocfg.c_str());
  return 0;
}

}  // namespace cavg::cli
