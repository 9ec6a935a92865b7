#include <gtest/gtest.h>

#include "cavg/common/spread.hpp"

using cavg::spread_of;

TEST(Spread, MedianMinMaxOfOddAndEvenCounts) {
  const auto odd = spread_of({5.0, 1.0, 4.0, 2.0, 3.0});
  EXPECT_EQ(odd.n, 5);
  EXPECT_DOUBLE_EQ(odd.median, 3.0);
  EXPECT_DOUBLE_EQ(odd.min, 1.0);
  EXPECT_DOUBLE_EQ(odd.max, 5.0);
  const auto even = spread_of({1.78, 1.13, 1.33, 1.21, 1.24, 1.20});
  EXPECT_DOUBLE_EQ(even.median, 0.5 * (1.21 + 1.24));
  EXPECT_DOUBLE_EQ(even.min, 1.13);
  EXPECT_DOUBLE_EQ(even.max, 1.78);
  EXPECT_EQ(cavg::format_spread(even, "%.3f"), "1.225 (1.130-1.780)");
  EXPECT_THROW(spread_of({}), std::invalid_argument);
}
