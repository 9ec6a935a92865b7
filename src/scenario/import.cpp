// `cavg import` (include/cavg/scenario/import.hpp): netconvert for an OSM extract, randomTrips.py
// (sumo-tools) for the demand, then the .sumocfg and the run config that trains on them.
#include "cavg/scenario/import.hpp"

#include <pugixml.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/process.hpp"

namespace cavg::scenario {

namespace fs = std::filesystem;

namespace {

// The OSM import options: SUMO's recommended set for road traffic (guessed ramps, roundabouts and
// signals, joined junctions and signal clusters, passenger roads only, isolated pieces removed).
const std::vector<std::string> kOsmOptions = {
    "--geometry.remove",     "--roundabouts.guess",      "--ramps.guess",
    "--junctions.join",      "--tls.guess-signals",      "--tls.discard-simple",
    "--tls.join",            "--remove-edges.isolated",  "--keep-edges.by-vclass",
    "passenger",             "--no-turnarounds.except-deadend"};

// The generated vehicles' type: the humans of the merge (scenarios.md section 7, SUMO's IDM).
const char* kVtypes =
    "<additional>\n"
    "    <!-- every generated vehicle; a share of them become CAVs (traffic.cav_vtypes) -->\n"
    "    <vType id=\"car\" vClass=\"passenger\" carFollowModel=\"IDM\" accel=\"2.6\" "
    "decel=\"4.5\" tau=\"1.0\" minGap=\"2.5\" length=\"5.0\" maxSpeed=\"30.0\" sigma=\"0.5\" "
    "speedDev=\"0.1\"/>\n"
    "</additional>\n";

void require_readable(const std::string& path, const std::string& flag) {
  if (path.empty()) return;
  if (!path_exists(path)) throw InputError(flag + " " + path + ": no such file");
  if (is_directory(path)) throw InputError(flag + " " + path + ": is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(flag + " " + path + ": cannot be read (" + std::strerror(errno) + ")");
}

// --out may be new, empty, or what a failed import left: only its import.log.
bool out_dir_free(const std::string& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return true;
  if (!fs::is_directory(dir, ec)) return false;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename() != "import.log") return false;
  return true;
}

void check_options(const ImportOptions& o) {
  if (o.osm_file.empty() == o.net_file.empty())
    throw UsageError("cavg import: give exactly one of --osm FILE.osm and --net FILE.net.xml");
  if (o.out_dir.empty()) throw UsageError("cavg import: --out DIR is required");
  if (o.routes != "random")
    throw UsageError("cavg import: --routes '" + o.routes + "': expected 'random'");
  if (!(o.period_s > 0.0) || !std::isfinite(o.period_s))
    throw UsageError("cavg import: --period must be a positive number of seconds");
  if (!(o.end_s > 0.0) || !std::isfinite(o.end_s))
    throw UsageError("cavg import: --end must be a positive number of seconds");
  if (!(o.penetration >= 0.0 && o.penetration <= 1.0))
    throw UsageError("cavg import: --penetration must be in [0, 1]");
  require_readable(o.osm_file, "--osm");
  require_readable(o.net_file, "--net");
  if (!out_dir_free(o.out_dir))
    throw InputError("--out " + o.out_dir + ": exists and is not an empty directory (import "
                     "writes a new scenario)");
}

// SUMO's tools need SUMO_HOME (netconvert's OSM type map, randomTrips' sumolib); Debian's
// packages install it at /usr/share/sumo.
std::string sumo_home() {
  const char* env = std::getenv("SUMO_HOME");
  if (env != nullptr && *env != '\0') return env;
  const std::string debian = "/usr/share/sumo";
  if (is_directory(debian)) ::setenv("SUMO_HOME", debian.c_str(), 0);
  return debian;
}

// "Error: ..." lines of a tool's output, each with its indented continuation lines, as one line.
std::string error_lines(const std::string& output) {
  std::istringstream in(output);
  std::string line, msg;
  bool in_error = false;
  while (std::getline(in, line)) {
    const bool starts = line.rfind("Error:", 0) == 0;
    const bool cont = in_error && !line.empty() && (line[0] == ' ' || line[0] == '\t');
    if (!starts && !cont) {
      in_error = false;
      continue;
    }
    in_error = true;
    const std::size_t b = line.find_first_not_of(" \t");
    if (!msg.empty()) msg += ' ';
    msg += line.substr(b);
  }
  return msg;
}

// The last non-empty line of a tool's output (what a Python traceback ends with).
std::string last_line(const std::string& output) {
  std::istringstream in(output);
  std::string line, last;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  return last;
}

class ToolLog {
 public:
  explicit ToolLog(std::string path) : path_(std::move(path)) {}
  CapturedRun run(const std::string& exe, const std::vector<std::string>& args,
                  const std::string& workdir, double timeout_s) {
    text_ += "$ " + exe;
    for (const auto& a : args) text_ += " " + a;
    text_ += "\n";
    CapturedRun r = run_captured(exe, args, workdir, timeout_s);
    text_ += r.output;
    if (!r.ok) text_ += "(" + r.why + ")\n";
    write_file_atomic(path_, text_);
    return r;
  }

 private:
  std::string path_, text_;
};

void convert_osm(const ImportOptions& o, const std::string& net, ToolLog& log) {
  const std::string exe = find_executable(o.netconvert);
  if (exe.empty()) throw RuntimeError("netconvert '" + o.netconvert + "' not found on PATH");
  std::vector<std::string> args = {"--osm-files", fs::absolute(o.osm_file).string(),
                                   "--output-file", net};
  args.insert(args.end(), kOsmOptions.begin(), kOsmOptions.end());
  const CapturedRun r = log.run(exe, args, "", o.timeout_s);
  if (r.timed_out) throw RuntimeError("netconvert on " + o.osm_file + ": " + r.why);
  if (!r.ok || !path_exists(net)) {
    const std::string why = error_lines(r.output);
    throw InputError("--osm " + o.osm_file + ": netconvert rejected it: " +
                     (why.empty() ? r.why : why));
  }
}

void random_trips(const ImportOptions& o, const std::string& home, ToolLog& log) {
  const std::string script = path_join(home, "tools/randomTrips.py");
  if (!path_exists(script))
    throw RuntimeError("randomTrips.py not found in " + path_join(home, "tools") +
                       " (install Debian's sumo-tools, or set SUMO_HOME)");
  const std::string python = find_executable("python3");
  if (python.empty()) throw RuntimeError("python3 not found on PATH (randomTrips.py needs it)");
  char period[32], end[32];
  std::snprintf(period, sizeof period, "%g", o.period_s);
  std::snprintf(end, sizeof end, "%g", o.end_s);
  const std::vector<std::string> args = {
      script, "-n", "net.net.xml", "-o", "trips.trips.xml", "-r", "routes.rou.xml",
      "--additional-file", "vtypes.add.xml", "--trip-attributes", "type=\"car\"",
      "--vclass", "passenger", "--prefix", "veh", "--period", period, "--begin", "0",
      "--end", end, "--seed", std::to_string(o.seed), "--fringe-factor", "10",
      "--min-distance", "100", "--validate"};
  const CapturedRun r = log.run(python, args, o.out_dir, o.timeout_s);
  if (!r.ok) {
    std::string why = error_lines(r.output);
    if (why.empty()) why = last_line(r.output);
    throw RuntimeError("randomTrips.py on " + path_join(o.out_dir, "net.net.xml") + " failed (" +
                       r.why + "): " + why);
  }
  std::error_code ec;  // duarouter's alternatives and the unrouted trips are not part of it
  fs::remove(path_join(o.out_dir, "routes.rou.alt.xml"), ec);
  fs::remove(path_join(o.out_dir, "trips.trips.xml"), ec);
}

int count_elements(const std::string& path, const char* xpath) {
  pugi::xml_document doc;
  if (!doc.load_file(path.c_str()))
    throw RuntimeError(path + ": not readable as XML after import");
  return static_cast<int>(doc.select_nodes(xpath).size());
}

std::string sumocfg_text() {
  return "<configuration>\n"
         "    <input>\n"
         "        <net-file value=\"net.net.xml\"/>\n"
         "        <route-files value=\"routes.rou.xml\"/>\n"
         "    </input>\n"
         "</configuration>\n";
}

std::string config_text(const ImportOptions& o) {
  const std::string from = o.osm_file.empty() ? "--net " + fs::path(o.net_file).filename().string()
                                              : "--osm " + fs::path(o.osm_file).filename().string();
  char pen[32];
  std::snprintf(pen, sizeof pen, "%g", o.penetration);
  return "# Written by `cavg import " + from + "` (random trips, seed " + std::to_string(o.seed) +
         "). It trains as it is:\n#   cavg train --config train.yaml --out RUN\n"
         "scenario:\n  name: sumo\n  sumo:\n    config: scenario.sumocfg\n"
         "traffic:\n  cav_vtypes: [car]\n  penetration: " + pen + "\n";
}

}  // namespace

ImportedScenario import_scenario(const ImportOptions& o) {
  check_options(o);
  const std::string home = sumo_home();
  make_dirs(o.out_dir);
  ImportedScenario out;
  out.net = path_join(o.out_dir, "net.net.xml");
  out.vtypes = path_join(o.out_dir, "vtypes.add.xml");
  out.routes = path_join(o.out_dir, "routes.rou.xml");
  out.sumocfg = path_join(o.out_dir, "scenario.sumocfg");
  out.config = path_join(o.out_dir, "train.yaml");
  out.log = path_join(o.out_dir, "import.log");
  ToolLog log(out.log);
  if (!o.osm_file.empty()) {
    convert_osm(o, fs::absolute(out.net).string(), log);
  } else {
    const std::string net = read_text_file(o.net_file);
    write_file_atomic(out.net, net);
  }
  out.traffic_lights = count_elements(out.net, "/net/tlLogic");
  if (count_elements(out.net, "/net/edge[not(@function='internal')]") == 0)
    throw InputError((o.osm_file.empty() ? o.net_file : o.osm_file) +
                     ": the network has no roads for passenger cars");
  write_file_atomic(out.vtypes, kVtypes);
  random_trips(o, home, log);
  out.vehicles = count_elements(out.routes, "/routes/vehicle");
  if (out.vehicles == 0)
    throw InputError((o.osm_file.empty() ? o.net_file : o.osm_file) +
                     ": no random trip could be routed (a network too small or disconnected for "
                     "trips of at least 100 m)");
  write_file_atomic(out.sumocfg, sumocfg_text());
  write_file_atomic(out.config, config_text(o));
  return out;
}

}  // namespace cavg::scenario
