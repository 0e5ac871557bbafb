// The world's command log (recording.hpp) and idle robots kept out of the way.
#include "hmr/world/recording.hpp"

#include <sstream>

#include <gtest/gtest.h>

#include "world_test_support.hpp"

namespace hmr::world {
namespace {

using test::at;
using test::er_ua;
using test::hospital;
using test::place;

std::vector<RecordedCommand> errands() {
  const RobotId a{0, 0}, b{1, 0};
  return {
      {0, a, CommandKind::hold, 1, {}, 1.5, 0.0, std::nullopt},
      {1000, b, CommandKind::follow, 2, test::path("Dock2", "Lab"), 1.0, 12.5,
       std::nullopt, true},
      {2000, a, CommandKind::follow, 3, test::path("Dock2", "Washroom1"), 1.5, 0.0,
       std::nullopt},
      {30000, b, CommandKind::charge, 4, {place("Dock2")}, 1.0, 0.0, 60000},
      {31000, a, CommandKind::hold, 5, {place("Washroom1")}, 1.5, 0.0, std::nullopt},
  };
}

World two_robots() {
  World world(hospital(), er_ua().energy);
  const auto starts = world.start_positions(place("Dock2"), 2);
  world.add_robot({0, 0}, er_ua().robot_class(0), at(starts[0]));
  world.add_robot({1, 0}, er_ua().robot_class(1), at(starts[1]));
  return world;
}

TEST(WorldRecording, ALogReadsBackAsWritten) {
  std::stringstream log;
  log << to_json_line(RecordingHeader{"fleet.json", "hospital.map", 50, 3, false}) << "\n";
  for (const RecordedCommand& c : errands()) log << to_json_line(c) << "\n";
  const Recording rec = read_recording(log);
  EXPECT_FALSE(rec.header.overtaking);
  EXPECT_EQ(rec.header.fleet_file, "fleet.json");
  EXPECT_EQ(rec.header.map_file, "hospital.map");
  EXPECT_EQ(rec.header.step_ms, 50);
  EXPECT_EQ(rec.header.robots_per_class, 3u);
  std::stringstream older(R"({"world_recording": 1, "fleet": "f", "map": "m", "step_ms": 50, "robots_per_class": 0})" "\n");
  EXPECT_FALSE(read_recording(older).header.overtaking) << "recorded before robots overtook";
  ASSERT_EQ(rec.commands.size(), errands().size());
  for (std::size_t i = 0; i < rec.commands.size(); ++i) {
    const RecordedCommand &got = rec.commands[i], want = errands()[i];
    EXPECT_EQ(got.time, want.time);
    EXPECT_EQ(got.robot, want.robot);
    EXPECT_EQ(got.kind, want.kind);
    EXPECT_EQ(got.command_id, want.command_id);
    EXPECT_EQ(got.path, want.path);
    EXPECT_EQ(got.max_speed_mps, want.max_speed_mps);
    EXPECT_EQ(got.load_kg, want.load_kg);
    EXPECT_EQ(got.charge_ms, want.charge_ms);
    EXPECT_EQ(got.urgent, want.urgent);
  }
}

TEST(WorldRecording, ABadLineIsNamed) {
  std::stringstream log;
  log << to_json_line(RecordingHeader{"f", "m", 50, 0}) << "\n" << to_json_line(errands()[0]) << "\n{\"t_ms\": 5}\n";
  try {
    read_recording(log);
    FAIL() << "read a command without its fields";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
  std::stringstream headless(to_json_line(errands()[0]) + "\n");
  EXPECT_THROW(read_recording(headless), std::runtime_error);
}

TEST(WorldRecording, ReplayingTheLogGivesTheSameWorldBitForBit) {
  // As sim_world gives commands (before the step from their time) and as --replay does.
  World live = two_robots(), replayed = two_robots();
  const std::vector<RecordedCommand> log = errands();
  std::size_t next_live = 0, next_replayed = 0;
  for (int step = 0; step < 1600; ++step) {
    for (; next_live < log.size() && log[next_live].time <= live.time(); ++next_live) apply(live, log[next_live]);
    for (; next_replayed < log.size() && log[next_replayed].time <= replayed.time(); ++next_replayed)
      apply(replayed, log[next_replayed]);
    live.step();
    replayed.step();
  }
  for (std::size_t i = 0; i < live.size(); ++i) {
    EXPECT_EQ(live.states()[i].pose.position, replayed.states()[i].pose.position);
    EXPECT_EQ(live.states()[i].energy_j, replayed.states()[i].energy_j);
  }
  EXPECT_TRUE(live.state({1, 0}).charging);  // the log did drive the robots
  EXPECT_LT((live.state({0, 0}).pose.position - place("Washroom1")).norm(), 0.5);
}

TEST(WorldIdle, AnIdleRobotLeavesAServicePointAndAWaitingOneStays) {
  World world(hospital(), er_ua().energy);
  const Eigen::Vector2d ward = place("GeneralWard1"), lab = place("Lab");
  world.add_robot({0, 0}, er_ua().robot_class(0), at(ward));
  world.add_robot({0, 1}, er_ua().robot_class(0), at(lab));
  world.hold({0, 0}, 1, /*idle=*/true);   // nothing to do
  world.hold({0, 1}, 1, /*idle=*/false);  // waiting there to serve
  for (int step = 0; step < 1200; ++step) world.step();  // 60 s
  const Eigen::Vector2d parked = world.state({0, 0}).pose.position;
  EXPECT_GT((parked - ward).norm(), world.params().parking_spacing_m) << "stayed on its service point";
  EXPECT_LT((world.state({0, 1}).pose.position - lab).norm(), 0.2) << "was moved off the place it serves";
  EXPECT_GE(world.stats().parked_off, 1u);
  // Sent on its way again, the parked robot drives from where it is to the path's start first.
  world.follow({0, 0}, test::path("GeneralWard1", "ICU"), 1.5, 2);
  for (int step = 0; step < 1200 && !world.state({0, 0}).done; ++step) world.step();
  EXPECT_TRUE(world.state({0, 0}).done);
  EXPECT_LT((world.state({0, 0}).pose.position - place("ICU")).norm(), 0.5);
}

}  // namespace
}  // namespace hmr::world
