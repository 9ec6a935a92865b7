// The `sumo` entry of the scenario registry: a user's own network and demand (scenarios.md
// section 9), copied into the work directory and compiled into the tables the env indexes.
#include "cavg/scenario/user_scenario.hpp"

#include <pugixml.hpp>

#include <algorithm>
#include <filesystem>
#include <set>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/process.hpp"
#include "cavg/scenario/registry.hpp"

namespace cavg::scenario {

namespace fs = std::filesystem;

namespace {

constexpr int kUserCapacity = 4096;  // vehicle records: vehicles in the network at once

std::string xml_attr(const std::string& v) {
  std::string out;
  for (const char c : v) {
    if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else if (c == '<') out += "&lt;";
    else out += c;
  }
  return out;
}

// Copies `src` into `dir` under a name no other copy took; returns the name.
std::string copy_into(const std::string& src, const fs::path& dir, std::set<std::string>& taken) {
  std::string name = fs::path(src).filename().string();
  for (int k = 1; taken.count(name); ++k) name = std::to_string(k) + "_" + fs::path(src).filename().string();
  taken.insert(name);
  std::error_code ec;
  fs::copy_file(src, dir / name, fs::copy_options::overwrite_existing, ec);
  if (ec) throw RuntimeError("cannot copy " + src + " into " + dir.string() + ": " + ec.message());
  return name;
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ",") + n;
  return s;
}

void user_facts(const Config& cfg, ScenarioFacts& f) {
  f.speed_limit_mps = cfg.scenario.sumo.v_max_mps;  // 0: the network's, after compiling
  f.capacity = kUserCapacity;
  f.merge_reward = cfg.scenario.sumo.merge_reward;
  f.lookahead_m = cfg.env.lookahead_m;
  f.teleports = true;
  f.collisions_end_episode = false;
  f.cavs_change_lanes = true;
}

CompiledNetwork user_compile(const Config& cfg, long, const std::string& work_dir) {
  const UserFiles files = read_user_files(cfg);
  CompiledNetwork net;
  net.files = copy_user_scenario(cfg, files, (fs::path(work_dir) / "sumo").string());
  net.layout = read_user_network(net.files.net_xml, net.max_lane_speed_mps);
  net.layout.total_length_m = cfg.env.lookahead_m;
  net.spec.name = "sumo";
  net.spec.closed = false;
  for (const UserVType& t : files.vtypes) {
    VehicleTypeSpec v;
    v.id = t.id;
    v.length_m = t.length_m;
    v.max_speed_mps = t.max_speed_mps;
    net.spec.vtypes.push_back(v);
    if (t.cav) net.cav_types.push_back(t.id);
  }
  net.cav_types.erase(std::remove(net.cav_types.begin(), net.cav_types.end(), std::string()),
                      net.cav_types.end());
  net.drawn_cav_types = cfg.traffic.cav_vtypes;
  build_network_tables(net, false);
  return net;
}

GeneratedFiles user_netgen(const Config& cfg, const WriteOptions& options) {
  const UserFiles files = read_user_files(cfg);
  GeneratedFiles out = copy_user_scenario(cfg, files, options.net_dir);
  double v_max = 0.0;
  read_user_network(out.net_xml, v_max);  // the check: the network parses and has lanes
  return out;
}

}  // namespace

GeneratedFiles copy_user_scenario(const Config& cfg, const UserFiles& files,
                                  const std::string& dir) {
  const fs::path d = dir;
  std::error_code ec;
  fs::create_directories(d, ec);
  if (ec) throw RuntimeError("cannot create " + dir + ": " + ec.message());
  std::set<std::string> taken = {"sumo.sumocfg"};
  GeneratedFiles out;
  const std::string net = copy_into(files.net, d, taken);
  std::vector<std::string> routes, additional;
  for (const auto& p : files.routes) routes.push_back(copy_into(p, d, taken));
  for (const auto& p : files.additional) additional.push_back(copy_into(p, d, taken));
  std::string x = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- " +
                  std::string("a user's scenario, copied by cavg from ") +
                  xml_attr(files.sumocfg.empty() ? files.net : files.sumocfg) +
                  " -->\n<configuration>\n    <input>\n";
  x += "        <net-file value=\"" + xml_attr(net) + "\"/>\n";
  if (!routes.empty()) x += "        <route-files value=\"" + xml_attr(joined(routes)) + "\"/>\n";
  if (!additional.empty())
    x += "        <additional-files value=\"" + xml_attr(joined(additional)) + "\"/>\n";
  x += "    </input>\n    <processing>\n";
  x += "        <step-length value=\"" + std::to_string(cfg.env.sim_step_s) + "\"/>\n";
  for (size_t i = 0; i + 1 < files.options.size(); i += 2)
    x += "        <" + files.options[i].substr(2) + " value=\"" + xml_attr(files.options[i + 1]) +
         "\"/>\n";
  x += "    </processing>\n</configuration>\n";
  out.net_xml = (d / net).string();
  out.rou_xml = routes.empty() ? std::string() : (d / routes.front()).string();
  out.sumocfg = (d / "sumo.sumocfg").string();
  write_file_atomic(out.sumocfg, x);
  return out;
}

NetworkLayout read_user_network(const std::string& net_xml, double& max_lane_speed_mps) {
  pugi::xml_document doc;
  const pugi::xml_parse_result r = doc.load_file(net_xml.c_str());
  if (!r)
    throw InputError(net_xml + ": malformed XML at offset " + std::to_string(r.offset) + ": " +
                     r.description());
  NetworkLayout layout;
  max_lane_speed_mps = 0.0;
  for (const pugi::xml_node edge : doc.child("net").children("edge")) {
    const std::string eid = edge.attribute("id").value();
    for (const pugi::xml_node lane : edge.children("lane")) {
      const std::string lid = lane.attribute("id").value();
      const double len = lane.attribute("length").as_double(0.0);
      layout.lane_length_m[lid] = len;
      if (lane.attribute("index").as_int(0) == 0) layout.edge_length_m[eid] = len;
      layout.edge_offset_m[eid] = 0.0;
      if (eid.empty() || eid[0] != ':')
        max_lane_speed_mps = std::max(max_lane_speed_mps, lane.attribute("speed").as_double(0.0));
    }
  }
  if (layout.lane_length_m.empty())
    throw InputError(net_xml + ": no <net> with lanes (is it a SUMO .net.xml?)");
  return layout;
}

std::string write_grid_example(const std::string& dir) {
  fs::create_directories(dir);
  const std::string net = (fs::path(dir) / "grid.net.xml").string();
  const CapturedRun run = run_captured(
      "netgenerate", {"--grid", "--grid.number", "3", "--grid.length", "120", "--tls.guess",
                      "true", "--no-turnarounds", "true", "-o", net, "--seed", "1"});
  if (!run.ok) throw RuntimeError("netgenerate failed (" + run.why + "): " + run.output);
  std::string rou = "<routes>\n  <vType id=\"car\" length=\"5\" maxSpeed=\"15\" speedDev=\"0.1\"/>\n";
  // Trips across the grid (routed by SUMO at insertion), in both directions of each row and
  // column, and two with turns.
  const char* const od[][2] = {{"A0B0", "B0C0"}, {"C0B0", "B0A0"}, {"A2B2", "B2C2"},
                               {"C2B2", "B2A2"}, {"A0A1", "A1A2"}, {"A2A1", "A1A0"},
                               {"C0C1", "C1C2"}, {"C2C1", "C1C0"}, {"A1B1", "B1C1"},
                               {"B0B1", "B1B2"}, {"A0B0", "C1C2"}, {"C2B2", "A1A0"}};
  int k = 0;
  for (const auto& p : od)
    rou += "  <flow id=\"f" + std::to_string(k++) + "\" type=\"car\" begin=\"0\" end=\"3600\" " +
           "vehsPerHour=\"300\" from=\"" + p[0] + "\" to=\"" + p[1] +
           "\" departLane=\"best\" departSpeed=\"max\"/>\n";
  write_file_atomic((fs::path(dir) / "grid.rou.xml").string(), rou + "</routes>\n");
  const std::string yaml = (fs::path(dir) / "grid.yaml").string();
  write_file_atomic(yaml,
                    "scenario:\n  name: sumo\n  sumo:\n    net: grid.net.xml\n"
                    "    routes: [grid.rou.xml]\ntraffic:\n  cav_vtypes: [car]\n"
                    "  penetration: 0.5\n  max_agents: 16\nenv:\n  warmup_steps: 300\n"
                    "  horizon: 200\n");
  return yaml;
}

ScenarioEntry user_scenario_entry() {
  ScenarioEntry e;
  e.config = *find_scenario_config("sumo");
  e.facts = user_facts;
  e.first_key = [](const Config&) { return 0L; };
  e.compile = user_compile;
  e.netgen = user_netgen;
  e.check_inputs = [](const Config& cfg, bool training) {
    if (training) {
      check_user_scenario_for_training(cfg);
    } else {
      read_user_files(cfg);
    }
  };
  e.example = [](const std::string& dir) { return load_config(write_grid_example(dir)); };
  return e;
}

}  // namespace cavg::scenario
