// The committed networks/<variant>/ and sumo_cfg/<variant>/ files are exactly what the library
// writes from experiments/<variant>.yaml (byte for byte), and the configs hold the paper's numbers.
//
// tools/regen_networks.sh rewrites the committed files with `cavg netgen --variant`.
#include <cstdlib>
#include <filesystem>
#include <set>

#include "cavg/common/config.hpp"
#include "cavg/scenario/scenario.hpp"
#include "test_util.hpp"

namespace cavg::scenario {
namespace {

namespace fs = std::filesystem;
using testing::slurp;
using testing::TempDir;

const char* kVariants[] = {"ring-v0",  "ring-v1",  "ring-v2",  "eight-v0", "eight-v1",
                           "eight-v2", "merge-v0", "merge-v1", "merge-v2"};

Config variant_config(const std::string& v) {
  return load_config(std::string(CAVG_SOURCE_DIR) + "/experiments/" + v + ".yaml");
}

std::set<std::string> files_in(const fs::path& dir) {
  std::set<std::string> names;
  if (!fs::is_directory(dir)) return names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

TEST(Regeneration, CommittedFilesMatchLibraryOutput) {
  TempDir tmp;
  const fs::path src = CAVG_SOURCE_DIR;
  for (const char* v : kVariants) {
    write_variant(variant_config(v), v, tmp.str());
    for (const char* sub : {"networks", "sumo_cfg"}) {
      const fs::path fresh = fs::path(tmp.str()) / sub / v, committed = src / sub / v;
      const std::set<std::string> names = files_in(fresh);
      ASSERT_FALSE(names.empty());
      EXPECT_EQ(names, files_in(committed)) << committed << " (run tools/regen_networks.sh)";
      for (const std::string& n : names)
        EXPECT_TRUE(fs::exists(committed / n) &&
                    slurp((fresh / n).string()) == slurp((committed / n).string()))
            << (committed / n)
            << " differs from the library's output (run tools/regen_networks.sh)";
    }
  }
}

TEST(Regeneration, VariantConfigsHoldPaperNumbers) {
  const double ring_pr[3] = {0.18, 0.55, 0.77};
  const int ring_cav[3] = {4, 12, 17};
  for (int i = 0; i < 3; ++i) {
    const Config c = variant_config("ring-v" + std::to_string(i));
    EXPECT_EQ(c.scenario.name, "ring");
    EXPECT_DOUBLE_EQ(c.scenario.ring.length_min_m, 230.0);
    EXPECT_FALSE(c.scenario.ring.length_is_range());
    EXPECT_EQ(c.traffic.vehicles, 22);
    EXPECT_DOUBLE_EQ(c.traffic.penetration, ring_pr[i]);
    EXPECT_EQ(cav_count(22, c.traffic.penetration), ring_cav[i]);
    EXPECT_EQ(c.traffic.max_agents, ring_cav[i]);
    EXPECT_EQ(c.env.horizon, 3000);
    EXPECT_EQ(c.env.warmup_steps, 750);
    EXPECT_DOUBLE_EQ(c.env.target_speed_mps, 30.0 / 3.6);
    EXPECT_DOUBLE_EQ(c.env.action_min_mps2, -1.0);
    EXPECT_DOUBLE_EQ(c.env.action_max_mps2, 1.0);
    EXPECT_EQ(c.method.name, "marl_cavg");
  }
  const int eight_lanes[3] = {1, 2, 1};
  const double eight_kmh[3] = {25.0, 25.0, 40.0};
  for (int i = 0; i < 3; ++i) {
    const Config c = variant_config("eight-v" + std::to_string(i));
    EXPECT_EQ(c.scenario.name, "figure_eight");
    EXPECT_EQ(c.scenario.figure_eight.lanes, eight_lanes[i]);
    EXPECT_DOUBLE_EQ(c.scenario.figure_eight.radius_m, 30.0);
    EXPECT_EQ(c.traffic.vehicles, 14);
    EXPECT_DOUBLE_EQ(c.traffic.penetration, 0.5);
    EXPECT_EQ(c.env.horizon, 1500);
    EXPECT_EQ(c.env.warmup_steps, 0);
    EXPECT_DOUBLE_EQ(c.env.target_speed_mps, eight_kmh[i] / 3.6);
    EXPECT_DOUBLE_EQ(c.env.action_min_mps2, -3.0);
    EXPECT_DOUBLE_EQ(c.env.action_max_mps2, 3.0);
  }
  const double inflow[3] = {1000.0, 1500.0, 2000.0};
  for (int i = 0; i < 3; ++i) {
    const Config c = variant_config("merge-v" + std::to_string(i));
    EXPECT_EQ(c.scenario.name, "merge");
    EXPECT_DOUBLE_EQ(c.scenario.merge.inflow_vph, inflow[i]);
    EXPECT_DOUBLE_EQ(c.scenario.merge.ramp_inflow_vph, 100.0);
    EXPECT_EQ(c.scenario.merge.highway_lanes, 1);
    EXPECT_DOUBLE_EQ(c.traffic.penetration, 0.25);
    EXPECT_EQ(c.env.horizon, 600);
    EXPECT_EQ(c.env.warmup_steps, 3000);  // the waves need about 5 min to build up (scenarios.md s. 7)
    EXPECT_DOUBLE_EQ(c.env.target_speed_mps, 30.0 / 3.6);
    EXPECT_DOUBLE_EQ(c.env.action_min_mps2, -1.5);
    EXPECT_DOUBLE_EQ(c.env.action_max_mps2, 1.5);
  }
}


}  // namespace
}  // namespace cavg::scenario
