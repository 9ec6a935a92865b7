// The tables of a sweep report (Markdown and CSV): the main tables, the swept-key tables and the
// extra evaluations, each beside the paper's numbers.
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/suite/report.hpp"
#include "suite/report_util.hpp"

namespace cavg::suite {

namespace {

using namespace report_detail;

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
                              {"outflow_vph", "outflow (veh/h)"},
                              {"waiting_to_enter", "waiting to enter (veh)"},
                              {"velocity_with_waiting", "velocity, waiting at 0 (m/s)"},
                              {"travel_time", "travel time (s)"},
                              {"teleports_per_episode", "teleports / episode"}};

// The throughput columns, shown only in the tables of open networks (the merge, a user's own
// network), in column order: scenarios.md section 8's figures.
const char* const kOpenNetworkOnly[] = {"outflow_vph", "waiting_to_enter", "velocity_with_waiting",
                                        "travel_time", "teleports_per_episode"};

const char* metric_title(const std::string& id) {
  for (const auto& m : kMetrics)
    if (id == m.id) return m.title;
  return "";
}

double metric(const std::map<std::string, double>& n, const std::string& id) {
  if (id == "velocity_mps") return num(n, "velocity_mean_mps");
  if (id == "acc_mps2") return num(n, "accel_abs_mean_mps2");
  if (id == "return") return num(n, "return_mean");
  // A summary's count over its episodes (NaN when the count or the episodes are absent).
  const auto per_episode = [&](const char* key) {
    const double e = num(n, "episodes");
    return e > 0 ? num(n, key) / e : kNaN;
  };
  if (id == "collisions_per_episode") return per_episode("collisions");
  if (id == "outflow_vph") return num(n, "outflow_vph");
  if (id == "waiting_to_enter") return num(n, "waiting_to_enter_mean");  // absent before
  if (id == "velocity_with_waiting") return num(n, "velocity_with_waiting_mps");  // absent before
  if (id == "travel_time") return num(n, "travel_time_mean_s");  // absent before
  if (id == "teleports_per_episode") return per_episode("teleports");  // absent before
  return kNaN;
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

// The complete runs of a sweep.
struct Runs {
  std::vector<const RunEntry*> done;
  template <class Pred>
  std::vector<const RunEntry*> where(Pred pred) const {
    std::vector<const RunEntry*> out;
    for (const RunEntry* r : done)
      if (pred(*r)) out.push_back(r);
    return out;
  }
};

Stat stat_of(const std::vector<const RunEntry*>& rs, const std::string& id) {
  std::vector<double> v;
  for (const RunEntry* r : rs) v.push_back(metric(r->numbers, id));
  return mean_std(v);
}

// 1. Main tables: scenarios without a swept key.
void main_tables(const Runs& runs, std::string& md, CsvOut& csv) {
  const auto main_runs = runs.where([](const RunEntry& r) { return r.sweep_key.empty(); });
  for (const std::string& label :
       unique_in_order(main_runs, [](const RunEntry* r) { return r->scenario; })) {
    const auto rs = runs.where([&](const RunEntry& r) {
      return r.sweep_key.empty() && r.scenario == label;
    });
    const std::string scen = scenario_name(*rs.front());
    const ScenarioConfigEntry* entry = find_scenario_config(scen);
    const bool open = entry && entry->open;  // the throughput columns
    md += "## " + label + " (" + scen + ")\n\n";
    std::vector<std::string> head = {"method",        "n",         "velocity (m/s)",
                                     "paper velocity", "acc (m/s^2)", "paper acc (m/s^2)",
                                     "return",        "paper return", "collisions / episode"};
    if (open)
      for (const char* id : kOpenNetworkOnly) head.push_back(metric_title(id));
    md += md_row(head) + md_rule(head.size());
    for (const std::string& method :
         unique_in_order(rs, [](const RunEntry* r) { return r->method; })) {
      const auto mr = runs.where([&](const RunEntry& r) {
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
      if (open)
        for (const char* id : kOpenNetworkOnly) row.push_back(cell(st[id]));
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
}

// 2. Swept-key tables.
void sweep_tables(const Runs& runs, std::string& md, CsvOut& csv) {
  const auto swept = runs.where([](const RunEntry& r) { return !r.sweep_key.empty(); });
  for (const std::string& group : unique_in_order(
           swept, [](const RunEntry* r) { return r->scenario + "\x1f" + r->sweep_key; })) {
    const auto sep = group.find('\x1f');
    const std::string label = group.substr(0, sep), key = group.substr(sep + 1);
    const auto rs = runs.where([&](const RunEntry& r) {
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
          const auto mr = runs.where([&](const RunEntry& r) {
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
        const auto mr = runs.where([&](const RunEntry& r) {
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
}

// 3. Extra evaluations (e.g. target-speed generalisation).
void eval_tables(const Runs& runs, std::string& md, CsvOut& csv) {
  const auto evald = runs.where([](const RunEntry& r) { return !r.eval_values.empty(); });
  for (const std::string& group : unique_in_order(
           evald, [](const RunEntry* r) { return r->scenario + "\x1f" + r->sweep_value; })) {
    const auto sep = group.find('\x1f');
    const std::string label = group.substr(0, sep), sval = group.substr(sep + 1);
    const auto rs = runs.where([&](const RunEntry& r) {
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
}

}  // namespace

Tables build_tables(const SweepData& sweep) {
  Tables t;
  CsvOut csv;
  std::string& md = t.markdown;
  Runs runs;
  std::vector<const RunEntry*>& done = runs.done;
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

  main_tables(runs, md, csv);
  sweep_tables(runs, md, csv);
  eval_tables(runs, md, csv);
  if (done.empty()) md += "No complete runs yet.\n";
  t.csv = csv.text;
  return t;
}

}  // namespace cavg::suite
