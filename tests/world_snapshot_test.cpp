// The world's state for a restart (snapshot.hpp): written, read back and restored, a world
// resumes at its time with its bodies where they stood.
#include "hmr/world/snapshot.hpp"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "world_test_support.hpp"

namespace hmr::world {
namespace {

using test::er_ua;
using test::hospital;

// The fleet's first robot of each class, driven for a while so that nothing is where it started.
World driven_world() {
  World world(hospital(), er_ua().energy);
  add_fleet(world, er_ua(), 1);
  std::uint64_t id = 1;
  for (const RobotState& s : world.states()) {
    world.set_load(s.id, 2.0 * static_cast<double>(s.id.cls));
    world.follow(s.id, test::path(er_ua().robot_class(s.id.cls).start_dock.c_str(), "Pharmacy"), 2.0, id++);
  }
  for (int i = 0; i < 200; ++i) world.step();
  return world;
}

TEST(WorldSnapshot, ARestoredWorldResumesAtItsTimeWithItsBodiesWhereTheyStood) {
  const World before = driven_world();
  const WorldSnapshot written = snapshot(before);
  const WorldSnapshot read = snapshot_from_json(to_json(written));
  World after(hospital(), er_ua().energy);
  restore(after, er_ua(), read, 1);
  EXPECT_EQ(after.time(), before.time());
  ASSERT_EQ(after.size(), before.size());
  for (const RobotState& b : before.states()) {
    const RobotState& a = after.state(b.id);
    EXPECT_NEAR((a.pose.position - b.pose.position).norm(), 0.0, 1e-9) << b.id.str();
    EXPECT_NEAR(a.pose.yaw, b.pose.yaw, 1e-9) << b.id.str();
    EXPECT_NEAR(a.energy_j, b.energy_j, 1e-9) << b.id.str();
    EXPECT_NEAR(a.load_kg, b.load_kg, 1e-9) << b.id.str();
    EXPECT_EQ(a.command, CommandKind::hold) << "holding until its agent's command comes";
  }
  after.step();
  EXPECT_EQ(after.time(), before.time() + after.params().step_ms);
}

TEST(WorldSnapshot, ARobotTheSnapshotLacksStartsOnItsDock) {
  WorldSnapshot partial = snapshot(driven_world());
  const RobotId missing = partial.bodies.back().robot;
  partial.bodies.pop_back();
  World restored(hospital(), er_ua().energy);
  restore(restored, er_ua(), partial, 1);
  World fresh(hospital(), er_ua().energy);
  add_fleet(fresh, er_ua(), 1);
  EXPECT_LT((restored.state(missing).pose.position - fresh.state(missing).pose.position).norm(), 3.0);
}

TEST(WorldSnapshot, AWorldResumesOnlyBeforeItsFirstStep) {
  World world = driven_world();
  EXPECT_THROW(world.resume_at(1000), std::logic_error);
}

TEST(WorldSnapshot, AFileIsReplacedWholeAndAnAbsentOneIsNoSnapshot) {
  const auto dir = std::filesystem::temp_directory_path() / "hmr_world_snapshot_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "state.json").string();
  EXPECT_FALSE(read_snapshot(path).has_value());
  const WorldSnapshot s = snapshot(driven_world());
  write_snapshot(path, s);
  write_snapshot(path, s);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  const auto back = read_snapshot(path);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->time, s.time);
  EXPECT_EQ(back->bodies.size(), s.bodies.size());
  std::ofstream(path) << "{\"format\": 1, \"time_ms\": 5}";
  try {
    read_snapshot(path);
    FAIL() << "a snapshot without bodies was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bodies"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(WorldSnapshot, NumbersThatAreNotAndUnknownRobotsAreRefused) {
  EXPECT_THROW(snapshot_from_json(R"({"format":1,"time_ms":5,"bodies":[{"robot":"R0_0","x":1e999,"y":1,"yaw":0,"energy_j":1,"load_kg":0}]})"),
               std::runtime_error);
  EXPECT_THROW(snapshot_from_json(R"({"format":1,"time_ms":5,"bodies":[{"robot":"robot7","x":1,"y":1,"yaw":0,"energy_j":1,"load_kg":0}]})"),
               std::runtime_error);
  EXPECT_THROW(snapshot_from_json(R"({"format":2,"time_ms":5,"bodies":[]})"), std::runtime_error);
  EXPECT_THROW(snapshot_from_json("not json"), std::runtime_error);
}

}  // namespace
}  // namespace hmr::world
