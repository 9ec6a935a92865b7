// The numbers of the paper's tables (paper_results.md), which the sweep report sets beside ours.
#include <string>
#include <vector>

#include "cavg/suite/report.hpp"
#include "suite/report_util.hpp"

namespace cavg::suite {

using report_detail::kNaN;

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

const PaperRow* report_detail::paper_row(const std::string& scenario, const std::string& method) {
  for (const auto& p : paper_main_table())
    if (p.scenario == scenario && p.method == method) return &p;
  return nullptr;
}

const PaperAblation* report_detail::paper_ablation(const std::string& key, const std::string& value) {
  for (const auto& p : paper_ablations())
    if (p.key == key && p.value == value) return &p;
  return nullptr;
}

}  // namespace cavg::suite
