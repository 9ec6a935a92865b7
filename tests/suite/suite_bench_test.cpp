// The suite projection's arithmetic, computed by hand.
#include <gtest/gtest.h>

#include "cavg/suite/suite_bench.hpp"

using cavg::suite::ProbeResult;
using cavg::suite::project_run;
using cavg::suite::project_wall;

TEST(SuiteBench, WallTimeSchedulesRunsInOrderOnTheFirstFreeWorker) {
  // Workers: [5], [3]; 2 -> second (5); 4 -> first free at 5 (9); 1 -> second (6).
  EXPECT_DOUBLE_EQ(project_wall({5, 3, 2, 4, 1}, 2), 9.0);
  EXPECT_DOUBLE_EQ(project_wall({5, 3, 2, 4, 1}, 1), 15.0);
  EXPECT_DOUBLE_EQ(project_wall({5, 3, 2, 4, 1}, 8), 5.0);
  EXPECT_DOUBLE_EQ(project_wall({}, 2), 0.0);
}

TEST(SuiteBench, RunProjectionFromItsProbe) {
  ProbeResult p;
  p.probe_total_s = 10.0;  // 3 training episodes + 1 evaluation episode + start-up
  p.train_episode_s = 2.5;
  p.eval_episode_s = 0.8;
  // 100 episodes: 97 more than the probe; 3 evaluation episodes: 2 more; 5 extra.
  EXPECT_DOUBLE_EQ(project_run(p, false, 3, 100, 3, 5), 10.0 + 97 * 2.5 + 7 * 0.8);
  EXPECT_DOUBLE_EQ(project_run(p, true, 3, 100, 3, 0), 3 * 0.8);  // idm: simulation only
}
