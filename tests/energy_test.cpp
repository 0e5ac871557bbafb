#include "hmr/energy.hpp"

#include <gtest/gtest.h>

#include "hmr/fleet.hpp"
#include "test_support.hpp"

namespace hmr {
namespace {

TEST(Energy, LegCostIsKineticPlusRollingFrictionByHand) {
  const EnergyModel model(test::simple_energy());
  const RobotClass cls = test::simple_class();
  // Empty: ½·50·2² = 100 J to start, 0.02·10·50·10 = 100 J of friction over 10 m.
  EXPECT_DOUBLE_EQ(model.travel_energy(cls, 10, 0), 200.0);
  // 10 kg on board: ½·60·4 = 120 J, 0.02·10·60·10 = 120 J.
  EXPECT_DOUBLE_EQ(model.travel_energy(cls, 10, 10), 240.0);
  EXPECT_DOUBLE_EQ(model.travel_energy(cls, 0, 10), 0.0);  // no move, no acceleration
}

TEST(Energy, PaperClassZeroFigure) {
  // CL0 of Table 1: W = 90 kg, v = 1.5 m/s; μ = 0.02, g = 9.81; 30 m empty:
  // ½·90·1.5² = 101.25 J, 0.02·9.81·90·30 = 529.74 J.
  const Fleet fleet = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  const EnergyModel model(fleet.energy);
  EXPECT_NEAR(model.travel_energy(fleet.classes[0], 30, 0), 630.99, 1e-9);
  // P(v) = μ·g·W·v = 26.487 W, so a 4000 J battery lasts 151.0 s of driving (eq. 2).
  EXPECT_NEAR(model.cruise_power(fleet.classes[0], 0), 26.487, 1e-9);
  EXPECT_NEAR(model.endurance_s(fleet.classes[0]), 4000 / 26.487, 1e-9);
}

TEST(Energy, MinimumEnergyReachesTheNearestDock) {
  const EnergyModel model(test::simple_energy());
  const RobotClass cls = test::simple_class();
  const DistanceTable map = test::line_world();
  // From C (60 m) the nearest dock is Dock2 at 100 m: 40 m away.
  EXPECT_EQ(map.nearest_dock(map.find("C")), map.find("Dock2"));
  EXPECT_DOUBLE_EQ(model.minimum_energy(cls, map, map.find("C"), 0), 100 + 0.2 * 50 * 40);
  EXPECT_DOUBLE_EQ(model.minimum_energy(cls, map, map.find("Dock1"), 5), 0.0);
}

TEST(Energy, TravelAndChargingTimes) {
  const EnergyModel model(test::simple_energy());
  const RobotClass cls = test::simple_class();
  EXPECT_EQ(model.travel_time(cls, 30), 15000);
  EXPECT_EQ(model.travel_time(cls, 0.0015), 1);  // rounded to the millisecond
  EXPECT_EQ(model.charging_time(), 300000);
}

// The floor factor: the fleet file's until enough legs are in, then what the batteries lost over
// what eq. 3 gave (ratio of the sums), never below 1; tiny and impossible legs say nothing.
TEST(FloorEnergy, LearnsTheRatioOfTheSumsAfterEnoughLegs) {
  FloorEnergyEstimator estimator(1.2, {.window = 4, .min_legs = 3});
  EXPECT_DOUBLE_EQ(estimator.factor(), 1.2);
  EXPECT_FALSE(estimator.add(20.0, 30.0));    // under 50 J
  EXPECT_FALSE(estimator.add(100.0, -5.0));   // the battery gained
  EXPECT_FALSE(estimator.add(100.0, 2000.0));  // not a leg's energy
  EXPECT_TRUE(estimator.add(100.0, 150.0));
  EXPECT_TRUE(estimator.add(300.0, 330.0));
  EXPECT_DOUBLE_EQ(estimator.factor(), 1.2);  // two legs: still the cold start
  EXPECT_TRUE(estimator.add(600.0, 720.0));
  EXPECT_NEAR(estimator.factor(), 1200.0 / 1000.0, 1e-12);
  EXPECT_TRUE(estimator.add(1000.0, 1000.0));
  EXPECT_TRUE(estimator.add(1000.0, 900.0));  // the window drops the first
  EXPECT_NEAR(estimator.factor(), (330.0 + 720.0 + 1000.0 + 900.0) / 2900.0, 1e-12);
  FloorEnergyEstimator cheap(1.0, {.window = 4, .min_legs = 1});
  cheap.add(100.0, 80.0);
  EXPECT_DOUBLE_EQ(cheap.factor(), 1.0);
  EXPECT_THROW(FloorEnergyEstimator(1.0, {.window = 2, .min_legs = 3}), std::invalid_argument);
}

// A floor factor scales every leg's energy, and so ME.
TEST(FloorEnergy, TheFactorScalesEveryLeg) {
  const EnergyParams params;
  RobotClass cls;
  cls.speed_mps = 1.5;
  cls.weight_kg = 90;
  EXPECT_NEAR(EnergyModel(params, 1.25).travel_energy(cls, 35.0, 10.0),
              1.25 * EnergyModel(params).travel_energy(cls, 35.0, 10.0), 1e-9);
}

}  // namespace
}  // namespace hmr
