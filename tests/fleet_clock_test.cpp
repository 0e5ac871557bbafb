#include "hmr/fleet_clock.hpp"

#include <gtest/gtest.h>

namespace hmr {
namespace {

TEST(FleetClock, WithoutAWorldScalesWallTime) {
  FleetClock clock(1000, 20.0);
  EXPECT_EQ(clock.now(1000), 0);
  EXPECT_EQ(clock.now(1500), 10000);
  EXPECT_FALSE(clock.world_present());
  EXPECT_EQ(clock.wall_until(20000, 1500), 501);
}

TEST(FleetClock, FollowsTheWorldAndExtrapolates) {
  FleetClock clock(0);
  clock.on_clock({60000, 10.0}, 5000);
  EXPECT_TRUE(clock.world_present());
  EXPECT_EQ(clock.now(5000), 60000);
  EXPECT_EQ(clock.now(5100), 61000);  // 100 ms of wall at ×10
  EXPECT_DOUBLE_EQ(clock.real_time_factor(), 10.0);
}

TEST(FleetClock, NeverStepsBack) {
  FleetClock clock(0);
  clock.on_clock({60000, 10.0}, 5000);
  const Millis before = clock.now(5200);  // 62000
  clock.on_clock({61500, 10.0}, 5200);    // a message delayed in transit
  EXPECT_GE(clock.now(5200), before);
  EXPECT_GE(clock.now(5300), before + 1000);
}

}  // namespace
}  // namespace hmr
