// The files of a user's SUMO scenario: the .sumocfg or the net and route files a config names,
// checked for existence and read for their vTypes (pugixml).
#include <pugixml.hpp>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "cavg/common/error.hpp"
#include "cavg/scenario/user_scenario.hpp"

namespace cavg::scenario {

namespace fs = std::filesystem;

namespace {

// Options of a user's .sumocfg that the simulation keeps (every other one is the project's: the
// files, the step length, the seed; outputs would write into the user's directory).
const char* const kKeptOptions[] = {"begin",
                                    "time-to-teleport",
                                    "time-to-teleport.highways",
                                    "max-depart-delay",
                                    "lateral-resolution",
                                    "ignore-route-errors",
                                    "scale",
                                    "collision.action",
                                    "default.speeddev"};

// InputError unless `path` is a readable regular file; `named_by` says where it was named.
void check_readable(const std::string& path, const std::string& named_by) {
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw InputError(path + ": no such file (named by " + named_by + ")");
  if (!fs::is_regular_file(path, ec))
    throw InputError(path + ": not a regular file (named by " + named_by + ")");
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read (named by " + named_by + "): " +
                            std::strerror(errno));
}

pugi::xml_document load_xml(const std::string& path, const std::string& named_by) {
  check_readable(path, named_by);
  pugi::xml_document doc;
  const pugi::xml_parse_result r = doc.load_file(path.c_str());
  if (!r)
    throw InputError(path + ": malformed XML at offset " + std::to_string(r.offset) + ": " +
                     r.description() + " (named by " + named_by + ")");
  return doc;
}

// SUMO's file lists: comma (or space) separated.
std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::string item;
  for (const char c : text + ",") {
    if (c == ',' || c == ' ') {
      if (!item.empty()) out.push_back(item);
      item.clear();
    } else {
      item += c;
    }
  }
  return out;
}

// The inputs a .sumocfg names, relative to it.
void read_sumocfg(const std::string& sumocfg, UserFiles& f) {
  const pugi::xml_document doc = load_xml(sumocfg, "scenario.sumo.config");
  const fs::path base = fs::path(sumocfg).parent_path();
  auto resolve = [&](const std::string& p, const char* option) {
    const std::string full = fs::path(p).is_relative() ? (base / p).lexically_normal().string() : p;
    check_readable(full, sumocfg + " (" + option + ")");
    return full;
  };
  for (const pugi::xml_node section : doc.document_element().children()) {
    for (const pugi::xml_node opt : section.children()) {
      const std::string name = opt.name(), value = opt.attribute("value").value();
      if (name == "net-file") {
        f.net = resolve(value, "net-file");
      } else if (name == "route-files") {
        for (const auto& p : split_list(value)) f.routes.push_back(resolve(p, "route-files"));
      } else if (name == "additional-files") {
        for (const auto& p : split_list(value))
          f.additional.push_back(resolve(p, "additional-files"));
      } else if (std::find(std::begin(kKeptOptions), std::end(kKeptOptions), name) !=
                 std::end(kKeptOptions)) {
        f.options.push_back("--" + name);
        f.options.push_back(value);
      }
    }
  }
  if (f.net.empty()) throw InputError(sumocfg + ": names no net-file (scenario.sumo.config)");
}

double number_attr(const pugi::xml_node& n, const char* name, double fallback) {
  const pugi::xml_attribute a = n.attribute(name);
  return a ? a.as_double(fallback) : fallback;
}

// vTypes, distributions and the types the demand uses, from one route or additional file.
void read_types(const std::string& file, const std::string& named_by, UserFiles& f) {
  pugi::xml_document doc = load_xml(file, named_by);
  struct Walk : pugi::xml_tree_walker {
    UserFiles* f;
    bool for_each(pugi::xml_node& n) override {
      const std::string name = n.name();
      if (name == "vType") {
        UserVType t;
        t.id = n.attribute("id").value();
        t.length_m = number_attr(n, "length", t.length_m);
        t.max_speed_mps = number_attr(n, "maxSpeed", t.max_speed_mps);
        for (const pugi::xml_node p : n.children("param"))
          if (std::string(p.attribute("key").value()) == "cav")
            t.cav = std::string(p.attribute("value").value()) == "true";
        const pugi::xml_node parent = n.parent();
        if (std::string(parent.name()) == "vTypeDistribution")
          f->distributions[parent.attribute("id").value()].push_back(t.id);
        f->vtypes.push_back(t);
      } else if (name == "vTypeDistribution" && n.attribute("vTypes")) {
        for (const auto& t : split_list(n.attribute("vTypes").value()))
          f->distributions[n.attribute("id").value()].push_back(t);
      } else if (name == "vehicle" || name == "flow" || name == "trip") {
        const char* type = n.attribute("type").value();
        f->used_types.push_back(*type ? type : "DEFAULT_VEHTYPE");
      }
      return true;
    }
  } walk;
  walk.f = &f;
  doc.traverse(walk);
}

bool defines_type(const UserFiles& f, const std::string& id) {
  return id == "DEFAULT_VEHTYPE" ||
         std::any_of(f.vtypes.begin(), f.vtypes.end(), [&](const UserVType& t) { return t.id == id; });
}

}  // namespace

UserFiles read_user_files(const Config& cfg) {
  const SumoScenarioConfig& s = cfg.scenario.sumo;
  UserFiles f;
  if (!s.config.empty()) {
    f.sumocfg = s.config;
    read_sumocfg(s.config, f);
  } else {
    check_readable(s.net, "scenario.sumo.net");
    f.net = s.net;
    for (const auto& p : s.routes) check_readable(p, "scenario.sumo.routes");
    for (const auto& p : s.additional) check_readable(p, "scenario.sumo.additional");
    f.routes = s.routes;
    f.additional = s.additional;
  }
  for (const auto& p : f.additional) read_types(p, "additional-files", f);
  for (const auto& p : f.routes) read_types(p, "route-files", f);
  for (const std::string& t : cfg.traffic.cav_vtypes)
    if (!defines_type(f, t))
      throw ConfigError(cfg.source, "traffic.cav_vtypes",
                        "vType '" + t + "' is not defined by the route or additional files");
  return f;
}

bool demand_has_possible_cav(const Config& cfg, const UserFiles& f) {
  std::set<std::string> cav_types;
  for (const UserVType& t : f.vtypes)
    if (t.cav) cav_types.insert(t.id);
  if (cfg.traffic.penetration > 0.0)
    for (const auto& t : cfg.traffic.cav_vtypes) cav_types.insert(t);
  for (const std::string& used : f.used_types) {
    if (cav_types.count(used)) return true;
    auto d = f.distributions.find(used);
    if (d == f.distributions.end()) continue;
    for (const auto& member : d->second)
      if (cav_types.count(member)) return true;
  }
  return false;
}

void check_user_scenario_for_training(const Config& cfg) {
  const UserFiles f = read_user_files(cfg);
  if (!demand_has_possible_cav(cfg, f))
    throw ConfigError(cfg.source, "traffic.cav_vtypes",
                      "no vehicle of the demand can become a CAV (no vType of traffic.cav_vtypes "
                      "with traffic.penetration > 0, and no vType with <param key=\"cav\" "
                      "value=\"true\"/>), so there is no agent to train");
}

}  // namespace cavg::scenario
