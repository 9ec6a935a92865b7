// Sweep reports: tables (Markdown, CSV), plot data, and the call of tools/plot_report.py.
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
#include <set>
#include <sstream>

#include "cavg/common/csv.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/json.hpp"
#include "cavg/common/process.hpp"

namespace fs = std::filesystem;

namespace cavg::suite {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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

double num(const std::map<std::string, double>& m, const std::string& key) {
  const auto it = m.find(key);
  return it == m.end() ? kNaN : it->second;
}

std::string fmt(double v, const char* f = "%.3f") {
  if (!std::isfinite(v)) return "";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// "mean ± std", "mean" (no std), or "-" (no value).
std::string cell(double mean, double sd, const char* f = "%.3f") {
  if (!std::isfinite(mean)) return "-";
  if (!std::isfinite(sd)) return fmt(mean, f);
  return fmt(mean, f) + " ± " + fmt(sd, f);
}
std::string cell(const Stat& s, const char* f = "%.3f") {
  if (s.n == 0) return "-";
  return cell(s.mean, s.std, f);
}

template <class T, class F>
std::vector<std::string> unique_in_order(const std::vector<T>& xs, F key) {
  std::vector<std::string> out;
  for (const auto& x : xs) {
    const std::string k = key(x);
    if (std::find(out.begin(), out.end(), k) == out.end()) out.push_back(k);
  }
  return out;
}

// The per-seed metrics of a summary, in table order.
struct MetricDef {
  const char* id;
  const char* title;
};
const MetricDef kMetrics[] = {{"velocity_mps", "velocity (m/s)"},
                              {"acc_mps2", "acc (m/s^2)"},
                              {"return", "return"},
                              {"collisions_per_episode", "collisions / episode"},
                              {"outflow_vph", "outflow (veh/h)"}};

double metric(const std::map<std::string, double>& n, const std::string& id) {
  if (id == "velocity_mps") return num(n, "velocity_mean_mps");
  if (id == "acc_mps2") return num(n, "accel_abs_mean_mps2");
  if (id == "return") return num(n, "return_mean");
  if (id == "collisions_per_episode") {
    const double e = num(n, "episodes");
    return e > 0 ? num(n, "collisions") / e : kNaN;
  }
  if (id == "outflow_vph") return num(n, "outflow_vph");
  return kNaN;
}

std::string scenario_name(const RunEntry& r) {
  const auto it = r.strings.find("scenario");
  return it == r.strings.end() ? "" : it->second;
}

const PaperRow* paper_row(const std::string& scenario, const std::string& method) {
  for (const auto& p : paper_main_table())
    if (p.scenario == scenario && p.method == method) return &p;
  return nullptr;
}

const PaperAblation* paper_ablation(const std::string& key, const std::string& value) {
  for (const auto& p : paper_ablations())
    if (p.key == key && p.value == value) return &p;
  return nullptr;
}

struct CsvOut {
  std::string text =
      "table,scenario,method,sweep_key,sweep_value,eval_key,eval_value,metric,mean,std,n,"
      "paper_mean,paper_std\n";
  void add(const std::string& table, const std::string& scen, const std::string& method,
           const std::string& skey, const std::string& sval, const std::string& ekey,
           const std::string& eval, const std::string& metric, const Stat& s,
           double paper_mean = kNaN, double paper_std = kNaN) {
    text += table + "," + scen + "," + method + "," + skey + "," + sval + "," + ekey + "," + eval +
            "," + metric + "," + fmt(s.mean, "%.12g") + "," + fmt(s.std, "%.12g") + "," +
            std::to_string(s.n) + "," + fmt(paper_mean, "%.12g") + "," + fmt(paper_std, "%.12g") +
            "\n";
  }
};

std::string md_row(const std::vector<std::string>& cells) {
  std::string s = "|";
  for (const auto& c : cells) s += " " + c + " |";
  return s + "\n";
}
std::string md_rule(std::size_t n) {
  std::string s = "|";
  for (std::size_t i = 0; i < n; ++i) s += "---|";
  return s + "\n";
}

std::string spacetime_path(const RunEntry& r) {
  return path_join(r.dir, r.method == "idm" ? "spacetime.csv" : "eval/spacetime.csv");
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

const std::vector<PaperRow>& paper_main_table() {
  static const std::vector<PaperRow> rows = {
      // paper_results.md: ring (22 vehicles, horizon 3000, target 30 km/h)
      {"ring", "idm", 2.754, kNaN, 3.318, kNaN, 424.12, kNaN},
      {"ring", "ddpg", 3.134, 0.148, 2.718, 0.378, -70.063, 70.506},
      {"ring", "ppo", 3.165, 0.145, 3.129, 0.369, -676.959, 65.046},
      {"ring", "maddpg", 3.270, 0.148, 2.121, 0.366, 779.140, 29.178},
      {"ring", "mappo", 3.379, 0.142, 2.782, 0.325, 776.225, 20.121},
      {"ring", "marl_cavg", 3.391, 0.092, 0.835, 0.171, 2593.99, 51.820},
      // figure eight (14 vehicles, 7 CAVs, horizon 1500)
      {"figure_eight", "idm", 4.531, kNaN, 9.205, kNaN, 500.87, kNaN},
      {"figure_eight", "ddpg", 4.325, 2.091, 8.619, 3.191, 379.061, 46.852},
      {"figure_eight", "ppo", 4.064, 2.415, 8.812, 4.090, 357.946, 64.509},
      {"figure_eight", "maddpg", 4.879, 1.231, 6.192, 2.213, 618.641, 32.796},
      {"figure_eight", "mappo", 4.875, 1.312, 6.819, 2.131, 619.89, 24.139},
      {"figure_eight", "marl_cavg", 4.265, 1.913, 3.123, 1.139, 669.119, 28.895},
      // merge (PR 0.25, horizon 600)
      {"merge", "idm", 2.881, kNaN, 6.386, kNaN, 339.24, kNaN},
      {"merge", "ddpg", 4.512, 1.021, 3.87, 1.013, 318.327, 18.149},
      {"merge", "ppo", 4.663, 2.183, 3.88, 1.216, 321.415, 15.291},
      {"merge", "maddpg", 4.718, 1.132, 4.123, 1.516, 325.659, 12.261},
      {"merge", "mappo", 4.723, 1.912, 3.298, 1.158, 365.732, 12.261},
      {"merge", "marl_cavg", 4.719, 1.294, 2.213, 1.391, 398.220, 9.5703},
  };
  return rows;
}

const std::vector<PaperAblation>& paper_ablations() {
  static const std::vector<PaperAblation> rows = {
      {"graph.adjacency", "position", 2490.99, 20.149},
      {"graph.adjacency", "velocity", 2601.87, 19.825},
      {"graph.adjacency", "both", 2710.32, 23.581},
      {"model.heads", "0", 2423.19, 39.193},
      {"model.heads", "2", 2515.89, 48.131},
      {"model.heads", "4", 2566.23, 43.123},
      {"model.heads", "6", 2586.23, 41.641},
      {"model.heads", "8", 2624.20, 41.213},
      {"model.heads", "10", 2516.10, 39.142},
  };
  return rows;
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
  for (std::size_t li = 1; li < lines.size(); ++li) {
    const std::vector<std::string>& f = lines[li];
    if (f.size() == 1 && f[0].empty()) continue;  // a blank line
    if (f.size() != header.size())
      throw InputError(index_path + ":" + std::to_string(li + 1) + ": expected " +
                       std::to_string(header.size()) + " fields, got " +
                       std::to_string(f.size()));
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
      r.complete = true;
      for (const auto& v : r.eval_values) {
        const std::string p = path_join(path_join(r.dir, "eval_" + v), "summary.json");
        if (!path_exists(p)) continue;
        std::map<std::string, std::string> strings;
        read_json_scalars(read_text_file(p), p, r.evals[v], strings);
      }
    }
    d.runs.push_back(std::move(r));
  }
  return d;
}

Tables build_tables(const SweepData& sweep) {
  Tables t;
  CsvOut csv;
  std::string& md = t.markdown;
  std::vector<const RunEntry*> done;
  int failed = 0, pending = 0;
  for (const auto& r : sweep.runs) {
    if (r.complete) done.push_back(&r);
    else if (r.status == "failed") ++failed;
    else ++pending;
  }
  md += "# Sweep report\n\n";
  md += "Runs: " + std::to_string(sweep.runs.size()) + " (" + std::to_string(done.size()) +
        " complete, " + std::to_string(failed) + " failed, " + std::to_string(pending) +
        " pending or incomplete; only complete runs are counted).\n\n";
  md += "Each cell: mean across seeds ± sample standard deviation across seeds (n - 1 "
        "denominator; no ± for a single seed). Each seed's value is its final evaluation's mean "
        "over episodes. n = number of seeds.\n\n";
  md += "Acc: mean |acceleration| of the CAVs in m/s^2. The paper prints its acc column in "
        "\"0.1 m^2/s\", read here as 0.1 m/s^2: its numbers are multiplied by 0.1 before being "
        "set beside ours (e.g. the paper's ring IDM 3.318 appears as 0.3318). Paper returns "
        "depend on its reward scale: compare their ordering only.\n\n";

  auto runs_where = [&](auto pred) {
    std::vector<const RunEntry*> out;
    for (const RunEntry* r : done)
      if (pred(*r)) out.push_back(r);
    return out;
  };
  auto stat_of = [](const std::vector<const RunEntry*>& rs, const std::string& id) {
    std::vector<double> v;
    for (const RunEntry* r : rs) v.push_back(metric(r->numbers, id));
    return mean_std(v);
  };

  // 1. Main tables: scenarios without a swept key.
  const auto main_runs = runs_where([](const RunEntry& r) { return r.sweep_key.empty(); });
  for (const std::string& label :
       unique_in_order(main_runs, [](const RunEntry* r) { return r->scenario; })) {
    const auto rs = runs_where([&](const RunEntry& r) {
      return r.sweep_key.empty() && r.scenario == label;
    });
    const std::string scen = scenario_name(*rs.front());
    const bool merge = scen == "merge";
    md += "## " + label + " (" + scen + ")\n\n";
    std::vector<std::string> head = {"method",        "n",         "velocity (m/s)",
                                     "paper velocity", "acc (m/s^2)", "paper acc (m/s^2)",
                                     "return",        "paper return", "collisions / episode"};
    if (merge) head.push_back("outflow (veh/h)");
    md += md_row(head) + md_rule(head.size());
    for (const std::string& method :
         unique_in_order(rs, [](const RunEntry* r) { return r->method; })) {
      const auto mr = runs_where([&](const RunEntry& r) {
        return r.sweep_key.empty() && r.scenario == label && r.method == method;
      });
      const PaperRow* p = paper_row(scen, method);
      std::map<std::string, Stat> st;
      for (const auto& m : kMetrics) st[m.id] = stat_of(mr, m.id);
      std::vector<std::string> row = {
          method,
          std::to_string(st["return"].n),
          cell(st["velocity_mps"]),
          p ? cell(p->velocity, p->velocity_std) : "-",
          cell(st["acc_mps2"], "%.4f"),  // the paper's 3 decimals of 0.1 m/s^2
          p ? cell(p->acc * kPaperAccToMps2, p->acc_std * kPaperAccToMps2, "%.4f") : "-",
          cell(st["return"]),
          p ? cell(p->ret, p->ret_std) : "-",
          cell(st["collisions_per_episode"])};
      if (merge) row.push_back(cell(st["outflow_vph"]));
      md += md_row(row);
      for (const auto& m : kMetrics) {
        double pm = kNaN, ps = kNaN;
        if (p && std::string(m.id) == "velocity_mps") pm = p->velocity, ps = p->velocity_std;
        if (p && std::string(m.id) == "acc_mps2")
          pm = p->acc * kPaperAccToMps2, ps = p->acc_std * kPaperAccToMps2;
        if (p && std::string(m.id) == "return") pm = p->ret, ps = p->ret_std;
        csv.add("main", label, method, "", "", "", "", m.id, st[m.id], pm, ps);
      }
    }
    md += "\n";
  }

  // 2. Swept-key tables.
  const auto swept = runs_where([](const RunEntry& r) { return !r.sweep_key.empty(); });
  for (const std::string& group : unique_in_order(
           swept, [](const RunEntry* r) { return r->scenario + "\x1f" + r->sweep_key; })) {
    const auto sep = group.find('\x1f');
    const std::string label = group.substr(0, sep), key = group.substr(sep + 1);
    const auto rs = runs_where([&](const RunEntry& r) {
      return r.scenario == label && r.sweep_key == key;
    });
    const std::string scen = scenario_name(*rs.front());
    const auto values = unique_in_order(rs, [](const RunEntry* r) { return r->sweep_value; });
    const auto methods = unique_in_order(rs, [](const RunEntry* r) { return r->method; });
    for (const char* id : {"return", "velocity_mps"}) {
      md += "## " + label + " (" + scen + "): " + (std::string(id) == "return" ? "return" :
                                                   "velocity (m/s)") + " vs " + key + "\n\n";
      std::vector<std::string> head = {"method"};
      for (const auto& v : values) head.push_back(key + " = " + v);
      md += md_row(head) + md_rule(head.size());
      for (const auto& method : methods) {
        std::vector<std::string> row = {method};
        for (const auto& v : values) {
          const auto mr = runs_where([&](const RunEntry& r) {
            return r.scenario == label && r.sweep_key == key && r.method == method &&
                   r.sweep_value == v;
          });
          const Stat s = stat_of(mr, id);
          row.push_back(cell(s) + (s.n ? " (n=" + std::to_string(s.n) + ")" : ""));
        }
        md += md_row(row);
      }
      if (std::string(id) == "return" && scen == "ring") {
        bool any = false;
        std::vector<std::string> row = {"paper (marl_cavg)"};
        for (const auto& v : values) {
          const PaperAblation* p = paper_ablation(key, v);
          any = any || p;
          row.push_back(p ? cell(p->ret, p->ret_std) : "-");
        }
        if (any) md += md_row(row);
      }
      md += "\n";
    }
    for (const auto& method : methods)
      for (const auto& v : values) {
        const auto mr = runs_where([&](const RunEntry& r) {
          return r.scenario == label && r.sweep_key == key && r.method == method &&
                 r.sweep_value == v;
        });
        if (mr.empty()) continue;
        const PaperAblation* p = scen == "ring" && method == "marl_cavg"
                                     ? paper_ablation(key, v) : nullptr;
        for (const auto& m : kMetrics) {
          const bool ret = std::string(m.id) == "return";
          csv.add("sweep", label, method, key, v, "", "", m.id, stat_of(mr, m.id),
                  p && ret ? p->ret : kNaN, p && ret ? p->ret_std : kNaN);
        }
      }
  }

  // 3. Extra evaluations (e.g. target-speed generalisation).
  const auto evald = runs_where([](const RunEntry& r) { return !r.eval_values.empty(); });
  for (const std::string& group : unique_in_order(
           evald, [](const RunEntry* r) { return r->scenario + "\x1f" + r->sweep_value; })) {
    const auto sep = group.find('\x1f');
    const std::string label = group.substr(0, sep), sval = group.substr(sep + 1);
    const auto rs = runs_where([&](const RunEntry& r) {
      return !r.eval_values.empty() && r.scenario == label && r.sweep_value == sval;
    });
    const std::string key = rs.front()->eval_key;
    const std::string skey = rs.front()->sweep_key;
    const auto& values = rs.front()->eval_values;
    md += "## " + label + (sval.empty() ? "" : " (" + skey + " = " + sval + ")") +
          ": return evaluated at other " + key +
          " (% change against the method's own main evaluation)\n\n";
    std::vector<std::string> head = {"method", "main evaluation"};
    for (const auto& v : values) head.push_back(key + " = " + v);
    md += md_row(head) + md_rule(head.size());
    for (const auto& method : unique_in_order(rs, [](const RunEntry* r) { return r->method; })) {
      std::vector<const RunEntry*> mr;
      for (const RunEntry* r : rs)
        if (r->method == method) mr.push_back(r);
      const Stat base = stat_of(mr, "return");
      csv.add("eval", label, method, skey, sval, key, "", "return", base);
      std::vector<std::string> row = {method, cell(base)};
      for (const auto& v : values) {
        std::vector<double> xs;
        for (const RunEntry* r : mr) {
          const auto it = r->evals.find(v);
          xs.push_back(it == r->evals.end() ? kNaN : metric(it->second, "return"));
        }
        const Stat s = mean_std(xs);
        Stat change;
        if (s.n && base.n && base.mean != 0) {
          change.mean = 100.0 * (s.mean - base.mean) / std::abs(base.mean);
          change.n = s.n;
        }
        csv.add("eval", label, method, skey, sval, key, v, "return", s);
        csv.add("eval", label, method, skey, sval, key, v, "return_change_pct", change);
        row.push_back(cell(s) + (std::isfinite(change.mean)
                                     ? " (" + fmt(change.mean, "%+.1f") + " %)" : ""));
      }
      md += md_row(row);
    }
    md += "\n";
  }
  if (done.empty()) md += "No complete runs yet.\n";
  t.csv = csv.text;
  return t;
}

std::string learning_curves_csv(const SweepData& sweep) {
  std::string out = "scenario,sweep_value,method,episodes,return_mean,return_std,n\n";
  // (scenario, sweep value, method) -> episodes -> per-seed returns
  std::vector<std::string> order;
  std::map<std::string, std::map<double, std::vector<double>>> groups;
  for (const auto& r : sweep.runs) {
    if (!r.complete) continue;
    const std::string mpath = path_join(r.dir, "metrics.csv");
    if (!path_exists(mpath)) continue;
    const auto lines = lines_of(read_text_file(mpath));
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
      if (f.size() != head.size()) continue;  // a torn last line cannot occur (atomic), but skip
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

void write_report(const std::string& sweep_dir, const std::string& out_dir,
                  const ReportOptions& opt) {
  const SweepData sweep = load_sweep(sweep_dir);
  make_dirs(out_dir);
  const Tables t = build_tables(sweep);
  write_file_atomic(path_join(out_dir, "tables.md"), t.markdown);
  write_file_atomic(path_join(out_dir, "tables.csv"), t.csv);
  const std::string data = path_join(out_dir, "data");
  make_dirs(data);
  write_file_atomic(path_join(data, "curves.csv"), learning_curves_csv(sweep));
  const AutomationData a = automation_csvs(sweep);
  write_file_atomic(path_join(data, "velocity.csv"), a.velocity_csv);
  write_file_atomic(path_join(data, "spacetime.csv"), a.spacetime_csv);
  if (!opt.plots) return;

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
  const int rc = run_inheriting({python, script, "--data", data, "--out", out_dir});
  if (rc != 0)
    throw RuntimeError("cavg report: " + script + " failed with exit code " + std::to_string(rc) +
                       " (an empty or blank plot, or matplotlib missing: apt-get install "
                       "python3-matplotlib)");
}

}  // namespace cavg::suite
