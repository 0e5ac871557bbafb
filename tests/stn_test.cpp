#include "hmr/stn.hpp"

#include <gtest/gtest.h>

namespace hmr {
namespace {

TEST(SimpleTemporalNetwork, SmallNetworkByHand) {
  // Z=0; travel to A takes ≥ 10; A not before 25; B ≥ 15 after A; B by 50 at the latest.
  SimpleTemporalNetwork stn(3);
  stn.constrain(0, 1, 10, kNever);
  stn.constrain(0, 1, 25, kNever);
  stn.constrain(1, 2, 15, kNever);
  stn.constrain(0, 2, -kNever, 50);
  ASSERT_TRUE(stn.solve());
  EXPECT_EQ(stn.earliest(1), 25);
  EXPECT_EQ(stn.earliest(2), 40);
  EXPECT_EQ(stn.latest(2), 50);
  EXPECT_EQ(stn.latest(1), 35);  // B's deadline minus the 15 it takes to get there
}

TEST(SimpleTemporalNetwork, DetectsAnImpossibleDeadline) {
  SimpleTemporalNetwork stn(3);
  stn.constrain(0, 1, 25, kNever);
  stn.constrain(1, 2, 15, kNever);
  stn.constrain(0, 2, -kNever, 39);  // 25 + 15 = 40 > 39
  EXPECT_FALSE(stn.solve());
  EXPECT_FALSE(stn.consistent());
}

TEST(SimpleTemporalNetwork, ConstraintsOnOnePairIntersect) {
  SimpleTemporalNetwork stn(2);
  stn.constrain(0, 1, 5, 20);
  stn.constrain(0, 1, 8, 30);
  ASSERT_TRUE(stn.solve());
  EXPECT_EQ(stn.earliest(1), 8);
  EXPECT_EQ(stn.latest(1), 20);
  stn.constrain(0, 1, 21, kNever);
  EXPECT_FALSE(stn.solve());
}

TEST(SimpleTemporalNetwork, UnconstrainedPointsHaveOpenWindows) {
  SimpleTemporalNetwork stn(2);
  ASSERT_TRUE(stn.solve());
  EXPECT_EQ(stn.latest(1), kNever);
  EXPECT_THROW(stn.constrain(0, 2, 0, 1), std::out_of_range);
}

}  // namespace
}  // namespace hmr
