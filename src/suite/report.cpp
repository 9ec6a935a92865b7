// Sweep reports: loading a sweep, plot data, and the call of tools/plot_report.py (the tables:
// report_tables.cpp; the paper's numbers: paper_results.cpp).
#include "cavg/suite/report.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "cavg/common/config.hpp"
#include "cavg/common/csv.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/identity.hpp"
#include "cavg/common/json.hpp"
#include "cavg/common/process.hpp"
#include "cavg/common/run_layout.hpp"
#include "suite/report_util.hpp"

namespace fs = std::filesystem;

namespace cavg::suite {

namespace {

using namespace report_detail;

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out = split(text, '\n');
  while (!out.empty() && out.back().empty()) out.pop_back();
  return out;
}

double to_double(const std::string& s) {
  if (s.empty()) return kNaN;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() ? v : kNaN;
}

std::string spacetime_path(const RunEntry& r) {
  const RunLayout run(r.dir);
  return method_trains(r.method) ? run.eval().spacetime() : run.spacetime();
}

}  // namespace

Stat mean_std(const std::vector<double>& values) {
  Stat s;
  double sum = 0;
  for (double v : values)
    if (std::isfinite(v)) {
      sum += v;
      ++s.n;
    }
  if (s.n == 0) return s;
  s.mean = sum / s.n;
  if (s.n >= 2) {
    double ss = 0;
    for (double v : values)
      if (std::isfinite(v)) ss += (v - s.mean) * (v - s.mean);
    s.std = std::sqrt(ss / (s.n - 1));
  }
  return s;
}

SweepData load_sweep(const std::string& sweep_dir) {
  SweepData d;
  d.dir = sweep_dir;
  const std::string index_path = path_join(sweep_dir, "index.csv");
  if (!path_exists(index_path))
    throw InputError(index_path + ": not found (is " + sweep_dir + " a sweep directory?)");
  const std::vector<std::vector<std::string>> lines =
      parse_csv(read_text_file(index_path), index_path);
  const std::vector<std::string> header = lines.empty() ? std::vector<std::string>{} : lines[0];
  auto col = [&](const std::string& name) -> std::size_t {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw InputError(index_path + ": no column '" + name + "'");
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t c_run = col("run"), c_scen = col("scenario"), c_method = col("method"),
                    c_skey = col("sweep_key"), c_sval = col("sweep_value"), c_seed = col("seed"),
                    c_status = col("status"), c_summary = col("summary"),
                    c_ekey = col("eval_key"), c_evals = col("eval_values");
  std::map<std::string, std::size_t> seen;  // run -> its line
  for (std::size_t li = 1; li < lines.size(); ++li) {
    const std::vector<std::string>& f = lines[li];
    if (f.size() == 1 && f[0].empty()) continue;  // a blank line
    if (f.size() != header.size())
      throw InputError(index_path + ":" + std::to_string(li + 1) + ": expected " +
                       std::to_string(header.size()) + " fields, got " +
                       std::to_string(f.size()));
    if (!seen.emplace(f[c_run], li + 1).second)
      throw InputError(index_path + ":" + std::to_string(li + 1) + ": run " + f[c_run] +
                       " appears twice (also on line " + std::to_string(seen[f[c_run]]) +
                       "): a seed would count twice");
    RunEntry r;
    r.run = f[c_run];
    r.scenario = f[c_scen];
    r.method = f[c_method];
    r.sweep_key = f[c_skey];
    r.sweep_value = f[c_sval];
    r.seed = std::strtoull(f[c_seed].c_str(), nullptr, 10);
    r.status = f[c_status];
    r.eval_key = f[c_ekey];
    if (!f[c_evals].empty()) r.eval_values = split(f[c_evals], ';');
    r.dir = path_join(sweep_dir, r.run);
    r.summary_path = path_join(sweep_dir, f[c_summary]);
    if (r.status == "complete" && path_exists(r.summary_path)) {
      read_json_scalars(read_text_file(r.summary_path), r.summary_path, r.numbers, r.strings);
      check_summary(r, r.summary_path, r.numbers, r.strings, true);
      r.complete = true;
      for (const auto& v : r.eval_values) {
        const std::string p = RunLayout(path_join(r.dir, "eval_" + v)).summary();
        if (!path_exists(p)) continue;
        std::map<std::string, std::string> strings;
        read_json_scalars(read_text_file(p), p, r.evals[v], strings);
        check_summary(r, p, r.evals[v], strings, false);
      }
    }
    d.runs.push_back(std::move(r));
  }
  return d;
}

std::string learning_curves_csv(const SweepData& sweep) {
  std::string out = "scenario,sweep_value,method,episodes,return_mean,return_std,n\n";
  // (scenario, sweep value, method) -> episodes -> per-seed returns
  std::vector<std::string> order;
  std::map<std::string, std::map<double, std::vector<double>>> groups;
  for (const auto& r : sweep.runs) {
    if (!r.complete) continue;
    const std::string mpath = RunLayout(r.dir).metrics();
    if (!path_exists(mpath)) continue;
    const std::string text = read_text_file(mpath);
    if (!text.empty() && text.back() != '\n')
      throw InputError(mpath + ": its last line is cut (truncated)");
    const auto lines = lines_of(text);
    const long want = recorded_updates(r);
    if (want > 0 && static_cast<long>(lines.size()) - 1 != want)
      throw InputError(mpath + ": " + std::to_string(lines.size() ? lines.size() - 1 : 0) +
                       " rows, but run " + r.run + " recorded " + std::to_string(want) +
                       " updates (truncated?)");
    if (lines.size() < 2) continue;
    const auto head = split(lines[0], ',');
    const auto ie = std::find(head.begin(), head.end(), "episodes") - head.begin();
    const auto ir = std::find(head.begin(), head.end(), "return_mean") - head.begin();
    if (ie >= static_cast<long>(head.size()) || ir >= static_cast<long>(head.size()))
      throw InputError(mpath + ": no 'episodes' or 'return_mean' column");
    const std::string key = r.scenario + "," + r.sweep_value + "," + r.method;
    if (!groups.count(key)) order.push_back(key);
    auto& g = groups[key];
    for (std::size_t i = 1; i < lines.size(); ++i) {
      const auto f = split(lines[i], ',');
      if (f.size() != head.size())
        throw InputError(mpath + ":" + std::to_string(i + 1) + ": expected " +
                         std::to_string(head.size()) + " fields, got " + std::to_string(f.size()) +
                         " (truncated?)");
      g[to_double(f[ie])].push_back(to_double(f[ir]));
    }
  }
  for (const auto& key : order)
    for (const auto& [episodes, rets] : groups[key]) {
      const Stat s = mean_std(rets);
      out += key + "," + fmt(episodes, "%.9g") + "," + fmt(s.mean, "%.9g") + "," +
             fmt(s.std, "%.9g") + "," + std::to_string(s.n) + "\n";
    }
  return out;
}

namespace {

// A space-time file as the run wrote it: complete lines, and every one of the summary's episodes,
// each as long as the first (InputError naming the file otherwise: a truncated file is not
// plotted).
void check_spacetime(const RunEntry& r) {
  const std::string path = spacetime_path(r);
  const std::string text = read_text_file(path);
  if (!text.empty() && text.back() != '\n')
    throw InputError(path + ": its last line is cut (truncated)");
  const std::vector<std::string> lines = lines_of(text);
  if (lines.empty()) throw InputError(path + ": empty (truncated)");
  const auto head = split(lines[0], ',');
  const auto ie = std::find(head.begin(), head.end(), "episode") - head.begin();
  const auto it = std::find(head.begin(), head.end(), "time_s") - head.begin();
  if (ie >= static_cast<long>(head.size()) || it >= static_cast<long>(head.size()))
    throw InputError(path + ": no 'episode' or 'time_s' column");
  std::vector<std::string> episodes, last_time;  // in order of appearance
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = split(lines[i], ',');
    if (f.size() != head.size())
      throw InputError(path + ":" + std::to_string(i + 1) + ": expected " +
                       std::to_string(head.size()) + " fields, got " + std::to_string(f.size()) +
                       " (truncated?)");
    if (episodes.empty() || episodes.back() != f[ie]) {
      episodes.push_back(f[ie]);
      last_time.push_back("");
    }
    last_time.back() = f[it];
  }
  const double want = num(r.numbers, "episodes");
  if (static_cast<double>(episodes.size()) != want || last_time.back() != last_time.front())
    throw InputError(path + ": holds " + std::to_string(episodes.size()) +
                     " episode(s), the last "
                     "ending at " +
                     (last_time.empty() ? "?" : last_time.back()) + " s, but run " + r.run +
                     " recorded " + fmt(want, "%.0f") + " of equal length (truncated?)");
}

}  // namespace

AutomationData automation_csvs(const SweepData& sweep) {
  AutomationData a;
  a.velocity_csv = "label,method,time_s,velocity_mps,automation_on_s\n";
  a.spacetime_csv = "label,method,time_s,position_m,speed_mps,automation_on_s\n";
  std::map<std::string, const RunEntry*> pick;  // lowest seed per group
  std::vector<std::string> order;
  for (const auto& r : sweep.runs) {
    if (!r.complete || scenario_name(r) != "ring") continue;
    if (!(num(r.numbers, "automation_on_s") > 0)) continue;
    if (!path_exists(spacetime_path(r))) continue;
    const std::string key = r.scenario + (r.sweep_value.empty() ? "" : "_" + r.sweep_value) +
                            "," + r.method;
    if (!pick.count(key)) order.push_back(key);
    if (!pick.count(key) || r.seed < pick[key]->seed) pick[key] = &r;
  }
  for (const auto& key : order) {
    const RunEntry& r = *pick[key];
    check_spacetime(r);
    const std::string on = fmt(num(r.numbers, "automation_on_s"), "%.9g");
    std::ifstream in(spacetime_path(r));
    std::string line;
    std::getline(in, line);
    const auto head = split(line, ',');
    auto col = [&](const char* name) {
      const auto it = std::find(head.begin(), head.end(), name);
      if (it == head.end())
        throw InputError(spacetime_path(r) + ": no column '" + std::string(name) + "'");
      return static_cast<std::size_t>(it - head.begin());
    };
    const std::size_t ce = col("episode"), ct = col("time_s"), cp = col("position_m"),
                      cv = col("speed_mps");
    std::string first_episode;
    std::vector<double> times;                    // in order of appearance
    std::map<double, std::pair<double, int>> sum;  // time -> (speed sum, count)
    while (std::getline(in, line)) {
      const auto f = split(line, ',');
      if (f.size() != head.size()) continue;
      if (first_episode.empty()) first_episode = f[ce];
      if (f[ce] != first_episode) break;
      const double t = to_double(f[ct]), v = to_double(f[cv]);
      auto& s = sum[t];
      s.first += v;
      s.second += 1;
      a.spacetime_csv += key + "," + f[ct] + "," + f[cp] + "," + f[cv] + "," + on + "\n";
    }
    for (const auto& [t, s] : sum)
      a.velocity_csv += key + "," + fmt(t, "%.9g") + "," + fmt(s.first / s.second, "%.9g") + "," +
                        on + "\n";
    ++a.runs;
  }
  return a;
}

namespace {

// The report's files are written into a staging directory inside `out_dir` and moved into place
// only once every one of them, plots included, is written: a report that fails leaves no tables.
class Staging {
 public:
  explicit Staging(const std::string& out_dir)
      : out_(out_dir),
        dir_(path_join(out_dir, ".report." + std::to_string(getpid()) + ".partial")) {
    std::error_code ec;
    fs::remove_all(dir_, ec);
    make_dirs(path_join(dir_, "data"));
  }
  ~Staging() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  const std::string& dir() const { return dir_; }
  // Moves every staged file to its place under out_dir.
  void publish() const {
    make_dirs(path_join(out_, "data"));
    for (const auto& e : fs::recursive_directory_iterator(dir_)) {
      if (!e.is_regular_file()) continue;
      const fs::path rel = fs::relative(e.path(), dir_);
      std::error_code ec;
      fs::rename(e.path(), fs::path(out_) / rel, ec);
      if (ec)
        throw RuntimeError("cavg report: cannot move " + e.path().string() + " to " +
                           (fs::path(out_) / rel).string() + ": " + ec.message());
    }
  }

 private:
  std::string out_, dir_;
};

// The interpreter and the plot script of the report (InputError when either is missing).
std::pair<std::string, std::string> plotter(const ReportOptions& opt) {
  std::string python = opt.python;
  if (python.empty() && std::getenv("CAVG_PYTHON")) python = std::getenv("CAVG_PYTHON");
  // Debian's interpreter first: python3-matplotlib is installed for it, not for other pythons.
  if (python.empty() && !find_executable("/usr/bin/python3").empty()) python = "/usr/bin/python3";
  if (python.empty()) python = find_executable("python3");
  if (python.empty()) throw InputError("cavg report: python3 not found (set CAVG_PYTHON)");
  std::string script = opt.plot_script;
  if (script.empty() && std::getenv("CAVG_PLOT_SCRIPT")) script = std::getenv("CAVG_PLOT_SCRIPT");
  if (script.empty()) {
    const std::string near = path_join(fs::path(own_executable()).parent_path().string(), "../tools/plot_report.py");
    script = path_exists(near) ? near : std::string(CAVG_SOURCE_DIR) + "/tools/plot_report.py";
  }
  if (!path_exists(script))
    throw InputError("cavg report: plot script not found: " + script + " (set CAVG_PLOT_SCRIPT)");
  return {python, script};
}

}  // namespace

void write_report(const std::string& sweep_dir, const std::string& out_dir,
                  const ReportOptions& opt) {
  // Everything is read and checked before anything is written.
  const SweepData sweep = load_sweep(sweep_dir);
  const Tables t = build_tables(sweep);
  const std::string curves = learning_curves_csv(sweep);
  const AutomationData a = automation_csvs(sweep);
  std::pair<std::string, std::string> plot;
  if (opt.plots) plot = plotter(opt);
  make_dirs(out_dir);
  const Staging stage(out_dir);
  const std::string data = path_join(stage.dir(), "data");
  write_file_atomic(path_join(stage.dir(), "tables.md"), t.markdown);
  write_file_atomic(path_join(stage.dir(), "tables.csv"), t.csv);
  write_file_atomic(path_join(data, "curves.csv"), curves);
  write_file_atomic(path_join(data, "velocity.csv"), a.velocity_csv);
  write_file_atomic(path_join(data, "spacetime.csv"), a.spacetime_csv);
  if (opt.plots) {
    const int rc = run_inheriting({plot.first, plot.second, "--data", data, "--out", stage.dir()});
    if (rc != 0)
      throw RuntimeError("cavg report: " + plot.second + " failed with exit code " +
                         std::to_string(rc) +
                         " (an empty or blank plot, or matplotlib missing: apt-get install "
                         "python3-matplotlib)");
  }
  stage.publish();
}

}  // namespace cavg::suite
