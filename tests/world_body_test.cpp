// The unicycle body and its tracking of holonomic velocities (the NH-ORCA adaptation).
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "hmr/world/body.hpp"
#include "hmr/world/nonholonomic.hpp"
#include "hmr/world/path_follower.hpp"

namespace hmr::world {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(WorldBody, ArcIsExactForConstantVelocities) {
  // v = 1, ω = 0.5: a circle of radius 2 around (0, 2) from the origin heading +x.
  const Pose start;
  for (const double t : {0.05, 1.0, 3.0, 2.0 * kPi / 0.5}) {
    const Pose p = integrate_arc(start, 1.0, 0.5, t);
    EXPECT_NEAR(p.position.x(), 2.0 * std::sin(0.5 * t), 1e-12) << t;
    EXPECT_NEAR(p.position.y(), 2.0 - 2.0 * std::cos(0.5 * t), 1e-12) << t;
    EXPECT_NEAR(std::cos(p.yaw), std::cos(0.5 * t), 1e-12) << t;
  }
  // Composing steps gives the single long step: no integration error accumulates.
  Pose stepped = start;
  for (int k = 0; k < 200; ++k) stepped = integrate_arc(stepped, 1.3, -0.7, 0.05);
  const Pose once = integrate_arc(start, 1.3, -0.7, 10.0);
  EXPECT_NEAR((stepped.position - once.position).norm(), 0.0, 1e-11);
  EXPECT_NEAR(wrap_angle(stepped.yaw - once.yaw), 0.0, 1e-11);
}

TEST(WorldBody, StraightAndTinyYawRatesAreContinuous) {
  Pose start;
  start.position = {1.0, 2.0};
  start.yaw = 0.3;
  const Pose straight = integrate_arc(start, 2.0, 0.0, 1.5);
  EXPECT_NEAR((straight.position - (start.position + 3.0 * Eigen::Vector2d(std::cos(0.3), std::sin(0.3)))).norm(), 0.0,
              1e-14);
  // Either side of the switch to the series for tiny ω, the arc's closed form.
  for (const double omega : {1.999e-4, 2.001e-4, 1e-3}) {
    const Pose p = integrate_arc(start, 2.0, omega, 1.0);
    const Eigen::Vector2d exact =
        start.position + (2.0 / omega) * Eigen::Vector2d(std::sin(0.3 + omega) - std::sin(0.3),
                                                         std::cos(0.3) - std::cos(0.3 + omega));
    EXPECT_LT((p.position - exact).norm(), 1e-10) << omega;
  }
}

TEST(WorldBody, LimitsSpeedAccelerationAndYawRate) {
  BodyLimits limits;
  limits.max_speed_mps = 1.5;
  Body body(Pose{}, limits);
  // From rest, one 50 ms step: at most 1 m/s² · 0.05 s; yaw rate clamped to 2 rad/s.
  Eigen::Vector2d c = body.limit(3.0, 5.0, 0.05);
  EXPECT_DOUBLE_EQ(c.x(), 0.05);
  EXPECT_DOUBLE_EQ(c.y(), 2.0);
  EXPECT_DOUBLE_EQ(body.limit(-1.0, -5.0, 0.05).x(), 0.0);  // never backwards
  for (int k = 0; k < 100; ++k) body.drive(3.0, 0.0, 0.05);
  EXPECT_DOUBLE_EQ(body.speed(), 1.5);
  // Braking at 2 m/s².
  body.drive(0.0, 0.0, 0.05);
  EXPECT_NEAR(body.speed(), 1.4, 1e-12);
  // A lowered max speed (empty battery) brakes as hard as allowed.
  body.set_max_speed(0.0);
  body.drive(1.0, 0.0, 0.05);
  EXPECT_NEAR(body.speed(), 1.3, 1e-12);
}

TEST(WorldTracking, PolygonIsConvexAndInsideTheTrackableSet) {
  for (const double speed : {0.5, 0.75, 1.0, 1.5}) {
    BodyLimits limits;
    limits.max_speed_mps = speed;
    const TrackingParams params;
    const std::vector<Eigen::Vector2d> poly = trackable_polygon(limits, params, 0.05);
    ASSERT_GE(poly.size(), 8u);
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector2d& a = poly[i];
      const Eigen::Vector2d& b = poly[(i + 1) % poly.size()];
      const Eigen::Vector2d& c = poly[(i + 2) % poly.size()];
      const Eigen::Vector2d ab = b - a, bc = c - b;
      EXPECT_GE(ab.x() * bc.y() - ab.y() * bc.x(), 0.0) << "reflex vertex " << i + 1;
      // The origin is strictly inside: stopping is always allowed.
      EXPECT_GT(ab.x() * (-a.y()) - ab.y() * (-a.x()), 0.0);
      for (int s = 0; s <= 20; ++s) {
        const Eigen::Vector2d p = a + ab * (s / 20.0);
        const double theta = std::atan2(p.y(), p.x());
        EXPECT_LE(p.norm() * tracking_error_per_speed(theta, limits, params, 0.05), params.turn_error_m() + 1e-9);
        EXPECT_LE(p.norm(), speed + 1e-9);
      }
    }
    // Full speed straight ahead is trackable; sideways only slowly; behind almost not at all.
    EXPECT_NEAR(trackable_speed(0.0, limits, params, 0.05), speed, 1e-12);
    EXPECT_LT(trackable_speed(kPi / 2, limits, params, 0.05), 0.3);
    EXPECT_LT(trackable_speed(kPi, limits, params, 0.05), 0.1);
  }
}

TEST(WorldTracking, BodyFollowsATrackableVelocityWithinTheBound) {
  // The body, stepping the world's tracking law at 50 ms, stays within ε of p + u·t for every u
  // on the polygon's boundary (the worst case), held for 5 s.
  BodyLimits limits;
  limits.max_speed_mps = 1.5;
  limits.max_accel_mps2 = 1e9;  // the acceleration lag has its own share of ε
  limits.max_decel_mps2 = 1e9;
  const TrackingParams params;
  const std::vector<Eigen::Vector2d> poly = trackable_polygon(limits, params, 0.05);
  for (const Eigen::Vector2d& u : poly) {
    Body body(Pose{}, limits);
    double worst = 0.0;
    for (int k = 1; k <= 100; ++k) {
      const UnicycleCommand c = track(body.pose().yaw, u, u, limits, params);
      body.drive(c.v, c.omega, 0.05);
      worst = std::max(worst, (body.position() - u * (0.05 * k)).norm());
    }
    EXPECT_LE(worst, params.turn_error_m() + 1e-9) << u.transpose();
  }
}

TEST(WorldTracking, ZeroVelocityTurnsOnTheSpotTowardsTheWantedHeading) {
  const BodyLimits limits;
  const TrackingParams params;
  const UnicycleCommand c = track(0.0, Eigen::Vector2d::Zero(), Eigen::Vector2d(0.0, 1.0), limits, params);
  EXPECT_EQ(c.v, 0.0);
  EXPECT_GT(c.omega, 0.0);
  const UnicycleCommand behind = track(0.0, Eigen::Vector2d(-0.05, 0.0), Eigen::Vector2d(-1.0, 0.0), limits, params);
  EXPECT_EQ(behind.v, 0.0);  // u behind: turn first
  EXPECT_NEAR(std::abs(behind.omega), limits.max_yaw_rate_rps, 1e-12);
}

// Turns are driven at the speed their curvature over the look-ahead allows, whether the corner
// is one vertex or the several small turns a right lane resamples it into.
TEST(WorldFollower, CornersAreTakenAtTheSpeedTheirCurvatureAllows) {
  const FollowerParams params;
  const double window = params.lookahead_max_m;
  const double right_angle = std::sqrt(params.lateral_accel_mps2 / (std::numbers::pi / 2.0 / window));
  EXPECT_NEAR(corner_speed(std::numbers::pi / 2.0, window, 1.5, params.lateral_accel_mps2), right_angle, 1e-12);
  EXPECT_NEAR(right_angle, 0.80, 0.01);
  EXPECT_DOUBLE_EQ(corner_speed(0.2, window, 1.5, params.lateral_accel_mps2), 1.5);  // a lane change
  EXPECT_DOUBLE_EQ(corner_speed(std::numbers::pi / 2.0, window, 0.5, params.lateral_accel_mps2), 0.5);

  // Slowing to the corner's speed at the comfortable deceleration, 0.5 m before it.
  const auto speed_before_corner = [&](std::vector<Eigen::Vector2d> path) {
    PathFollower follower(std::move(path), 1.5, params);
    return follower.guide({4.5, 0.0}, 1.5).velocity.norm();
  };
  const double expected = std::sqrt(right_angle * right_angle + 2.0 * params.comfort_decel_mps2 * 0.5);
  EXPECT_NEAR(speed_before_corner({{0.0, 0.0}, {5.0, 0.0}, {5.0, 5.0}}), expected, 1e-9);
  // Cut into two turns of 45° 0.35 m apart, braking for the first, 0.25 m ahead.
  EXPECT_NEAR(speed_before_corner({{0.0, 0.0}, {4.75, 0.0}, {5.0, 0.25}, {5.0, 5.0}}),
              std::sqrt(right_angle * right_angle + 2.0 * params.comfort_decel_mps2 * 0.25), 1e-9);
  EXPECT_NEAR(speed_before_corner({{0.0, 0.0}, {5.0, 0.0}, {10.0, 0.0}}), 1.5, 1e-9);  // straight on
}

}  // namespace
}  // namespace hmr::world
