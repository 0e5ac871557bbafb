#include "hmr/dds/fleet_clock.hpp"

#include <gtest/gtest.h>

#include <type_traits>

namespace hmr {
namespace {

using namespace std::chrono_literals;

// The wall clock's instant `ms` after its epoch (steady_clock's is arbitrary).
WallTime at(Millis ms) { return WallTime{} + std::chrono::milliseconds(ms); }

// Simulated and wall time are not interchangeable: a Millis is no wall time, and back.
template <class Wall>
concept TakesAsWallTime = requires(FleetClock& c, Wall wall) {
  c.now(wall);
  c.on_clock(msg::Clock{}, wall);
};
static_assert(TakesAsWallTime<WallTime>);
static_assert(!TakesAsWallTime<Millis>);
static_assert(!std::is_convertible_v<decltype(FleetClock(WallTime{}).wall_until(0, WallTime{})), Millis>);

TEST(FleetClock, WithoutAWorldScalesWallTime) {
  FleetClock clock(at(1000), 20.0);
  EXPECT_EQ(clock.now(at(1000)), 0);
  EXPECT_EQ(clock.now(at(1500)), 10000);
  EXPECT_FALSE(clock.world_present());
  EXPECT_EQ(clock.wall_until(20000, at(1500)), 501ms);
}

TEST(FleetClock, FollowsTheWorldAndExtrapolates) {
  FleetClock clock(at(0));
  clock.on_clock({60000, 10.0}, at(5000));
  EXPECT_TRUE(clock.world_present());
  EXPECT_EQ(clock.now(at(5000)), 60000);
  EXPECT_EQ(clock.now(at(5100)), 61000);  // 100 ms of wall at ×10
  EXPECT_DOUBLE_EQ(clock.real_time_factor(), 10.0);
}

TEST(FleetClock, NeverStepsBack) {
  FleetClock clock(at(0));
  clock.on_clock({60000, 10.0}, at(5000));
  const Millis before = clock.now(at(5200));  // 62000
  clock.on_clock({61500, 10.0}, at(5200));    // a message delayed in transit
  EXPECT_GE(clock.now(at(5200)), before);
  EXPECT_GE(clock.now(at(5300)), before);
}

TEST(FleetClock, ConvergesBackAfterRunningAheadOfTheWorld) {
  FleetClock clock(at(0), 1.0, 300ms);
  clock.on_clock({60000, 10.0}, at(5000));
  EXPECT_EQ(clock.now(at(5200)), 62000);
  clock.on_clock({61000, 10.0}, at(5200));  // the world is slower than its factor
  EXPECT_EQ(clock.now(at(5200)), 62000);    // held, not stepped back
  EXPECT_EQ(clock.now(at(5250)), 62000);    // until the world's time passes the floor
  EXPECT_EQ(clock.now(at(5300)), 62000);
  EXPECT_EQ(clock.now(at(5400)), 63000);    // then the world's time, with no offset kept
}

TEST(FleetClock, AStalledWorldStallsTheClock) {
  FleetClock clock(at(0), 1.0, 300ms);
  clock.on_clock({60000, 20.0}, at(5000));
  EXPECT_EQ(clock.now(at(5300)), 66000);
  EXPECT_EQ(clock.now(at(9000)), 66000);  // no clock message for 4 s: extrapolation stops at 300 ms
  clock.on_clock({60500, 20.0}, at(9000));
  EXPECT_EQ(clock.now(at(9100)), 66000);
  EXPECT_EQ(clock.now(at(9300)), 66500);
}

}  // namespace
}  // namespace hmr
