// LibsumoSession: one live session per process; libsumo errors become SumoError with time and id.
#include <gtest/gtest.h>

#include "cavg/common/error.hpp"
#include "cavg/env/sumo_env.hpp"
#include "cavg/sim/libsumo_session.hpp"
#include "sumo_test_util.hpp"

namespace cavg {
namespace {

TEST(Session, SecondLiveSessionThrows) {
  sim::LibsumoSession a;
  EXPECT_TRUE(sim::LibsumoSession::session_alive());
  EXPECT_THROW({ sim::LibsumoSession b; }, RuntimeError);
  // An env owning its session cannot be built while `a` lives either.
  EXPECT_THROW(env::SumoMultiAgentEnv(testing::ring_config(230, 4, 0.2), testing::scratch_dir()),
               RuntimeError);
}

TEST(Session, ReleasedAfterDestruction) {
  { sim::LibsumoSession a; }
  EXPECT_FALSE(sim::LibsumoSession::session_alive());
  sim::LibsumoSession b;  // does not throw
  EXPECT_TRUE(sim::LibsumoSession::session_alive());
}

TEST(Session, TraciExceptionBecomesSumoErrorWithTimeAndVehicle) {
  sim::LibsumoSession s;
  {
    env::SumoMultiAgentEnv e(testing::ring_config(230, 4, 0.2), testing::scratch_dir(), s);
    e.reset(3);
    Eigen::VectorXf act = Eigen::VectorXf::Zero(e.dims().max_agents);
    for (int k = 0; k < 5; ++k) e.step(act);
    EXPECT_EQ(s.version().rfind("SUMO 1.15", 0), 0u) << s.version();
  }
  try {
    s.speed_mps("no_such_vehicle");
    FAIL() << "expected SumoError";
  } catch (const SumoError& err) {
    EXPECT_EQ(err.vehicle_id(), "no_such_vehicle");
    EXPECT_NEAR(err.sim_time_s(), 0.6, 1e-9);  // insertion step + 5 steps of 0.1 s
    EXPECT_NE(std::string(err.what()).find("no_such_vehicle"), std::string::npos);
    EXPECT_NE(std::string(err.what()).find("t=0.6"), std::string::npos);
  }
  EXPECT_THROW(s.set_route_id("cav_0", "no_such_route"), SumoError);
}

}  // namespace
}  // namespace cavg
