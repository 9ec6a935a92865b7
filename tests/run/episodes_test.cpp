#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/json.hpp"
#include "cavg/run/episodes.hpp"

namespace {

// Two vehicles (one CAV) on a line; speeds follow the step index; reward = -step; the CAV's
// acceleration is the action when control is on, 0.5 otherwise.
class LineEnv : public cavg::env::MultiAgentEnv {
 public:
  explicit LineEnv(int horizon) {
    dims_.max_agents = 1;
    dims_.obs_dim = 2;
    dims_.max_neighbors = 0;
    dims_.horizon = horizon;
    out_.obs.setZero(1, 2);
    out_.alive.setOnes(1);
    out_.nbr_idx.setConstant(1, 1, 0);
    out_.nbr_w.setOnes(1, 1);
    vehicles_.resize(2);
    vehicles_[0].id = "human_0";
    vehicles_[1].id = "cav_0";
    vehicles_[1].cav = true;
  }
  const cavg::env::EnvDims& dims() const override { return dims_; }
  const cavg::env::EnvOutput& reset(std::uint64_t seed) override {
    seed_ = seed;
    out_.step = 0;
    out_.done = false;
    ++resets;
    return out_;
  }
  const cavg::env::EnvOutput& step(const Eigen::Ref<const Eigen::VectorXf>& a) override {
    ++out_.step;
    out_.reward = -static_cast<float>(out_.step);
    out_.info.mean_speed_mps = out_.step;  // speeds 1, 2, ..., horizon
    out_.info.cav_accel_abs_mps2 = control_ ? std::abs(a[0]) : 0.5;
    out_.info.arrived = 1;
    out_.info.waiting = 2 * out_.step;  // 2, 4, ..., 2 horizon vehicles waiting to enter
    out_.info.vehicles = 2;
    out_.info.min_time_headway_s = 2.0 + out_.step;
    out_.done = out_.step >= dims_.horizon;
    for (auto& v : vehicles_) {
      v.speed_mps = out_.step;
      v.position_m = 10.0 * out_.step + (v.cav ? 5 : 0);
      v.edge = "e";
    }
    controlled_steps += control_;
    return out_;
  }
  const cavg::env::EnvOutput& output() const override { return out_; }
  const std::vector<cavg::env::VehicleRecord>& vehicles() const override { return vehicles_; }
  int vehicle_count() const override { return 2; }
  void set_cav_control(bool on) override { control_ = on; }

  int resets = 0, controlled_steps = 0;
  std::uint64_t seed_ = 0;

 private:
  cavg::env::EnvDims dims_;
  cavg::env::EnvOutput out_;
  std::vector<cavg::env::VehicleRecord> vehicles_;
  bool control_ = true;
};

std::string tmpdir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("cavg_test_run_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

}  // namespace

TEST(Episodes, MetricsAreTimeMeansOverTheHorizon) {
  LineEnv env(4);
  cavg::run::EpisodePlan plan;
  plan.episodes = 2;
  plan.seeds = {11, 12};
  plan.step_s = 0.1;
  const auto eps = cavg::run::run_episodes(
      env, plan, [](const cavg::env::EnvOutput&, Eigen::VectorXf& a) { a[0] = -0.25f; }, nullptr);
  ASSERT_EQ(eps.size(), 2u);
  EXPECT_EQ(env.resets, 2);
  EXPECT_EQ(eps[1].seed, 12u);
  EXPECT_EQ(eps[0].steps, 4);
  EXPECT_DOUBLE_EQ(eps[0].velocity_mean_mps, 2.5);       // (1+2+3+4)/4
  EXPECT_DOUBLE_EQ(eps[0].accel_abs_mean_mps2, 0.25);    // |action|
  EXPECT_DOUBLE_EQ(eps[0].return_sum, -10.0);            // -(1+2+3+4)
  EXPECT_DOUBLE_EQ(eps[0].outflow_vph, 4 / 0.4 * 3600);  // one vehicle per step
  EXPECT_DOUBLE_EQ(eps[0].min_time_headway_s, 3.0);
  EXPECT_DOUBLE_EQ(eps[0].waiting_mean, 5.0);            // (2+4+6+8)/4
  // Speed k of 2 vehicles with 2k waiting at 0 m/s: k * 2 / (2 + 2k), averaged over k = 1..4.
  EXPECT_DOUBLE_EQ(eps[0].velocity_with_waiting_mps, (1.0 / 2 + 2.0 / 3 + 3.0 / 4 + 4.0 / 5) / 4);
  const auto s = cavg::run::summarize(eps);
  EXPECT_DOUBLE_EQ(s.waiting_mean, 5.0);
  EXPECT_DOUBLE_EQ(s.velocity_with_waiting_mps, eps[0].velocity_with_waiting_mps);
  EXPECT_DOUBLE_EQ(s.return_mean, -10.0);
  EXPECT_DOUBLE_EQ(s.return_std, 0.0);
}

TEST(Episodes, SummaryStdIsAcrossEpisodes) {
  std::vector<cavg::run::EpisodeMetrics> eps(3);
  eps[0].return_sum = 1;
  eps[1].return_sum = 2;
  eps[2].return_sum = 6;
  eps[0].collisions = 1;
  const auto s = cavg::run::summarize(eps);
  EXPECT_DOUBLE_EQ(s.return_mean, 3.0);
  EXPECT_NEAR(s.return_std, std::sqrt((4.0 + 1.0 + 9.0) / 3.0), 1e-12);
  EXPECT_EQ(s.collisions, 1);
}

TEST(Episodes, AutomationSwitchesOnPartWay) {
  LineEnv env(10);
  cavg::run::EpisodePlan plan;
  plan.seeds = {1};
  plan.step_s = 0.1;
  plan.automation_on_s = 0.6;  // steps 0..5 human, 6..9 controlled
  int policy_calls = 0;
  cavg::run::run_episodes(
      env, plan,
      [&](const cavg::env::EnvOutput&, Eigen::VectorXf& a) {
        ++policy_calls;
        a[0] = 1;
      },
      nullptr);
  EXPECT_EQ(policy_calls, 4);
  EXPECT_EQ(env.controlled_steps, 4);
  plan.cav_control = false;  // IDM baseline: never controlled
  policy_calls = 0;
  env.controlled_steps = 0;
  cavg::run::run_episodes(
      env, plan, [&](const cavg::env::EnvOutput&, Eigen::VectorXf&) { ++policy_calls; }, nullptr);
  EXPECT_EQ(policy_calls, 0);
  EXPECT_EQ(env.controlled_steps, 0);
}

TEST(Spacetime, ExactHeaderRowsAndThinning) {
  const std::string dir = tmpdir("st");
  const std::string path = dir + "/spacetime.csv";
  LineEnv env(6);
  cavg::run::EpisodePlan plan;
  plan.seeds = {1};
  {
    cavg::run::SpacetimeWriter st(path, 2);
    cavg::run::run_episodes(
        env, plan, [](const cavg::env::EnvOutput&, Eigen::VectorXf& a) { a[0] = 0; }, &st);
    EXPECT_FALSE(std::filesystem::exists(path)) << "visible before commit";
    st.commit();
  }
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "episode,time_s,vehicle_id,kind,edge,lane,position_m,x_m,y_m,speed_mps,accel_mps2");
  std::vector<std::string> rows;
  while (std::getline(in, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), 6u);  // steps 2, 4, 6 x 2 vehicles
  EXPECT_EQ(rows[0], "0,0.20,human_0,human,e,0,20.000,0.000,0.000,2.0000,0.0000");
  EXPECT_EQ(rows[1].substr(0, 19), "0,0.20,cav_0,cav,e,");
}

TEST(Spacetime, AbandonedWriterLeavesNoFile) {
  const std::string dir = tmpdir("st2");
  { cavg::run::SpacetimeWriter st(dir + "/spacetime.csv", 1); }
  EXPECT_FALSE(std::filesystem::exists(dir + "/spacetime.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/spacetime.csv.partial"));
}

TEST(SummaryJson, HoldsTheInterfaceKeysAndEquilibrium) {
  cavg::Config cfg = cavg::parse_config("scenario: {name: ring}", "t");
  std::vector<cavg::run::EpisodeMetrics> eps(2);
  eps[0].velocity_mean_mps = 3;
  eps[1].velocity_mean_mps = 4;
  const auto text =
      cavg::run::summary_json(cavg::run::summarize(eps), cfg, "idm", "SUMO 1.15.0");
  std::map<std::string, double> num;
  std::map<std::string, std::string> str;
  cavg::read_json_scalars(text, "summary.json", num, str);
  for (const char* k : {"seed", "episodes", "velocity_mean_mps", "velocity_std_mps",
                        "accel_abs_mean_mps2", "return_mean", "return_std", "collisions",
                        "outflow_vph", "waiting_to_enter_mean", "velocity_with_waiting_mps"})
    EXPECT_TRUE(num.count(k)) << k;
  for (const char* k : {"scenario", "method", "sumo_version", "config_hash"})
    EXPECT_TRUE(str.count(k)) << k;
  EXPECT_DOUBLE_EQ(num["velocity_mean_mps"], 3.5);
  EXPECT_DOUBLE_EQ(num["velocity_std_mps"], 0.5);
  EXPECT_EQ(str["scenario"], "ring");
  EXPECT_EQ(str["config_hash"], cavg::config_hash(cfg));
  // scenarios.md section 2: uniform-flow equilibrium 3.45 m/s at L = 230 m.
  EXPECT_NEAR(num["equilibrium_speed_mps"], 3.45, 0.005);
}

TEST(Json, MalformedTextNamesTheSource) {
  std::map<std::string, double> num;
  std::map<std::string, std::string> str;
  try {
    cavg::read_json_scalars("{\"a\": 1,", "x/summary.json", num, str);
    FAIL();
  } catch (const cavg::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("x/summary.json"), std::string::npos);
  }
}
