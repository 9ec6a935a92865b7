// cavg import: a user scenario from an OpenStreetMap extract or a SUMO network, with random demand
// (include/cavg/scenario/import.hpp).
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <string>

#include "cavg/common/error.hpp"
#include "cavg/scenario/import.hpp"
#include "cli/args.hpp"

namespace cavg::cli {

namespace {
const char* kImportUsage =
    "usage: cavg import --osm FILE.osm --out DIR [--routes random] [--period S] [--end S]\n"
    "                   [--seed N] [--penetration P]\n"
    "       cavg import --net FILE.net.xml --out DIR [...]\n"
    "Builds a scenario that `cavg train --config DIR/train.yaml` trains as it is: the network\n"
    "(netconvert with SUMO's OSM options for --osm, a copy of --net), one vehicle type 'car',\n"
    "random trips routed by SUMO's randomTrips.py and duarouter (sumo-tools), a .sumocfg and\n"
    "train.yaml (scenario.name: sumo, traffic.cav_vtypes: [car]). Every command run is in\n"
    "DIR/import.log. DIR must be new or empty.\n"
    "  --period S       mean seconds between two departures (default 2)\n"
    "  --end S          last departure, s (default 3600)\n"
    "  --seed N         randomTrips' seed (default 1): the same seed writes the same trips\n"
    "  --penetration P  share of the cars that become CAVs, in [0, 1] (default 0.25)\n";

double to_number(const std::string& flag, const std::string& v, double fallback) {
  if (v.empty()) return fallback;
  double out = 0.0;
  const auto res = std::from_chars(v.data(), v.data() + v.size(), out);
  if (res.ec != std::errc() || res.ptr != v.data() + v.size())
    throw UsageError("cavg import: --" + flag + ": expected a number, got '" + v + "'");
  return out;
}

std::uint64_t to_seed(const std::string& v) {
  if (v.empty()) return 1;
  std::uint64_t out = 0;
  const auto res = std::from_chars(v.data(), v.data() + v.size(), out);
  if (res.ec != std::errc() || res.ptr != v.data() + v.size())
    throw UsageError("cavg import: --seed: expected a non-negative integer, got '" + v + "'");
  return out;
}
}  // namespace

int cmd_import(int argc, char** argv) {
  const Args a = parse_args(argc, argv, "import",
                            {"osm", "net", "out", "routes", "period", "end", "seed", "penetration"});
  if (print_help_if_asked(a, kImportUsage)) return 0;
  scenario::ImportOptions o;
  o.osm_file = a.osm;
  o.net_file = a.net;
  o.out_dir = a.out;
  if (!a.routes.empty()) o.routes = a.routes;
  o.period_s = to_number("period", a.period, o.period_s);
  o.end_s = to_number("end", a.end, o.end_s);
  o.penetration = to_number("penetration", a.penetration, o.penetration);
  o.seed = to_seed(a.seed);
  const scenario::ImportedScenario s = scenario::import_scenario(o);
  std::printf("network:  %s (%d traffic light programs)\nroutes:   %s (%d vehicles)\n"
              "sumocfg:  %s\nconfig:   %s\ntrain it: cavg train --config %s --out RUN\n",
              s.net.c_str(), s.traffic_lights, s.routes.c_str(), s.vehicles, s.sumocfg.c_str(),
              s.config.c_str(), s.config.c_str());
  return 0;
}

}  // namespace cavg::cli
