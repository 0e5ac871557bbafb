#include "hmr/travel_model.hpp"

#include <gtest/gtest.h>

#include <random>

namespace hmr {
namespace {

TEST(LegTime, IsAFixedPartPlusTheDistanceAtAShareOfTheSpeed) {
  EXPECT_EQ((LegTime{}.at(10.0, 2.0)), 5000);  // the paper's d / v
  EXPECT_EQ((LegTime{1.5, 0.5}.at(10.0, 2.0)), 11500);
  EXPECT_EQ((LegTime{1.5, 0.5}.at(0.0, 2.0)), 0);  // staying put
}

TEST(TravelEstimator, KeepsTheColdStartUntilEnoughLegs) {
  const TravelModel cold{{0.0, 0.7}, {0.0, 0.5}};
  TravelEstimator estimator(cold, {.window = 100, .min_legs = 10, .bound_quantile = 0.9});
  for (int i = 0; i < 9; ++i) estimator.add({10.0, 14.0});
  EXPECT_EQ(estimator.model(), cold);
  EXPECT_FALSE(estimator.add({0.0, 3.0}));  // no length: says nothing of travel
  EXPECT_FALSE(estimator.add({5.0, 0.0}));
  EXPECT_EQ(estimator.legs(), 9u);
  estimator.add({20.0, 24.0});
  EXPECT_NE(estimator.model(), cold);
}

TEST(TravelEstimator, TheBoundOfAFewDozenLegsIsNoBolderThanTheColdStart) {
  const TravelModel cold{{0.0, 1.0}, {3.0, 0.5}};
  TravelEstimator estimator(cold, {.window = 200, .min_legs = 10, .bound_quantile = 0.95, .confident_legs = 100});
  for (int i = 1; i <= 40; ++i) estimator.add({1.0 * (i % 20 + 1), 2.0 + 1.25 * (i % 20 + 1)});  // 2 s + d / (0.8 v)
  EXPECT_NEAR(estimator.model().expected.pace, 0.8, 1e-9) << "the expected time is learned";
  EXPECT_EQ(estimator.model().bound, cold.bound) << "the bound is not, yet";
  for (int i = 41; i <= 100; ++i) estimator.add({1.0 * (i % 20 + 1), 2.0 + 1.25 * (i % 20 + 1)});
  EXPECT_NEAR(estimator.model().bound.fixed_s, 2.0, 1e-9);
  EXPECT_NEAR(estimator.model().bound.pace, 0.8, 1e-9);
}

TEST(TravelEstimator, FindsTheFixedPartAndThePaceOfExactLegs) {
  TravelEstimator estimator({}, {.window = 100, .min_legs = 10, .bound_quantile = 0.9});
  for (int i = 1; i <= 20; ++i) estimator.add({1.0 * i, 2.0 + 1.25 * i});  // 2 s + d / (0.8 v)
  const TravelModel m = estimator.model();
  EXPECT_NEAR(m.expected.fixed_s, 2.0, 1e-9);
  EXPECT_NEAR(m.expected.pace, 0.8, 1e-9);
  EXPECT_NEAR(m.bound.fixed_s, 2.0, 1e-9);  // no spread: the bound is the expected time
  EXPECT_NEAR(m.bound.pace, 0.8, 1e-9);
}

TEST(TravelEstimator, BoundsTheSpreadByTheQuantileOfActualOverExpected) {
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> nominal(2.0, 20.0), noise(0.9, 1.3);
  TravelEstimator estimator({}, {.window = 2000, .min_legs = 30, .bound_quantile = 0.95});
  std::vector<LegObservation> legs;
  for (int i = 0; i < 2000; ++i) {
    const double n = nominal(random);
    legs.push_back({n, (3.0 + n / 0.7) * noise(random)});
    estimator.add(legs.back());
  }
  const TravelModel m = estimator.model();
  // The typical legs (all but the slowest tenth) have a mean noise of 1.08: the line is about
  // 3.24 s + d / (0.648 v).
  EXPECT_NEAR(m.expected.fixed_s, 3.24, 0.3);
  EXPECT_NEAR(m.expected.pace, 0.7 / 1.08, 0.02);
  // About 5 % of the legs took longer than the bound, every one of them under it otherwise.
  int over = 0;
  for (const LegObservation& l : legs) over += l.actual_s * 1000.0 > static_cast<double>(m.bound.at(l.nominal_s, 1.0));
  EXPECT_NEAR(over / 2000.0, 0.05, 0.01);
  EXPECT_GE(m.bound.fixed_s, m.expected.fixed_s);
  EXPECT_LE(m.bound.pace, m.expected.pace);
}

TEST(TravelEstimator, AFewJamsDoNotSlowTheExpectedLegButWidenTheBound) {
  TravelEstimator estimator({}, {.window = 200, .min_legs = 10, .typical_quantile = 0.9, .bound_quantile = 0.95});
  for (int i = 0; i < 93; ++i) estimator.add({5.0 + i % 10, 2.0 + 1.25 * (5.0 + i % 10)});
  for (int i = 0; i < 7; ++i) estimator.add({10.0, 120.0});  // stuck for minutes
  const TravelModel m = estimator.model();
  EXPECT_NEAR(m.expected.fixed_s, 2.0, 1e-6);
  EXPECT_NEAR(m.expected.pace, 0.8, 1e-6);
  EXPECT_GT(m.bound.at(10.0, 1.0), 2 * m.expected.at(10.0, 1.0));  // 7 % of the legs took far longer
}

TEST(TravelEstimator, LearnsWhatLeavingADockCostsOnceEnoughLegsDid) {
  const TravelModel cold{{0.0, 1.0, 4.0}, {0.0, 1.0, 4.0}};
  TravelEstimator estimator(cold, {.window = 100, .min_legs = 12, .bound_quantile = 0.9});
  for (int i = 1; i <= 12; ++i) estimator.add({1.0 * i, 2.0 + 1.25 * i});  // 2 s + d / (0.8 v)
  EXPECT_NEAR(estimator.model().expected.dock_exit_s, 4.0, 1e-9);  // none left a dock yet: the cold start's
  for (int i = 1; i <= 4; ++i) estimator.add({2.0 * i, 2.0 + 9.0 + 2.5 * i, true});  // 9 s more from a dock
  const LegTime expected = estimator.model().expected;
  EXPECT_NEAR(expected.fixed_s, 2.0, 1e-6);
  EXPECT_NEAR(expected.pace, 0.8, 1e-6);
  EXPECT_NEAR(expected.dock_exit_s, 9.0, 1e-6);
  EXPECT_EQ(expected.at(10.0, 1.0, true) - expected.at(10.0, 1.0), 9000);
}

TEST(TravelEstimator, NeverLearnsALegFasterThanTheClassSpeed) {
  // Legs that beat d / v on the distance (a body that cut a corner of the planner's grid path):
  // the slope is held at the class speed and the rest goes into the fixed part.
  TravelEstimator estimator({}, {.window = 100, .min_legs = 10, .bound_quantile = 0.9});
  for (int i = 1; i <= 20; ++i) estimator.add({1.0 * i, 4.0 + 0.9 * i});
  EXPECT_EQ(estimator.model().expected.pace, 1.0);
  EXPECT_GT(estimator.model().expected.fixed_s, 0.0);
}

TEST(TravelEstimator, ForgetsLegsOutsideItsWindow) {
  TravelEstimator estimator({}, {.window = 20, .min_legs = 10, .bound_quantile = 0.9});
  for (int i = 1; i <= 20; ++i) estimator.add({1.0 * i, 3.0 * i});  // a slow start
  for (int i = 1; i <= 20; ++i) estimator.add({1.0 * i, 1.25 * i});  // then only these count
  EXPECT_EQ(estimator.legs(), 20u);
  EXPECT_NEAR(estimator.model().expected.pace, 0.8, 1e-9);
}

TEST(TravelEstimator, RefusesBadOptions) {
  EXPECT_THROW(TravelEstimator({}, {.window = 10, .min_legs = 20}), std::invalid_argument);
  EXPECT_THROW(TravelEstimator({}, {.bound_quantile = 0.2}), std::invalid_argument);
  EXPECT_THROW(TravelEstimator({}, {.typical_quantile = 1.5}), std::invalid_argument);
  EXPECT_THROW(TravelEstimator(TravelModel{{0.0, 0.0}, {0.0, 1.0}}), std::invalid_argument);
}

}  // namespace
}  // namespace hmr
