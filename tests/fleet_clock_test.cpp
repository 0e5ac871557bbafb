#include "hmr/dds/fleet_clock.hpp"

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
  EXPECT_GE(clock.now(5300), before);
}

TEST(FleetClock, ConvergesBackAfterRunningAheadOfTheWorld) {
  FleetClock clock(0, 1.0, 300);
  clock.on_clock({60000, 10.0}, 5000);
  EXPECT_EQ(clock.now(5200), 62000);
  clock.on_clock({61000, 10.0}, 5200);  // the world is slower than its factor
  EXPECT_EQ(clock.now(5200), 62000);    // held, not stepped back
  EXPECT_EQ(clock.now(5250), 62000);    // until the world's time passes the floor
  EXPECT_EQ(clock.now(5300), 62000);
  EXPECT_EQ(clock.now(5400), 63000);    // then the world's time, with no offset kept
}

TEST(FleetClock, AStalledWorldStallsTheClock) {
  FleetClock clock(0, 1.0, 300);
  clock.on_clock({60000, 20.0}, 5000);
  EXPECT_EQ(clock.now(5300), 66000);
  EXPECT_EQ(clock.now(9000), 66000);  // no clock message for 4 s: extrapolation stops at 300 ms
  clock.on_clock({60500, 20.0}, 9000);
  EXPECT_EQ(clock.now(9100), 66000);
  EXPECT_EQ(clock.now(9300), 66500);
}

}  // namespace
}  // namespace hmr
