// Pure unit tests of the env layer (no SUMO): IDM, speed-field graph, rewards, collision penalty,
// id index.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "cavg/env/graph.hpp"
#include "cavg/env/reward.hpp"
#include "env/id_index.hpp"
#include "cavg/sim/idm.hpp"

namespace cavg::env {
namespace {

TEST(Idm, MatchesFormulaOnSampledStates) {
  const sim::IdmParams p = sim::IdmParams::from(HumanConfig{});
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> v(0.0, 30.0), gap(0.5, 80.0);
  for (int k = 0; k < 200; ++k) {
    const double vi = v(rng), vl = v(rng), s = gap(rng);
    // scenarios.md: a = a_max [1 - (v/v0)^4 - (s*/s)^2], s* = 2 + max(0, v*1 + v(v-vl)/(2 sqrt(1.5)))
    const double s_star = 2.0 + std::max(0.0, vi + vi * (vi - vl) / (2.0 * std::sqrt(1.5)));
    const double expect = 1.0 * (1.0 - std::pow(vi / 30.0, 4) - (s_star / s) * (s_star / s));
    EXPECT_NEAR(sim::idm_accel(p, vi, vl, s, true), expect, 1e-12);
  }
  // Hand value: v = 10, v_lead = 8, s = 20: s* = 2 + 10 + 20/(2 sqrt 1.5) = 20.16497...
  const double s_star = 12.0 + 20.0 / (2.0 * std::sqrt(1.5));
  EXPECT_NEAR(sim::idm_accel(p, 10, 8, 20, true),
              1.0 - std::pow(1.0 / 3.0, 4) - std::pow(s_star / 20.0, 2), 1e-12);
  // No leader: free road only.
  EXPECT_NEAR(sim::idm_accel(p, 15, 0, 1.0, false), 1.0 - std::pow(0.5, 4), 1e-12);
  // Gap clamped at 1e-3.
  EXPECT_NEAR(sim::idm_accel(p, 0, 0, -1.0, true), 1.0 - std::pow(2.0 / 1e-3, 2), 1e-6);
  EXPECT_DOUBLE_EQ(sim::next_speed(0.05, -1.0, 0.1), 0.0);
  EXPECT_DOUBLE_EQ(sim::next_speed(5.0, 1.0, 0.1), 5.1);
  sim::IdmParams q = p;
  q.noise_scaling = NoiseScaling::kSqrtDt;
  EXPECT_NEAR(sim::idm_noise_std(q, 0.1), 0.2 * std::sqrt(0.1), 1e-12);
  EXPECT_NEAR(sim::idm_noise_std(p, 0.1), 0.2, 1e-12);
}

TEST(Idm, StreamSeedsDifferPerStreamAndSeed) {
  using S = sim::EpisodeStream;
  EXPECT_NE(sim::stream_seed(1, S::kSumo), sim::stream_seed(1, S::kNoise));
  EXPECT_NE(sim::stream_seed(1, S::kSumo), sim::stream_seed(2, S::kSumo));
  EXPECT_EQ(sim::stream_seed(5, S::kNoise), sim::stream_seed(5, S::kNoise));
}

// Three CAVs on a line: slot 0 at x=0 v=5, slot 1 at x=3 v=7, slot 2 at x=10 v=5.
struct ThreeCavs {
  Eigen::VectorXf alive = Eigen::VectorXf::Ones(3);
  Eigen::VectorXd x = (Eigen::VectorXd(3) << 0, 3, 10).finished();
  Eigen::VectorXd y = Eigen::VectorXd::Zero(3);
  Eigen::VectorXd v = (Eigen::VectorXd(3) << 5, 7, 5).finished();
};

GraphParams params(AdjacencyMode mode) {
  GraphParams p;
  p.scan_scale_m = 40;
  p.max_neighbors = 6;
  p.mode = mode;
  p.length_scale_m = 4;
  p.amplitude = 1;
  p.target_speed_mps = 10;
  return p;
}

TEST(Graph, HandComputedWeightsInEachMode) {
  ThreeCavs t;
  const double k01 = std::exp(-9.0 / 32.0), k02 = std::exp(-100.0 / 32.0),
               k12 = std::exp(-49.0 / 32.0);
  const double s01 = 1.2, s02 = 1.0, s12 = 1.2;
  RowMatXi idx(3, 7);
  RowMatXf w(3, 7);
  GraphBuilder g(3);
  // both
  g.build(params(AdjacencyMode::kBoth), t.alive, t.x, t.y, t.v, idx, w);
  EXPECT_EQ(idx(0, 0), 0);
  EXPECT_FLOAT_EQ(w(0, 0), 1.0f);
  EXPECT_EQ(idx(0, 1), 1);
  EXPECT_NEAR(w(0, 1), k01 * s01, 1e-6);
  EXPECT_EQ(idx(0, 2), 2);
  EXPECT_NEAR(w(0, 2), k02 * s02, 1e-6);
  EXPECT_EQ(idx(0, 3), -1);
  EXPECT_FLOAT_EQ(w(0, 3), 0.0f);
  EXPECT_EQ(idx(2, 1), 1);  // k12*s12 > k02
  EXPECT_NEAR(w(2, 1), k12 * s12, 1e-6);
  EXPECT_NEAR(w(2, 2), k02 * s02, 1e-6);
  // position
  g.build(params(AdjacencyMode::kPosition), t.alive, t.x, t.y, t.v, idx, w);
  EXPECT_NEAR(w(1, 1), k01, 1e-6);
  EXPECT_EQ(idx(1, 1), 0);
  EXPECT_NEAR(w(1, 2), k12, 1e-6);
  // velocity: S only; slot 0 ranks slot 1 (1.2) before slot 2 (1.0)
  g.build(params(AdjacencyMode::kVelocity), t.alive, t.x, t.y, t.v, idx, w);
  EXPECT_EQ(idx(0, 1), 1);
  EXPECT_NEAR(w(0, 1), s01, 1e-6);
  EXPECT_EQ(idx(0, 2), 2);
  EXPECT_NEAR(w(0, 2), s02, 1e-6);
  EXPECT_NEAR(adjacency_weight(params(AdjacencyMode::kBoth), 3.0, 5.0, 7.0), k01 * s01, 1e-12);
}

TEST(Graph, ScanScaleAndMaxNeighborsHonoured) {
  ThreeCavs t;
  RowMatXi idx(3, 2);
  RowMatXf w(3, 2);
  GraphParams p = params(AdjacencyMode::kBoth);
  p.scan_scale_m = 8.0;  // 0-1: 3 m in, 0-2: 10 m out, 1-2: 7 m in
  p.max_neighbors = 1;
  GraphBuilder g(3);
  g.build(p, t.alive, t.x, t.y, t.v, idx, w);
  EXPECT_EQ(idx(0, 1), 1);
  EXPECT_EQ(idx(2, 1), 1);
  EXPECT_EQ(idx(1, 1), 0);  // nearest of its two in-range neighbours (larger kernel)
  p.scan_scale_m = 2.0;
  g.build(p, t.alive, t.x, t.y, t.v, idx, w);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(idx(i, 0), i);
    EXPECT_EQ(idx(i, 1), -1);
    EXPECT_FLOAT_EQ(w(i, 1), 0.0f);
  }
  // A dead slot is neither a node nor a neighbour.
  t.alive[1] = 0;
  p.scan_scale_m = 40;
  g.build(p, t.alive, t.x, t.y, t.v, idx, w);
  EXPECT_EQ(idx(1, 0), -1);
  EXPECT_EQ(idx(0, 1), 2);
}

TEST(Graph, RingWrapAroundNeighbours) {
  // 230 m ring: a CAV at arc position 1 m and one at 228 m are 3 m apart across the start.
  const double L = 230, r = L / (2 * M_PI);
  auto xy = [&](double s, double& x, double& y) {
    x = r * std::cos(-M_PI / 2 + s / r);
    y = r * std::sin(-M_PI / 2 + s / r);
  };
  Eigen::VectorXf alive = Eigen::VectorXf::Ones(3);
  Eigen::VectorXd x(3), y(3), v = Eigen::VectorXd::Constant(3, 3.0);
  xy(1.0, x[0], y[0]);
  xy(228.0, x[1], y[1]);
  xy(115.0, x[2], y[2]);
  RowMatXi idx(3, 3);
  RowMatXf w(3, 3);
  GraphParams p = params(AdjacencyMode::kBoth);
  p.scan_scale_m = 10;
  GraphBuilder g(3);
  g.build(p, alive, x, y, v, idx, w);
  EXPECT_EQ(idx(0, 1), 1);
  EXPECT_EQ(idx(1, 1), 0);
  EXPECT_EQ(idx(2, 1), -1);
  const double chord = 2 * r * std::sin(3.0 / (2 * r));
  EXPECT_NEAR(w(0, 1), std::exp(-chord * chord / 32.0), 1e-5);
}

TEST(Reward, HandComputedClosedAndMerge) {
  RewardParams p;
  p.w_v = 2;
  p.w_a = 4;
  p.target_speed_mps = 30.0 / 3.6;
  p.accel_threshold_mps2 = 0;
  // v_bar = 3, a_bar = 0.5: -2 (8.3333 - 3) - 4 * 0.5 = -12.6667
  EXPECT_NEAR(closed_reward(p, 3.0, 0.5), -2 * (30.0 / 3.6 - 3) - 2.0, 1e-12);
  RewardParams m;
  m.merge = true;
  m.w_v = 1;
  m.w_h = 0.1;
  m.t_min_s = 1;
  m.target_speed_mps = 30.0 / 3.6;
  EXPECT_NEAR(merge_reward(m, 5.0, 0.5, true), -(30.0 / 3.6 - 5) + 0.1 * -0.5, 1e-12);
  EXPECT_NEAR(merge_reward(m, 5.0, 2.0, true), -(30.0 / 3.6 - 5), 1e-12);
  EXPECT_NEAR(merge_reward(m, 5.0, 0.0, false), -(30.0 / 3.6 - 5), 1e-12);
}

TEST(Reward, SpeedWithWaitingCountsTheWaitingAtZero) {
  StepInfo i;
  i.mean_speed_mps = 6.0;
  i.vehicles = 30;
  i.waiting = 10;
  EXPECT_DOUBLE_EQ(speed_with_waiting_mps(i), 6.0 * 30 / 40);  // 4.5
  i.waiting = 0;
  EXPECT_DOUBLE_EQ(speed_with_waiting_mps(i), 6.0);
  i.vehicles = 0;
  i.mean_speed_mps = 0;
  i.waiting = 5;
  EXPECT_DOUBLE_EQ(speed_with_waiting_mps(i), 0.0);
}

TEST(Reward, CollisionPenaltyWorseThanAnyFullEpisode) {
  for (bool merge : {false, true}) {
    RewardParams p;
    p.merge = merge;
    p.w_v = merge ? 1 : 2;
    p.target_speed_mps = 30.0 / 3.6;
    const int H = 3000;
    const double v_cap = 30, a_max = 1.5;
    const double P = default_collision_penalty(p, H, v_cap, a_max);
    double lo, hi;
    per_step_reward_bounds(p, v_cap, a_max, lo, hi);
    // Extreme per-step rewards reached by the formulas at the bounds.
    const double worst = merge ? merge_reward(p, 0, 0, true) : closed_reward(p, 0, a_max);
    const double best = merge ? merge_reward(p, v_cap, 5, true) : closed_reward(p, v_cap, 0);
    EXPECT_NEAR(lo, worst, 1e-9);
    EXPECT_NEAR(hi, best, 1e-9);
    const double worst_full_episode = H * worst;
    for (int k : {1, 10, H / 2, H}) {
      const double best_crash = k * best + P;  // best possible rewards up to a crash at step k
      EXPECT_LT(best_crash, worst_full_episode) << "merge=" << merge << " k=" << k;
    }
  }
}

TEST(IdIndex, InsertFindEraseWithCollisions) {
  std::vector<std::string> ids;
  for (int i = 0; i < 40; ++i) ids.push_back("flow_human." + std::to_string(i));
  IdIndex index(40);
  for (int i = 0; i < 40; ++i) index.insert(ids, i);
  for (int i = 0; i < 40; ++i) EXPECT_EQ(index.find(ids, ids[i]), i);
  EXPECT_EQ(index.find(ids, "nope"), -1);
  for (int i = 0; i < 40; i += 3) index.erase(ids, ids[i]);
  for (int i = 0; i < 40; ++i) EXPECT_EQ(index.find(ids, ids[i]), i % 3 == 0 ? -1 : i);
  index.insert(ids, 0);
  EXPECT_EQ(index.find(ids, ids[0]), 0);
}

}  // namespace
}  // namespace cavg::env
