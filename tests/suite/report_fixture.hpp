// Fabricated sweep directories for the report tests: runs with chosen summaries, an index.csv,
// and the report's CSV read back by row key.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cavg/common/files.hpp"
#include "cavg/suite/sweep.hpp"
#include "test_files.hpp"

namespace report_fixture {

namespace fs = std::filesystem;
using namespace cavg;


inline std::string tmpdir(const std::string& name) {
  return suite_test_files::fresh_tmpdir("cavg_test_report_", name);
}
using suite_test_files::write;

struct FakeRun {
  std::string scenario_label, scenario, method, sweep_key, sweep_value, status = "complete";
  int seed = 1;
  double velocity = 0, acc = 0, ret = 0, outflow = 0, automation_on_s = 0;
  double waiting = -1;  // waiting_to_enter_mean; < 0: absent (summaries written before it)
  double velocity_waiting = -1;  // velocity_with_waiting_mps; < 0: absent (likewise)
  double travel_time = -1;       // travel_time_mean_s; < 0: absent (likewise)
  int teleports = -1;            // teleports; < 0: absent (likewise)
  int collisions = 0, episodes = 2;
  std::map<std::string, double> eval_returns;  // eval value -> return_mean
  std::string name() const {
    return scenario_label + "__" + method +
           (sweep_key.empty() ? "" : "__" + sweep_key.substr(sweep_key.rfind('.') + 1) + "-" +
                                         sweep_value) +
           "__s" + std::to_string(seed);
  }
};

inline std::string summary(const FakeRun& r, double ret) {
  std::ostringstream s;
  s.precision(17);
  s << "{\n  \"scenario\": \"" << r.scenario << "\",\n  \"method\": \"" << r.method
    << "\",\n  \"seed\": " << r.seed << ",\n  \"episodes\": " << r.episodes
    << ",\n  \"velocity_mean_mps\": " << r.velocity << ",\n  \"velocity_std_mps\": 0.1"
    << ",\n  \"accel_abs_mean_mps2\": " << r.acc << ",\n  \"return_mean\": " << ret
    << ",\n  \"return_std\": 1.0,\n  \"collisions\": " << r.collisions
    << ",\n  \"outflow_vph\": " << r.outflow << ",\n  \"automation_on_s\": " << r.automation_on_s;
  if (r.waiting >= 0) s << ",\n  \"waiting_to_enter_mean\": " << r.waiting;
  if (r.velocity_waiting >= 0) s << ",\n  \"velocity_with_waiting_mps\": " << r.velocity_waiting;
  if (r.travel_time >= 0) s << ",\n  \"travel_time_mean_s\": " << r.travel_time;
  if (r.teleports >= 0) s << ",\n  \"teleports\": " << r.teleports;
  s
    << ",\n  \"sumo_version\": \"1.15.0\",\n  \"config_hash\": \"00\",\n"
    << "  \"episode_returns\": [1, 2],\n  \"episode_velocity_mps\": [3, 4]\n}\n";
  return s.str();
}

// Writes the run directories and index.csv (the format of suite::index_csv).
inline void fabricate(const std::string& dir, const std::vector<FakeRun>& runs,
               const std::string& eval_key = "", const std::string& eval_values = "") {
  std::string index = std::string(suite::kIndexHeader) + "\n";
  for (const auto& r : runs) {
    const std::string rel = r.name() + (r.method == "idm" ? "/summary.json" : "/eval/summary.json");
    if (r.status == "complete") write(dir + "/" + rel, summary(r, r.ret));
    for (const auto& [v, ret] : r.eval_returns)
      write(dir + "/" + r.name() + "/eval_" + v + "/summary.json", summary(r, ret));
    index += r.name() + "," + r.scenario_label + "," + r.method + "," + r.sweep_key + "," +
             r.sweep_value + "," + std::to_string(r.seed) + "," + r.status + ",1.0," + rel + "," +
             (r.eval_returns.empty() ? "" : eval_key) + "," +
             (r.eval_returns.empty() ? "" : eval_values) + ",\n";
  }
  write(dir + "/index.csv", index);
}

// tables.csv rows keyed by "table|scenario|method|sweep_value|eval_value|metric".
inline std::map<std::string, std::vector<std::string>> csv_rows(const std::string& csv) {
  std::map<std::string, std::vector<std::string>> out;
  std::stringstream ss(csv);
  std::string line;
  std::getline(ss, line);
  EXPECT_EQ(line,
            "table,scenario,method,sweep_key,sweep_value,eval_key,eval_value,metric,mean,std,n,"
            "paper_mean,paper_std");
  while (std::getline(ss, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    if (line.back() == ',') f.push_back("");
    EXPECT_EQ(f.size(), 13u) << line;
    out[f[0] + "|" + f[1] + "|" + f[2] + "|" + f[4] + "|" + f[6] + "|" + f[7]] = f;
  }
  return out;
}

inline double d(const std::string& s) { return s.empty() ? NAN : std::stod(s); }


}  // namespace report_fixture
