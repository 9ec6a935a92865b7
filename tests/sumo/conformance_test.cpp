// Env conformance over every registered scenario on real SUMO (as OpenSpiel's api_test runs every
// registered game): shapes, finite values, mask, horizon, determinism per seed, no allocation by
// the project's code in step(), and agents entering and leaving by the slot contract.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>

#include "cavg/common/error.hpp"
#include "cavg/env/reward.hpp"
#include "cavg/env/sumo_env.hpp"
#include "cavg/scenario/registry.hpp"
#include "cavg/sim/libsumo_session.hpp"
#include "sumo_test_util.hpp"

// The replacements pair malloc/free on purpose.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

// --- allocation counter: global operator new replaced in this test binary ---------------------
namespace {
std::atomic<long> g_allocs{0};
thread_local bool g_counting = false;
}  // namespace
void* operator new(std::size_t n) {
  if (g_counting) g_allocs.fetch_add(1);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace cavg {
namespace {

/// Forwards to a LibsumoSession and suspends allocation counting inside every SUMO call, so the
/// count covers exactly the project's own code (libsumo allocates internally, e.g. the strings
/// and vectors it returns, which the test does not claim to control).
class UncountedSim final : public sim::TrafficSim {
 public:
  struct Pause {
    bool prev;
    Pause() : prev(g_counting) { g_counting = false; }
    ~Pause() { g_counting = prev; }
  };
#define FWD(ret, name, params, args) \
  ret name params override {         \
    Pause p;                         \
    return s_.name args;             \
  }
  FWD(void, start, (const std::vector<std::string>& a), (a))
  FWD(void, close, (), ())
  bool running() const override { return s_.running(); }
  FWD(void, step, (), ())
  double time_s() const override { Pause p; return s_.time_s(); }
  const std::string& version() const override { return s_.version(); }
  const std::vector<std::string>& args() const override { return s_.args(); }
  FWD(void, add_vehicle, (const sim::VehicleInsert& v), (v))
  FWD(double, speed_mps, (const std::string& id), (id))
  FWD(double, lane_position_m, (const std::string& id), (id))
  FWD(void, lane_id, (const std::string& id, std::string& out), (id, out))
  FWD(void, position_xy, (const std::string& id, double& x, double& y), (id, x, y))
  FWD(double, leader, (const std::string& id, double r, std::string& l), (id, r, l))
  FWD(void, type_id, (const std::string& id, std::string& out), (id, out))
  FWD(double, type_min_gap_m, (const std::string& t), (t))
  FWD(void, slow_down, (const std::string& id, double v, double d), (id, v, d))
  FWD(void, set_speed, (const std::string& id, double v), (id, v))
  FWD(void, set_speed_mode, (const std::string& id, int m), (id, m))
  FWD(void, set_lane_change_mode, (const std::string& id, int m), (id, m))
  FWD(void, set_route_id, (const std::string& id, const std::string& r), (id, r))
  FWD(int, colliding_number, (), ())
  FWD(void, departed_ids, (std::vector<std::string>& out), (out))
  FWD(void, arrived_ids, (std::vector<std::string>& out), (out))
  FWD(int, arrived_number, (), ())
  FWD(int, pending_number, (), ())
  FWD(int, starting_teleport_number, (), ())
  FWD(void, starting_teleport_ids, (std::vector<std::string>& out), (out))
  FWD(void, ending_teleport_ids, (std::vector<std::string>& out), (out))
  FWD(double, distance_m, (const std::string& id), (id))
  FWD(void, route_edges, (const std::string& id, std::vector<std::string>& out), (id, out))
#undef FWD
 private:
  sim::LibsumoSession s_;
};

// Every registered scenario, by name (the built-ins and tests/sumo/test_scenario.cpp's).
std::vector<std::string> scenario_names() {
  std::vector<std::string> names;
  for (const scenario::ScenarioEntry* e : scenario::registered_scenarios())
    names.push_back(e->config.name);
  return names;
}

Config example_of(const std::string& name, const std::string& dir) {
  Config cfg;
  cfg.scenario.name = name;
  return scenario::scenario_entry(cfg).example(dir);
}

void check_output(const env::SumoMultiAgentEnv& e, const env::EnvOutput& o) {
  const env::EnvDims& d = e.dims();
  ASSERT_EQ(o.obs.rows(), d.max_agents);
  ASSERT_EQ(o.obs.cols(), d.obs_dim);
  ASSERT_EQ(o.central_obs.cols(), d.central_obs_dim());
  ASSERT_EQ(o.nbr_idx.cols(), d.neighbor_slots());
  ASSERT_EQ(o.nbr_w.cols(), d.neighbor_slots());
  EXPECT_TRUE(o.obs.allFinite());
  EXPECT_TRUE(o.nbr_w.allFinite());
  EXPECT_TRUE(std::isfinite(o.reward));
  for (int s = 0; s < d.max_agents; ++s) {
    const bool alive = o.alive[s] > 0.5f;
    EXPECT_EQ(o.central_obs(0, d.max_agents * d.obs_dim + s), o.alive[s]);
    EXPECT_EQ(o.nbr_idx(s, 0), alive ? s : -1);
    if (!alive) {
      EXPECT_EQ(o.obs.row(s).cwiseAbs().sum(), 0.0f);
    }
    for (int k = 1; k < d.neighbor_slots(); ++k) {
      const int j = o.nbr_idx(s, k);
      if (j >= 0) {
        EXPECT_GT(o.alive[j], 0.5f);
      }
    }
  }
  EXPECT_EQ(o.info.vehicles, e.vehicle_count());
  ASSERT_EQ(o.terminated.size(), d.max_agents);
  ASSERT_EQ(o.agent_uid.size(), d.max_agents);
  for (int s = 0; s < d.max_agents; ++s) {
    const bool alive = o.alive[s] > 0.5f;
    EXPECT_EQ(o.agent_uid[s] >= 0, alive) << "slot " << s;
    if (o.terminated[s] > 0.5f) {
      EXPECT_FALSE(alive) << "a terminated slot is dead in its terminal step";
    }
  }
}

class Conformance : public ::testing::TestWithParam<std::string> {};

TEST_P(Conformance, ShapesMaskHorizonDeterminismNoAlloc) {
  const std::string dir = testing::scratch_dir();
  Config cfg = example_of(GetParam(), dir);
  cfg.env.horizon = 60;
  UncountedSim sim;
  env::SumoMultiAgentEnv e(cfg, dir, sim);
  std::vector<float> run_a, run_b, run_c;
  std::vector<int> steps_alive;
  for (int ep = 0; ep < 3; ++ep) {
    const std::uint64_t seed = ep == 2 ? 99 : 5;
    const env::EnvOutput& o0 = e.reset(seed);
    check_output(e, o0);
    EXPECT_GT(o0.alive.sum(), 0.0f);
    std::vector<float>& rec = ep == 0 ? run_a : (ep == 1 ? run_b : run_c);
    Eigen::VectorXf act = Eigen::VectorXf::Constant(e.dims().max_agents, 0.3f);
    g_allocs = 0;
    int n = 0;
    while (true) {
      g_counting = ep > 0;  // after the first episode step() must not allocate
      const env::EnvOutput& o = e.step(act);
      g_counting = false;
      ++n;
      check_output(e, o);
      for (int i = 0; i < e.vehicle_count(); ++i)
        rec.push_back(static_cast<float>(e.vehicles()[i].position_m));
      rec.push_back(o.reward);
      if (o.done) break;
      ASSERT_LT(n, 1000);
    }
    EXPECT_EQ(n, cfg.env.horizon);
    if (ep > 0) {
      EXPECT_EQ(g_allocs.load(), 0) << "allocations in step() of episode " << ep;
    }
    EXPECT_THROW(e.step(act), RuntimeError);
  }
  EXPECT_EQ(run_a, run_b) << "same seed must give the same trajectory";
  EXPECT_NE(run_a, run_c) << "different seeds must differ";
}

// Agents entering and leaving (open networks): with few slots, every slot is used and reused.
// The slot contract: a leaving CAV's terminal output shows its slot dead with terminated set, a
// new occupant appears at the earliest one output later with a new uid (uids count up from 0 in
// the order the CAVs came under control), and closed networks never vacate a slot.
TEST_P(Conformance, AgentsEnterAndLeaveByTheSlotContract) {
  const std::string dir = testing::scratch_dir();
  Config cfg = example_of(GetParam(), dir);
  const bool open = find_scenario_config(cfg.scenario.name)->open;
  if (open) cfg.traffic.max_agents = 3;
  cfg.env.horizon = open ? 900 : 60;
  env::SumoMultiAgentEnv e(cfg, dir);
  const int a = e.dims().max_agents;
  const env::EnvOutput& o0 = e.reset(7);
  std::vector<float> alive(o0.alive.data(), o0.alive.data() + a);
  std::vector<int> uid(o0.agent_uid.data(), o0.agent_uid.data() + a);
  int max_uid = *std::max_element(uid.begin(), uid.end());
  std::vector<int> occupants(a, 0);
  for (int s = 0; s < a; ++s) occupants[s] = alive[s] > 0.5f;
  int terminated = 0, reused = 0;
  const Eigen::VectorXf act = Eigen::VectorXf::Zero(a);
  for (;;) {
    const env::EnvOutput& o = e.step(act);
    for (int s = 0; s < a; ++s) {
      const bool was = alive[s] > 0.5f, is = o.alive[s] > 0.5f;
      EXPECT_EQ(o.terminated[s] > 0.5f, was && !is) << "slot " << s << " step " << o.step;
      if (was && is) {
        EXPECT_EQ(o.agent_uid[s], uid[s]) << "an agent keeps its uid";
      }
      if (!was && is) {
        EXPECT_EQ(o.agent_uid[s], max_uid + 1) << "uids count up in order of control";
        max_uid = std::max(max_uid, o.agent_uid[s]);
        reused += occupants[s]++ > 0;
      }
      terminated += o.terminated[s] > 0.5f;
      alive[s] = o.alive[s];
      uid[s] = o.agent_uid[s];
    }
    if (o.done) break;
  }
  if (open) {
    EXPECT_GT(terminated, 0) << "no CAV left the network";
    EXPECT_GT(reused, 0) << "no vacated slot took a new CAV";
  } else {
    EXPECT_EQ(terminated, 0) << "no CAV leaves a closed network";
  }
}

INSTANTIATE_TEST_SUITE_P(Scenarios, Conformance, ::testing::ValuesIn(scenario_names()),
                         [](const auto& info) { return info.param; });

// merge-v2 for 3000 steps (300 s) of control: about 43 CAVs pass through its 24 slots, at most
// 13 at a time; with the slots reused every CAV in the network is under control at every step.
TEST(Conformance, MergeOf3000StepsKeepsEveryCavUnderControl) {
  const Config cfg = load_config(std::string(CAVG_SOURCE_DIR) + "/experiments/merge-v2.yaml",
                                 {"env.horizon=3000"});
  env::SumoMultiAgentEnv e(cfg, testing::scratch_dir());
  const env::EnvOutput* o = &e.reset(1);
  const Eigen::VectorXf act = Eigen::VectorXf::Zero(e.dims().max_agents);
  int controlled = 0, steps = 0;
  while (!o->done) {
    o = &e.step(act);
    ++steps;
    ASSERT_EQ(static_cast<int>(o->alive.sum()), o->info.cavs) << "step " << o->step;
    controlled = std::max(controlled, o->agent_uid.maxCoeff() + 1);
  }
  EXPECT_EQ(steps, 3000);
  EXPECT_GT(controlled, e.dims().max_agents) << "the slots were reused";
}

TEST(Conformance, RingSlotsAndObservationsMatchLayout) {
  Config cfg = testing::ring_config(230, 17, 0.0);
  cfg.env.cav_relative_features = true;
  env::SumoMultiAgentEnv e(cfg, testing::scratch_dir());
  const env::EnvOutput& o = e.reset(1);
  EXPECT_EQ(e.dims().obs_dim, 10);
  EXPECT_EQ(o.alive.sum(), 17.0f);
  EXPECT_NEAR(e.network_length_m(), 230.4, 1e-6);
  // At rest, uniform spacing: every leader gap is L/22 - 5 (minGap 0 on the ring).
  for (int s = 0; s < 17; ++s) {
    EXPECT_NEAR(o.obs(s, 1), 0.0f, 1e-6);
    EXPECT_NEAR(o.obs(s, 3) * 230.4, 230.0 / 22 - 5, 0.12);  // +0.1 m when the gap spans a junction lane
    EXPECT_NEAR(o.obs(s, 5) * 230.4, 230.0 / 22 - 5, 0.12);  // +0.1 m when the gap spans a junction lane
  }
  // H (|lo| + hi) + 1 with lo = -2 v_T - 4, hi = 2 (30 - v_T), H = 100.
  const double vt = 30.0 / 3.6;
  EXPECT_NEAR(e.collision_penalty(), -(100 * ((2 * vt + 4) + 2 * (30 - vt)) + 1), 1e-6);
}

// env.reward_waiting_at_zero: the merge reward's v_bar is speed_with_waiting_mps, which differs
// from the paper's v_bar exactly while vehicles wait to enter (after 300 s of 2000 veh/h they do).
TEST(Conformance, MergeRewardCountsTheWaitingVehiclesWhenAsked) {
  Config cfg = testing::merge_config(2000, 0.25);
  cfg.env.warmup_steps = 3000;
  cfg.env.horizon = 30;
  cfg.env.reward_waiting_at_zero = true;
  env::SumoMultiAgentEnv e(cfg, testing::scratch_dir());
  const env::RewardParams p = env::RewardParams::from(cfg);
  ASSERT_TRUE(p.waiting_at_zero);
  e.reset(3);
  const Eigen::VectorXf act = Eigen::VectorXf::Zero(e.dims().max_agents);
  int waited = 0;
  while (true) {
    const env::EnvOutput& o = e.step(act);
    const env::StepInfo& i = o.info;
    const bool headway = i.mean_time_headway_s > 0;
    const double with_waiting = env::speed_with_waiting_mps(i);
    EXPECT_NEAR(o.reward, env::merge_reward(p, with_waiting, i.mean_time_headway_s, headway),
                1e-4);
    if (i.waiting > 0) {
      ++waited;
      EXPECT_NEAR(with_waiting, i.mean_speed_mps * i.vehicles / (i.vehicles + i.waiting), 1e-12);
      EXPECT_LT(o.reward, env::merge_reward(p, i.mean_speed_mps, i.mean_time_headway_s, headway));
    }
    if (o.done) break;
  }
  EXPECT_GT(waited, 0) << "no vehicle waited to enter: the check above did not run";
}

}  // namespace
}  // namespace cavg
