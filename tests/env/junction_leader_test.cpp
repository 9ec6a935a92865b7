// The env on a network whose leader search is the simulator's (the figure eight), when the
// simulator reports a leader on a conflicting junction path as SUMO's getLeader does: at the
// distance -DBL_MAX, its internal "brake now" marker. The env takes that leader at distance 0
// (bumper gap = the ego's minGap) instead of writing a gap of -inf into the observations, which
// made every policy output of the slot and of its graph neighbours NaN.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include "../support/fake_traffic_sim.hpp"
#include "cavg/common/config.hpp"
#include "cavg/env/sumo_env.hpp"
#include "cavg/scenario/scenario.hpp"

namespace cavg::env {
namespace {

namespace fs = std::filesystem;

/// The fake simulator, except that `ego`'s leader (the next vehicle along the lap) is reported
/// at SUMO's junction-foe distance.
class JunctionFoeSim : public cavg_test::FakeTrafficSim {
 public:
  using FakeTrafficSim::FakeTrafficSim;
  double leader(const std::string& id, double range_m, std::string& leader_id) override {
    const double d = FakeTrafficSim::leader(id, range_m, leader_id);
    if (id != ego || leader_id.empty()) return d;
    return -std::numeric_limits<double>::max();
  }
  std::string ego = "cav_0";
};

TEST(JunctionLeader, AFoeOnTheJunctionIsALeaderAtDistanceZero) {
  const Config cfg = parse_config(
      "scenario: {name: figure_eight}\n"
      "traffic: {vehicles: 4, penetration: 0.5}\n"
      "env: {warmup_steps: 0, horizon: 5}\n"
      "human: {noise_std: 0}\n",
      "junction_leader_test");
  const std::string dir =
      (fs::temp_directory_path() / ("cavg_junction_leader_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  const scenario::ScenarioSpec spec = scenario::build_figure_eight(cfg);
  const scenario::GeneratedFiles files =
      scenario::write_scenario(spec, dir + "/layout", cfg.sumo.netconvert);
  const scenario::NetworkLayout layout = scenario::read_layout(files.net_xml, spec);
  double min_gap = -1.0;
  for (const auto& t : spec.vtypes)
    if (t.id == "cav") min_gap = t.min_gap_m;
  ASSERT_GE(min_gap, 0.0);
  const double L = layout.total_length_m;
  {
    JunctionFoeSim sim(spec, layout);
    SumoMultiAgentEnv env(cfg, dir + "/env", sim);
    ASSERT_EQ(env.dims().max_agents, 2);
    for (int step = 0; step < 3; ++step) {
      const EnvOutput& o = step == 0 ? env.reset(7) : env.step(Eigen::VectorXf::Zero(2));
      ASSERT_EQ(o.alive[0], 1.0f) << step;
      // Slot 0 is cav_0: its gap feature is minGap / L; every feature of every slot is finite.
      EXPECT_NEAR(o.obs(0, 3), min_gap / L, 1e-6) << step;
      EXPECT_TRUE(o.obs.allFinite()) << step;
      EXPECT_TRUE(o.central_obs.allFinite()) << step;
      EXPECT_TRUE(o.nbr_w.allFinite()) << step;
      EXPECT_TRUE(std::isfinite(o.reward)) << step;
      EXPECT_TRUE(std::isfinite(o.info.min_time_headway_s)) << step;
      EXPECT_GE(o.info.min_time_headway_s, 0.0) << step;
    }
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cavg::env
