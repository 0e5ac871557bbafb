// The traffic rules one at a time (traffic.hpp), with robots placed by hand on an open floor.
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "hmr/occupancy_grid.hpp"
#include "hmr/world/deadlocks.hpp"
#include "hmr/world/traffic.hpp"
#include "world_test_support.hpp"

namespace hmr::world {
namespace {

using test::er_ua;
using test::at;

// A robot at p heading along `yaw` at `speed`, wanting `preferred`, driving.
Robot robot_at(int index, const Eigen::Vector2d& p, double yaw, double speed, const Eigen::Vector2d& preferred) {
  BodyLimits limits;
  limits.max_speed_mps = 1.5;
  Pose pose;
  pose.position = p;
  pose.yaw = yaw;
  Body body(pose, limits);
  body.set_state(pose, speed, 0.0);
  Robot r({0, index}, 1.5, body, EnergyMeter(er_ua().energy, 100.0, 1e5, 1e5));
  r.driving = true;
  r.preferred = preferred;
  return r;
}

const Walls& open_floor() {  // 20 m x 20 m round the origin, no walls
  static const Walls walls(OccupancyGrid(40, 40, 0.5, Eigen::Vector2d(-10.0, -10.0)));
  return walls;
}

TEST(WorldTrafficRules, AnUrgentRobotOutranksTheOthersDrivingAndOnlyThem) {
  Robot older = robot_at(0, {0.0, 0.0}, 0.0, 1.0, {1.0, 0.0});
  Robot urgent = robot_at(1, {2.0, 0.0}, 0.0, 1.0, {1.0, 0.0});
  older.leg_start = 1000;
  urgent.leg_start = 9000;
  EXPECT_TRUE(outranks(older, urgent)) << "first come, first served";
  urgent.urgent = true;
  EXPECT_TRUE(outranks(urgent, older));
  EXPECT_FALSE(outranks(older, urgent));
  older.urgent = true;  // both urgent: first come, first served again
  EXPECT_TRUE(outranks(older, urgent));
  urgent.driving = false;  // an urgent command does not put a robot at rest before those driving
  older.urgent = false;
  EXPECT_TRUE(outranks(older, urgent));
}

TEST(WorldTrafficRules, FollowingASlowerRobotTakesItsSpeedTowardsTheGap) {
  const WorldParams params;
  std::vector<Robot> robots{robot_at(0, {0.0, 0.0}, 0.0, 1.0, {1.0, 0.0}), robot_at(1, {1.5, 0.0}, 0.0, 0.5, {0.5, 0.0})};
  // Its speed, plus 1/s x (the gap between the enlarged bodies, 1.5 - 0.8 m, less 0.3 m).
  EXPECT_NEAR(follow_traffic(robots[0], robots, params).x(), 0.9, 1e-12);
  EXPECT_EQ(follow_traffic(robots[0], robots, params).y(), 0.0);
  EXPECT_EQ(follow_traffic(robots[1], robots, params), robots[1].preferred) << "nobody ahead of it";
  robots[1].yield_to = 5;  // giving way: not traffic on its way
  EXPECT_EQ(follow_traffic(robots[0], robots, params), robots[0].preferred);
  robots[1].yield_to = -1;
  robots[1].body.set_state(robots[1].body.pose(), 0.1, 0.0);  // queues and jams are left to the others
  EXPECT_EQ(follow_traffic(robots[0], robots, params), robots[0].preferred);
  robots[1] = robot_at(1, {1.5, 1.0}, 0.0, 0.5, {0.5, 0.0});  // beside its lane
  EXPECT_EQ(follow_traffic(robots[0], robots, params), robots[0].preferred);
}

TEST(WorldTrafficRules, ASlowerRobotAheadIsOvertakenOnTheLeftWhenTheWayIsClear) {
  const WorldParams params;
  std::vector<Robot> robots{robot_at(0, {0.0, 0.0}, 0.0, 1.5, {1.5, 0.0}), robot_at(1, {1.5, 0.0}, 0.0, 0.5, {0.5, 0.0})};
  robots[0].follower = PathFollower({{0.0, 0.0}, {9.0, 0.0}}, 1.5, params.follower);
  robots[0].guidance.remaining_m = 9.0;
  robots[1].follower = PathFollower({{1.5, 0.0}, {9.0, 0.0}}, 0.5, params.follower);
  EXPECT_EQ(overtaking(0, robots, open_floor(), params), 1);
  const Eigen::Vector2d v = passing_velocity(robots[0], robots[1], params);
  EXPECT_NEAR(v.norm(), 1.5, 1e-12) << "at its own speed";
  EXPECT_GT(v.y(), 0.0) << "to the left";
  EXPECT_GT(v.x(), v.y()) << "and on along its path";
  EXPECT_EQ(overtaking(1, robots, open_floor(), params), -1) << "nobody ahead of it";
  robots[0].passing = 1;
  EXPECT_EQ(follow_traffic(robots[0], robots, params), robots[0].preferred) << "the robot it passes does not hold it";
  robots[0].passing = -1;

  // Not when the robot ahead is nearly as fast, nor too near the goal for a pass.
  robots[1].body.set_state(robots[1].body.pose(), 1.3, 0.0);
  EXPECT_EQ(overtaking(0, robots, open_floor(), params), -1);
  robots[1].body.set_state(robots[1].body.pose(), 0.5, 0.0);
  robots[0].guidance.remaining_m = 4.0;
  EXPECT_EQ(overtaking(0, robots, open_floor(), params), -1);
  robots[0].guidance.remaining_m = 9.0;

  // Not into a robot coming the other way in the passing lane, within what the pass needs: 2.7 m
  // to gain (1.5 m ahead, two effective radii, the merge gap) at 1 m/s, so 2.7 s and 4.05 m of
  // pass, as much again for it at 1.5 m/s, and 2 m: 10.1 m.
  robots.push_back(robot_at(2, {10.0, 0.9}, std::numbers::pi, 1.5, {-1.5, 0.0}));
  EXPECT_EQ(overtaking(0, robots, open_floor(), params), -1);
  robots[2] = robot_at(2, {10.2, 0.9}, std::numbers::pi, 1.5, {-1.5, 0.0});
  EXPECT_EQ(overtaking(0, robots, open_floor(), params), 1) << "far enough";

  // Beside the slower robot it goes on, even with someone now in the way: cutting back in would
  // be worse. Once it is ahead by two effective radii and the merge gap, it merges back.
  // Not yet beside it, it gives up the pass instead.
  robots[2] = robot_at(2, {6.0, 0.3}, std::numbers::pi, 1.5, {-1.5, 0.0});
  robots[0].passing = 1;
  robots[1] = robot_at(1, {0.2, -0.9}, 0.0, 0.5, {0.5, 0.0});
  robots[1].follower = PathFollower({{0.2, -0.9}, {9.0, -0.9}}, 0.5, params.follower);
  EXPECT_EQ(overtaking(0, robots, open_floor(), params), 1);
  robots[1].body.set_state(at({1.0, -0.9}), 0.5, 0.0);
  EXPECT_EQ(overtaking(0, robots, open_floor(), params), -1);
  robots[1] = robot_at(1, {-1.3, -0.9}, 0.0, 0.5, {0.5, 0.0});
  EXPECT_EQ(overtaking(0, robots, open_floor(), params), -1);
}

TEST(WorldTrafficRules, FacingAnOncomingRobotTurnsRight) {
  const WorldParams params;
  std::vector<Robot> robots{robot_at(0, {0.0, 0.0}, 0.0, 1.0, {1.0, 0.0}),
                            robot_at(1, {2.0, 0.3}, std::numbers::pi, 1.0, {-1.0, 0.0})};
  const Eigen::Vector2d turned = keep_right(robots[0], robots, params);
  const double expected = params.keep_right_rad * (1.0 - std::hypot(2.0, 0.3) / params.keep_right_range_m);
  EXPECT_NEAR(std::atan2(turned.y(), turned.x()), -expected, 1e-12);
  EXPECT_NEAR(turned.norm(), 1.0, 1e-12);
  robots[1] = robot_at(1, {2.0, 0.3}, 0.0, 1.0, {1.0, 0.0});  // going the same way
  EXPECT_EQ(keep_right(robots[0], robots, params), robots[0].preferred);
  robots[1] = robot_at(1, {-2.0, 0.3}, 0.0, 1.0, {1.0, 0.0});  // behind
  EXPECT_EQ(keep_right(robots[0], robots, params), robots[0].preferred);
}

TEST(WorldTrafficRules, ARobotInTheLeadersWayMakesWayToItsSideAndForward) {
  const WorldParams params;
  Robot leader = robot_at(0, {0.0, 0.0}, 0.0, 0.0, {0.5, 0.0});
  leader.follower = PathFollower({{0.0, 0.0}, {10.0, 0.0}}, 1.0, params.follower);
  const Robot left = robot_at(1, {1.0, 0.2}, 0.0, 0.0, {0.0, 0.0});
  const Eigen::Vector2d way = make_way(leader, left, open_floor(), params);
  EXPECT_NEAR(way.norm(), 1.0, 1e-12);
  EXPECT_GT(way.y(), 0.0) << "to the side it is on";
  EXPECT_GT(way.x(), 0.0) << "away from the leader";
  EXPECT_LT(make_way(leader, robot_at(2, {1.0, 0.0}, 0.0, 0.0, {0.0, 0.0}), open_floor(), params).y(), 0.0)
      << "on the path: to the right";
  EXPECT_TRUE(make_way(leader, robot_at(3, {1.0, 1.0}, 0.0, 0.0, {0.0, 0.0}), open_floor(), params).isZero())
      << "out of the way";
  // Giving way: at the give-way speed while in the way; out of it, not back into it.
  EXPECT_NEAR(give_way(left, leader, open_floor(), params).norm(), params.yield_speed_mps, 1e-12);
  const Robot beside = robot_at(4, {1.0, 1.0}, 0.0, 0.0, {0.3, -0.4});
  EXPECT_NEAR(give_way(beside, leader, open_floor(), params).x(), 0.3, 1e-12);
  EXPECT_NEAR(give_way(beside, leader, open_floor(), params).y(), 0.0, 1e-12);
}

}  // namespace
}  // namespace hmr::world
