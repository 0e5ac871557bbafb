// The world node's translation of the agents' motion commands (motion_command.hpp).
#include <gtest/gtest.h>

#include "hmr/world/motion_command.hpp"
#include "world_test_support.hpp"

namespace hmr::world {
namespace {

using test::er_ua;

msg::MotionCommand command(const char* robot, msg::MotionGoal goal) {
  msg::MotionCommand c;
  c.robot = robot;
  c.command_id = 12;
  c.goal = goal;
  c.path = {{1.0, 2.0}, {3.5, 2.0}};
  c.max_speed_mps = 0.75;
  c.load_kg = 30.0;
  return c;
}

TEST(WorldNode, AFollowBecomesAFollowAtTheWorldsTime) {
  const auto c = from_motion_command(command("R2_3", msg::MotionGoal::FOLLOW), 4250, er_ua());
  ASSERT_TRUE(c);
  EXPECT_EQ(c->time, 4250);
  EXPECT_EQ(c->robot, (RobotId{2, 3}));
  EXPECT_EQ(c->kind, CommandKind::follow);
  EXPECT_EQ(c->command_id, 12u);
  EXPECT_EQ(c->path, (std::vector<Eigen::Vector2d>{{1.0, 2.0}, {3.5, 2.0}}));
  EXPECT_EQ(c->max_speed_mps, 0.75);
  EXPECT_EQ(c->load_kg, 30.0);
  EXPECT_FALSE(c->charge_ms);
  EXPECT_FALSE(c->urgent);
  msg::MotionCommand urgent = command("R2_3", msg::MotionGoal::FOLLOW);
  urgent.urgent = true;
  EXPECT_TRUE(from_motion_command(urgent, 4250, er_ua())->urgent) << "the right of way reaches the world";
}

TEST(WorldNode, AHoldKeepsItsPathToTellIdleFromWaiting) {
  msg::MotionCommand idle = command("R0_0", msg::MotionGoal::HOLD);
  idle.path.clear();
  const auto c = from_motion_command(idle, 0, er_ua());
  ASSERT_TRUE(c);
  EXPECT_EQ(c->kind, CommandKind::hold);
  EXPECT_TRUE(c->path.empty());
  const auto waiting = from_motion_command(command("R0_0", msg::MotionGoal::HOLD), 0, er_ua());
  ASSERT_TRUE(waiting);
  EXPECT_EQ(waiting->path.size(), 2u);
}

TEST(WorldNode, AChargeWithoutADurationTakesTheFleetsChargingTime) {
  msg::MotionCommand charge = command("R1_0", msg::MotionGoal::CHARGE);
  const auto plain = from_motion_command(charge, 0, er_ua());
  ASSERT_TRUE(plain);
  EXPECT_EQ(plain->kind, CommandKind::charge);
  EXPECT_FALSE(plain->charge_ms);
  charge.charge_ms = 60000;
  const auto timed = from_motion_command(charge, 0, er_ua());
  ASSERT_TRUE(timed);
  EXPECT_EQ(timed->charge_ms, 60000);
}

TEST(WorldNode, ACommandForNoRobotOfTheFleetIsDropped) {
  EXPECT_FALSE(from_motion_command(command("R0_20", msg::MotionGoal::FOLLOW), 0, er_ua()));  // 20 per class
  EXPECT_FALSE(from_motion_command(command("R7_0", msg::MotionGoal::FOLLOW), 0, er_ua()));
  EXPECT_FALSE(from_motion_command(command("robot", msg::MotionGoal::FOLLOW), 0, er_ua()));
}

}  // namespace
}  // namespace hmr::world
