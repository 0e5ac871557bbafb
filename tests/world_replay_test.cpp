// sim_world's stall reports (stall_watch.hpp) and its replay of a command log (replay.hpp).
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "hmr/world/replay.hpp"
#include "hmr/world/stall_watch.hpp"
#include "world_test_support.hpp"

namespace hmr::world {
namespace {

using test::at;
using test::er_ua;
using test::hospital;
using test::path;
using test::place;

// A log written to a temporary file, read back whole.
class Log {
 public:
  Log() : file_(std::tmpfile()) {}
  ~Log() { std::fclose(file_); }
  std::FILE* file() const { return file_; }
  std::string text() const {
    std::fflush(file_);
    std::rewind(file_);
    std::string text;
    for (int c; (c = std::fgetc(file_)) != EOF;) text.push_back(static_cast<char>(c));
    return text;
  }

 private:
  std::FILE* file_;
};

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(WorldStallWatch, ReportsARobotThatGetsNoCloserOncePerCommandWithItsNeighbours) {
  World world(hospital(), er_ua().energy);
  // The batteries of R0_0 and of R0_1 next to it are flat: they cannot move. R0_2 drives on.
  world.add_robot({0, 0}, er_ua().robot_class(0), at(place("Lab")), 0.0);
  world.add_robot({0, 1}, er_ua().robot_class(0), at(place("Lab") + Eigen::Vector2d(0.0, 1.0)), 0.0);
  world.add_robot({0, 2}, er_ua().robot_class(0), at(place("Emergency")));
  world.follow({0, 0}, path("Lab", "ICU"), 1.5, 7);
  world.follow({0, 2}, path("Emergency", "GeneralWard3"), 1.5, 1);
  Log log;
  StallWatch watch(5000, log.file());
  for (int step = 0; step < 400; ++step) {  // 20 s
    world.step();
    watch.check(world);
  }
  EXPECT_EQ(watch.stalls(), 1u);
  const std::string text = log.text();
  EXPECT_EQ(count(text, "\n"), 1u) << text;
  EXPECT_EQ(text.rfind("sim_world: t=5.", 0), 0u) << text;
  EXPECT_NE(text.find(" s R0_0 has not got closer to its goal for 5 s: command 7 (follow, "), std::string::npos) << text;
  EXPECT_NE(text.find("within 2 m: R0_1 ("), std::string::npos) << text;
  EXPECT_EQ(text.find("R0_2 has not"), std::string::npos) << text;

  world.follow({0, 0}, path("Lab", "Pharmacy"), 1.5, 8);  // a new command: watched afresh
  for (int step = 0; step < 200; ++step) {
    world.step();
    watch.check(world);
  }
  EXPECT_EQ(watch.stalls(), 2u);
  EXPECT_NE(log.text().find("command 8 (follow, "), std::string::npos);
}

TEST(WorldStallWatch, HoldingAndWaitingForASlotAreNoStalls) {
  World world(hospital(), er_ua().energy);
  // Seven robots sent to charge at a dock of five slots: two wait, for much longer than `after`.
  const Eigen::Vector2d dock = place("Dock2");
  const auto starts = world.start_positions(dock, 8);
  for (int k = 0; k < 7; ++k) {
    world.add_robot({0, k}, er_ua().robot_class(0), at(starts[static_cast<std::size_t>(k)]));
    world.charge({0, k}, {dock}, 1);
  }
  world.add_robot({1, 0}, er_ua().robot_class(1), at(starts[7]), 0.0);  // flat, and holding
  world.hold({1, 0}, 1);
  Log log;
  StallWatch watch(10000, log.file());
  std::size_t waiting = 0;
  for (int step = 0; step < 1200; ++step) {  // 60 s
    world.step();
    watch.check(world);
    for (const RobotState& s : world.states()) waiting += s.waiting_for_slot ? 1 : 0;
  }
  EXPECT_GT(waiting, 2u * 1000u) << "two robots waited most of the minute";
  EXPECT_EQ(watch.stalls(), 0u);
  EXPECT_EQ(log.text(), "");
}

// A log as sim_world --record writes it, its files named relative to its own folder.
Recording errands() {
  Recording rec;
  rec.header = {"config/fleet-er-ua.json", "maps/hospital.map", 50, 1};
  const RobotClass& cl0 = er_ua().robot_class(0);
  rec.commands = {
      {1000, {0, 0}, CommandKind::follow, 1, path(cl0.start_dock.c_str(), "Lab"), 1.5, 0.0, std::nullopt},
      {2000, {0, 5}, CommandKind::hold, 1, {}, 1.5, 0.0, std::nullopt},  // no body: robots_per_class is 1
  };
  return rec;
}

TEST(WorldReplay, ReplaysTheLogFromItsFolderAndLogsWhatItDid) {
  Log log;
  const ReplayOptions options{60.0, 60000, "R0_0"};
  const ReplayOutcome outcome = replay(errands(), HMR_DATA_DIR "/run.world.jsonl", options, log.file());
  EXPECT_EQ(outcome.end, 62050);  // the step from the end time is taken too
  EXPECT_EQ(outcome.stalls, 0u);
  EXPECT_EQ(outcome.unfinished, 0u);
  const std::string text = log.text();
  EXPECT_EQ(text.rfind("sim_world: replaying 2 commands to " HMR_DATA_DIR "/run.world.jsonl for 4 robots until t=62.0 s\n", 0), 0u)
      << text;
  EXPECT_NE(text.find("sim_world: command for R0_5 refused: world: unknown robot R0_5\n"), std::string::npos) << text;
  EXPECT_EQ(count(text, "  t="), 62u) << "one watched state a simulated second";
  EXPECT_NE(text.find("  t=62.0 R0_0 at "), std::string::npos) << text;
  EXPECT_EQ(count(text, "R1_0 at"), 0u);
  EXPECT_NE(text.find("command 1 follow done, 0.0 m left"), std::string::npos) << "R0_0 got to the Lab";
  EXPECT_NE(text.find("sim_world: replay over at t=62.0 s: 0 stalls, 0 commands unfinished, "), std::string::npos) << text;
}

TEST(WorldReplay, AStallingLogIsCounted) {
  Recording rec = errands();
  rec.commands.resize(1);
  Log log;
  const ReplayOutcome outcome = replay(rec, HMR_DATA_DIR "/run.world.jsonl", {60.0, 50, ""}, log.file());
  EXPECT_EQ(outcome.stalls, 1u) << "no robot drives half a metre in 50 ms: one report for the one command";
  EXPECT_EQ(count(log.text(), "has not got closer to its goal"), outcome.stalls);
}

}  // namespace
}  // namespace hmr::world
