// The env's shortcuts around libsumo calls (sumo_env.hpp "Cost of a step") checked against SUMO
// itself: a decorator forwards to the real session and, after every SUMO step, asks SUMO for the
// truth of every vehicle (lane, lane position, x/y, leader, speed). After each env step the
// published records and observations must agree with that truth, and every vehicle holding a
// speed command must have reached it exactly (speed mode 1/9 may only lower it, to the safe speed).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "cavg/env/sumo_env.hpp"
#include "cavg/sim/libsumo_session.hpp"
#include "sumo_test_util.hpp"

namespace cavg {
namespace {

struct Truth {
  std::string lane;
  double lane_pos = 0, x = 0, y = 0, v = 0;
  double leader_dist = -1;  ///< SUMO getLeader distance (valid if leader is not empty)
  std::string leader;       ///< empty = none
  double min_gap_m = 0;  ///< minGap of the vehicle's type
};

class TruthSim final : public sim::TrafficSim {
 public:
  std::map<std::string, Truth> truth;            ///< after the last SUMO step
  std::map<std::string, double> held;            ///< vehicle -> setSpeed value in force
  long steps = 0, held_checks = 0, held_exact = 0, held_lower = 0, set_speed_calls = 0;
  double worst_excess_mps = 0.0;                 ///< max(speed - command) over all checks

  void start(const std::vector<std::string>& a) override {
    present_.clear();
    held.clear();
    truth.clear();
    s_.start(a);
  }
  void close() override { s_.close(); }
  bool running() const override { return s_.running(); }
  void step() override {
    s_.step();
    ++steps;
    // Departures/arrivals of this step (the env asks too; asking twice is harmless).
    std::vector<std::string> ids;
    s_.departed_ids(ids);
    for (auto& id : ids) {
      present_[id] = true;
      std::string type;
      s_.type_id(id, type);
      truth[id].min_gap_m = s_.type_min_gap_m(type);
    }
    s_.arrived_ids(ids);
    for (auto& id : ids) {
      present_.erase(id);
      held.erase(id);
      truth.erase(id);
    }
    for (const auto& [id, p] : present_) {
      (void)p;
      Truth& t = truth[id];
      s_.lane_id(id, t.lane);
      t.lane_pos = s_.lane_position_m(id);
      s_.position_xy(id, t.x, t.y);
      t.v = s_.speed_mps(id);
      t.leader_dist = s_.leader(id, 2000.0, t.leader);
      auto h = held.find(id);
      if (h != held.end()) {
        ++held_checks;
        if (t.v == h->second) ++held_exact;
        if (t.v < h->second) ++held_lower;
        worst_excess_mps = std::max(worst_excess_mps, t.v - h->second);
      }
    }
  }
  double time_s() const override { return s_.time_s(); }
  const std::string& version() const override { return s_.version(); }
  const std::vector<std::string>& args() const override { return s_.args(); }
  void add_vehicle(const sim::VehicleInsert& v) override { s_.add_vehicle(v); }
  double speed_mps(const std::string& id) override { return s_.speed_mps(id); }
  double lane_position_m(const std::string& id) override { return s_.lane_position_m(id); }
  void lane_id(const std::string& id, std::string& out) override { s_.lane_id(id, out); }
  void position_xy(const std::string& id, double& x, double& y) override {
    s_.position_xy(id, x, y);
  }
  double leader(const std::string& id, double r, std::string& l) override {
    return s_.leader(id, r, l);
  }
  void type_id(const std::string& id, std::string& out) override { s_.type_id(id, out); }
  double type_min_gap_m(const std::string& t) override { return s_.type_min_gap_m(t); }
  void slow_down(const std::string& id, double v, double d) override { s_.slow_down(id, v, d); }
  void set_speed(const std::string& id, double v) override {
    ++set_speed_calls;
    s_.set_speed(id, v);
    if (v >= 0.0) {
      held[id] = v;
    } else {
      held.erase(id);
    }
  }
  void set_speed_mode(const std::string& id, int m) override { s_.set_speed_mode(id, m); }
  void set_lane_change_mode(const std::string& id, int m) override {
    s_.set_lane_change_mode(id, m);
  }
  void set_route_id(const std::string& id, const std::string& r) override {
    s_.set_route_id(id, r);
  }
  int colliding_number() override { return s_.colliding_number(); }
  void departed_ids(std::vector<std::string>& out) override { s_.departed_ids(out); }
  void arrived_ids(std::vector<std::string>& out) override { s_.arrived_ids(out); }
  int arrived_number() override { return s_.arrived_number(); }
  int pending_number() override { return s_.pending_number(); }

 private:
  sim::LibsumoSession s_;
  std::map<std::string, bool> present_;
};

std::string edge_of(const std::string& lane) { return lane.substr(0, lane.rfind('_')); }

/// `min_exact`: the least share of held-speed checks where the command is met exactly (the rest
/// must be below it: the safe speed of speed mode 1/9; a slowDown-style command would overshoot
/// decelerations and fall short of accelerations).
void run_against_truth(Config cfg, int steps, double min_exact, long min_held_per_step = 10) {
  cfg.env.horizon = steps;
  TruthSim sim;
  env::SumoMultiAgentEnv e(cfg, testing::scratch_dir(), sim);
  e.reset(21);
  const double L = e.network_length_m();
  const env::EnvDims& d = e.dims();
  Eigen::VectorXf act(d.max_agents);
  long gap_checks = 0;
  for (int k = 0; k < steps; ++k) {
    for (int s = 0; s < d.max_agents; ++s)
      act[s] = static_cast<float>((k / 40 + s) % 3 == 0 ? 0.0 : 0.8 * std::sin(0.07 * k + s));
    const env::EnvOutput& o = e.step(act);
    // Records: edge, lane, x/y, speed of every vehicle as SUMO reports them.
    ASSERT_EQ(static_cast<size_t>(e.vehicle_count()), sim.truth.size()) << "step " << k;
    std::map<std::string, int> slot_of;
    for (int i = 0; i < e.vehicle_count(); ++i) {
      const env::VehicleRecord& r = e.vehicles()[i];
      const Truth& t = sim.truth.at(r.id);
      ASSERT_EQ(r.edge, edge_of(t.lane)) << r.id << " step " << k;
      ASSERT_EQ(r.lane, std::atoi(t.lane.c_str() + t.lane.rfind('_') + 1)) << r.id;
      ASSERT_EQ(r.x_m, t.x) << r.id << " step " << k;
      ASSERT_EQ(r.y_m, t.y) << r.id << " step " << k;
      ASSERT_EQ(r.speed_mps, t.v) << r.id << " step " << k;
    }
    // Leader gap of every agent: obs[3] = gap / L with gap = getLeader distance + the ego's
    // minGap; no leader: L.
    for (int i = 0; i < e.vehicle_count(); ++i) {
      const env::VehicleRecord& r = e.vehicles()[i];
      if (!r.cav) continue;
      // Find the agent row of this CAV by its position feature and speed.
      for (int s = 0; s < d.max_agents; ++s) {
        if (o.alive[s] < 0.5f) continue;
        if (std::abs(o.obs(s, 0) * L - r.position_m) > 1e-3 ||
            std::abs(o.obs(s, 1) * e.speed_limit_mps() - r.speed_mps) > 1e-4)
          continue;
        const Truth& t = sim.truth.at(r.id);
        const double gap = t.leader.empty() ? L : t.leader_dist + t.min_gap_m;
        EXPECT_NEAR(o.obs(s, 3) * L, gap, 2e-4 * std::max(1.0, L / 100)) << r.id << " step " << k;
        ++gap_checks;
        break;
      }
    }
    if (o.done) break;
  }
  EXPECT_GT(gap_checks, steps);
  // Commanded next speeds are reached exactly unless the safe speed lowers them.
  std::printf("%ld held-speed checks: %ld exact, %ld lower (safe speed), worst excess %.3g m/s; "
              "%ld setSpeed calls in %ld SUMO steps\n",
              sim.held_checks, sim.held_exact, sim.held_lower, sim.worst_excess_mps,
              sim.set_speed_calls, sim.steps);
  EXPECT_GT(sim.held_checks, min_held_per_step * steps);
  EXPECT_LE(sim.worst_excess_mps, 0.0);
  EXPECT_EQ(sim.held_exact + sim.held_lower, sim.held_checks);
  EXPECT_GE(static_cast<double>(sim.held_exact), min_exact * sim.held_checks);
}

TEST(Shortcuts, RingMatchesSumo) {
  Config c = testing::ring_config(230, 17, 0.2);
  c.env.warmup_steps = 300;
  run_against_truth(c, 1500, 0.8);
}

TEST(Shortcuts, FigureEightMatchesSumo) {
  // Speed mode 1 (no right-of-way bit): the calibrated humans' 25 yields at the crossing, which
  // lowers more commands below their value (FigureEightCalibratedMatchesSumo).
  Config c = testing::eight_config();
  c.human.speed_mode = 1;
  c.env.action_mode = ActionMode::kAccel;
  run_against_truth(c, 1500, 0.45);
}

TEST(Shortcuts, FigureEightCalibratedMatchesSumo) {
  Config c = testing::eight_config();
  ASSERT_EQ(c.human.speed_mode, 25);
  run_against_truth(c, 1500, 0.2);
}

TEST(Shortcuts, MergeMatchesSumo) {
  // Flow-IDM humans: every vehicle outside the junction gets speed commands.
  Config c = testing::merge_config(2000, 0.25);
  c.human.controller = HumanController::kIdm;
  c.env.warmup_steps = 600;
  run_against_truth(c, 600, 0.4);
}

TEST(Shortcuts, MergeWithSumoDrivenHumansMatchesSumo) {
  // The calibrated merge: only the CAVs get speed commands, SUMO drives the humans.
  Config c = testing::merge_config(2000, 0.25);
  ASSERT_EQ(c.human.controller, HumanController::kSumo);
  c.env.warmup_steps = 600;
  run_against_truth(c, 600, 0.4, 3);
}

}  // namespace
}  // namespace cavg
