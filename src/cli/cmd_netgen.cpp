// cavg netgen: writes the SUMO network and config files of a scenario.
#include <spdlog/spdlog.h>

#include <cstdio>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "cavg/scenario/registry.hpp"
#include "cavg/scenario/scenario.hpp"
#include "cli/args.hpp"

namespace cavg::cli {

namespace {
const char* kNetgenUsage =
    "usage: cavg netgen --config F --out DIR [--set key=value ...]\n"
    "       cavg netgen --config F --variant NAME --out ROOT\n"
    "Writes <name>.nod.xml, .edg.xml, .con.xml, .net.xml (via netconvert), .rou.xml and .sumocfg\n"
    "of the configured scenario into DIR. A ring with a length range uses its lower bound.\n"
    "A user's scenario (scenario.name: sumo) is checked and copied into DIR with a .sumocfg\n"
    "naming the copies.\n"
    "With --variant, the committed layout: ROOT/networks/NAME/ (plain XML and .net.xml) and\n"
    "ROOT/sumo_cfg/NAME/ (.rou.xml and .sumocfg referring to the network by a relative path).\n";
}

int cmd_netgen(int argc, char** argv) {
  const Args a = parse_args(argc, argv, "netgen", {"config", "out", "set", "variant"});
  if (print_help_if_asked(a, kNetgenUsage)) return 0;
  if (a.config.empty()) throw UsageError("cavg netgen: --config F is required");
  if (a.out.empty()) throw UsageError("cavg netgen: --out DIR is required");
  if (!a.variant.empty() && !scenario::is_plain_name(a.variant))
    throw UsageError("--variant '" + a.variant +
                     "': not a plain name (letters, digits, '.', '_', '+', '-'); it names the "
                     "subdirectories of --out to write");
  const Config cfg = load_config(a.config, a.sets);
  scenario::GeneratedFiles files;
  if (!a.variant.empty()) {
    files = scenario::write_variant(cfg, a.variant, a.out);
  } else {
    scenario::WriteOptions opt;
    opt.net_dir = a.out;
    opt.netconvert = cfg.sumo.netconvert;
    opt.sim_step_s = cfg.env.sim_step_s;
    opt.netconvert_timeout_s = cfg.sumo.netconvert_timeout_s;
    opt.config_source = cfg.source;
    files = scenario::scenario_entry(cfg).netgen(cfg, opt);
  }
  std::printf("network: %s\nroutes:  %s\nsumocfg: %s\n", files.net_xml.c_str(),
              files.rou_xml.c_str(), files.sumocfg.c_str());
  return 0;
}

}  // namespace cavg::cli
