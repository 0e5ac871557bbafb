// One robot or a few in the world: path following on the hospital floor, walls, energy metering
// against the planner's model, charging at docks, determinism.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hmr/energy.hpp"
#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/world/world.hpp"
#include "world_test_support.hpp"

namespace hmr::world {
namespace {

using test::at;
using test::er_ua;
using test::hospital;

// Every body clear of the walls (disc and centre cell) and apart from every other.
void expect_safe(const World& world) {
  const double r = world.params().body_radius_m;
  const std::vector<RobotState>& s = world.states();
  for (std::size_t i = 0; i < s.size(); ++i) {
    ASSERT_TRUE(world.map().grid().free(world.map().grid().cell_of(s[i].pose.position)))
        << s[i].id.str() << " in a wall cell at t=" << world.time();
    ASSERT_GE(world.walls().clearance(s[i].pose.position, r), r - 1e-9)
        << s[i].id.str() << " touches a wall at t=" << world.time();
    for (std::size_t j = i + 1; j < s.size(); ++j)
      ASSERT_GE((s[i].pose.position - s[j].pose.position).norm(), 2.0 * r - 1e-9)
          << s[i].id.str() << " and " << s[j].id.str() << " at t=" << world.time();
  }
}

// Steps until `id`'s command is done (true) or `limit_s` of simulated time passed (false).
bool run_until_done(World& world, RobotId id, double limit_s) {
  const Millis end = world.time() + seconds_to_millis(limit_s);
  while (world.time() < end) {
    world.step();
    expect_safe(world);
    if (::testing::Test::HasFatalFailure()) return false;
    if (world.state(id).done) return true;
  }
  return false;
}

double path_length(const std::vector<Eigen::Vector2d>& path) {
  double length = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) length += (path[i] - path[i - 1]).norm();
  return length;
}

TEST(WorldMotion, FollowsPathsBetweenNamedPointsWithoutTouchingWalls) {
  const Map& map = hospital();
  const std::vector<std::pair<std::string, std::string>> trips{
      {"Emergency", "GeneralWard3"}, {"Kitchen", "GeneralWard1"}, {"ICU", "Pharmacy"},
      {"Dock1", "Dock3"},            {"OperationTheatre", "Lab"}, {"StaffRoom", "Washroom2"},
  };
  for (const RobotClass& cls : er_ua().classes) {
    for (const auto& [from, to] : trips) {
      World world(map, er_ua().energy);
      const RobotId id{0, 0};
      const LocationId a = map.find(from), b = map.find(to);
      const std::vector<Eigen::Vector2d> path = map.path(a, b);
      // Facing away from the first segment: the robot must turn on the spot first.
      const Eigen::Vector2d first = path[1] - path[0];
      world.add_robot(id, cls, at(path.front(), std::atan2(-first.y(), -first.x())));
      world.follow(id, path, cls.speed_mps, 1);
      const double nominal = map.distances().meters(a, b) / cls.speed_mps;
      ASSERT_TRUE(run_until_done(world, id, 2.0 * nominal + 20.0)) << cls.name << " " << from << " -> " << to;
      const RobotState& s = world.state(id);
      EXPECT_LE((s.pose.position - path.back()).norm(), world.params().follower.arrival_tolerance_m);
      EXPECT_LE(s.speed_mps, world.params().follower.arrival_speed_mps);
      EXPECT_EQ(s.command_id, 1u);
      EXPECT_EQ(world.stats().emergency_stops, 0u) << "walls alone never need the final check";
      // Corners and the first turn cost time, but not much.
      EXPECT_LT(millis_to_seconds(world.time()), 1.5 * nominal + 6.0) << cls.name << " " << from << " -> " << to;
      // Lanes and corners change the distance a little: keeping right is longer round left turns.
      EXPECT_NEAR(s.driven_m, path_length(path), 0.12 * path_length(path)) << cls.name << " " << from << " -> " << to;
    }
  }
}

TEST(WorldMotion, ReplansWhenPushedOffItsPath) {
  // A path that runs straight through a wall: the robot cannot see its pursuit point, plans its
  // own way on the map and still gets there.
  const Map& map = hospital();
  World world(map, er_ua().energy);
  const RobotId id{1, 0};
  const Eigen::Vector2d start = map.location(map.find("Lab")).position;      // (20.5, 12.5)
  const Eigen::Vector2d goal = map.location(map.find("Radiology")).position;  // (31.5, 12.5)
  world.add_robot(id, er_ua().classes[1], at(start));
  world.follow(id, {start, goal}, 1.0, 7);
  ASSERT_TRUE(run_until_done(world, id, 120.0));
  EXPECT_LE((world.state(id).pose.position - goal).norm(), 0.15);
  EXPECT_GE(world.stats().replans, 1u);
}

TEST(WorldMotion, ARobotOutOfSightOfItsPathsStartDrivesFromWhereItIs) {
  // As in a live run: its agent thinks it at OperationTheatre, but the world parked it off in
  // GeneralWard2 since, and the agent sends OperationTheatre -> Washroom1. Back into the theatre
  // first would be some 7 m more than the way from the ward (a CL0 ran flat for less).
  const Map& map = hospital();
  World world(map, er_ua().energy);
  const RobotId id{1, 0};
  const LocationId theatre = map.find("OperationTheatre"), washroom = map.find("Washroom1");
  const Eigen::Vector2d ward = map.location(map.find("GeneralWard2")).position;
  const Eigen::Vector2d start = map.location(theatre).position, goal = map.location(washroom).position;
  ASSERT_FALSE(world.walls().segment_clear(ward, start, world.effective_radius() + 0.05));  // out of sight
  world.add_robot(id, er_ua().classes[1], at(ward));
  world.follow(id, map.path(theatre, washroom), 1.0, 3);
  const double direct = path_length(*map.plan(ward, goal));
  const double via_start = path_length(*map.plan(ward, start)) + path_length(map.path(theatre, washroom));
  ASSERT_GT(via_start, direct + 5.0);
  world.step();
  EXPECT_LT(world.state(id).remaining_m, direct + 2.0);  // its lane and corners: a little more
  ASSERT_TRUE(run_until_done(world, id, 180.0));
  EXPECT_LE((world.state(id).pose.position - goal).norm(), 0.15);
}

// A straight corridor 40 m long and 3 m wide, with a dock at the west end.
Map corridor_map() {
  std::string text = "hmr-map 1\nname corridor\nresolution 1.0\norigin 0 0\ngrid 42 5\n";
  text += std::string(42, '#') + "\n";
  for (int row = 0; row < 3; ++row) text += "#" + std::string(40, '.') + "#\n";
  text += std::string(42, '#') + "\nend\n";
  text += "dock West 1 2\nlocation A 3 2\nlocation B 38 2\n";
  return Map::from_text(text, "corridor");
}

TEST(WorldMotion, StraightDriveMetersThePlannersEnergy) {
  const Map map = corridor_map();
  const EnergyModel model(er_ua().energy);
  const LocationId a = map.find("A"), b = map.find("B");
  for (const RobotClass& cls : er_ua().classes) {
    for (const double load : {0.0, 0.5 * cls.capacity_kg}) {
      World world(map, er_ua().energy);
      const RobotId id{0, 1};
      world.add_robot(id, cls, at(map.location(a).position));
      world.set_load(id, load);
      world.follow(id, map.path(a, b), cls.speed_mps, 1);
      ASSERT_TRUE(run_until_done(world, id, 120.0));
      const RobotState& s = world.state(id);
      const double planned = model.travel_energy(cls, map.distances().meters(a, b), load);  // 35 m
      EXPECT_NEAR(s.energy_used_j, planned, 0.02 * planned) << cls.name << " load " << load;
      EXPECT_NEAR(s.energy_j, cls.initial_energy_j - s.energy_used_j, 1e-9);
      EXPECT_DOUBLE_EQ(s.load_kg, load);
      // The planner's physics for the distance actually driven: at least one start's kinetic
      // energy plus the friction, and only the little speed changes (into the lane, at the
      // goal) on top.
      const double lower = model.travel_energy(cls, s.driven_m, load);
      EXPECT_GE(s.energy_used_j, lower - 1e-9);
      EXPECT_LE(s.energy_used_j, 1.01 * lower);
    }
  }
}

TEST(WorldMotion, EmptyBatteryStopsTheRobot) {
  const Map map = corridor_map();
  const RobotClass& cls = er_ua().classes[0];
  World world(map, er_ua().energy);
  const RobotId id{0, 0};
  // 300 J: ½·90·1.5² = 101 J to start, then 17.7 J/m: about 11 m.
  world.add_robot(id, cls, at(map.location(map.find("A")).position), 300.0);
  world.follow(id, map.path(map.find("A"), map.find("B")), cls.speed_mps, 1);
  for (int k = 0; k < 1200; ++k) world.step();
  const RobotState& s = world.state(id);
  EXPECT_FALSE(s.done);
  EXPECT_EQ(s.energy_j, 0.0);
  EXPECT_EQ(s.speed_mps, 0.0);
  EXPECT_NEAR(s.driven_m, 11.25 + 1.5 * 1.5 / (2 * 2.0), 0.3);  // then it brakes to a stop
}

TEST(WorldMotion, ChargingRestoresFullEnergyAfterTheChargingTime) {
  const Map& map = hospital();
  const EnergyModel model(er_ua().energy);
  const RobotClass& cls = er_ua().classes[0];
  World world(map, er_ua().energy);
  const RobotId id{0, 3};
  const LocationId from = map.find("ICU"), dock = map.find("Dock1");
  world.add_robot(id, cls, at(map.location(from).position), 1000.0);
  world.charge(id, map.path(from, dock), 5);
  // Drive there: the charge starts on arrival at the dock's first slot.
  while (!world.state(id).charging) {
    world.step();
    ASSERT_LT(world.time(), 60000);
  }
  const Millis started = world.time();
  const double arrived_with = world.state(id).energy_j;
  EXPECT_LT(arrived_with, 1000.0);
  EXPECT_LE((world.state(id).pose.position - world.parking_slots(dock).front()).norm(), 0.15);
  // Linear towards full over the charging time: halfway, halfway there.
  while (world.time() < started + model.charging_time() / 2) world.step();
  EXPECT_NEAR(world.state(id).energy_j, arrived_with + 0.5 * (cls.initial_energy_j - arrived_with),
              0.01 * cls.initial_energy_j);
  EXPECT_FALSE(world.state(id).done);
  while (world.time() < started + model.charging_time()) world.step();
  EXPECT_DOUBLE_EQ(world.state(id).energy_j, cls.initial_energy_j);
  EXPECT_TRUE(world.state(id).done);
  EXPECT_FALSE(world.state(id).charging);
  EXPECT_EQ(world.state(id).command_id, 5u);
}

TEST(WorldMotion, SeveralRobotsChargeAtOneDockOnTheirOwnSlots) {
  // Seven robots charge at Dock2 at once: the first five to ask get its five slots, the other two
  // wait for one where they are, or pulled over nearby (the dock's connector is the busiest way
  // across the floor: robots charging beside the slots blocked it). Charged, the first five stay
  // on their slots until the waiting robots want them, then move off to parking places; the two
  // charge there in turn. All charge fully; nobody touches.
  const Map& map = hospital();
  const EnergyModel model(er_ua().energy);
  World world(map, er_ua().energy);
  const LocationId dock = map.find("Dock2");
  const std::vector<Eigen::Vector2d>& slots = world.parking_slots(dock);
  ASSERT_EQ(slots.size(), 5u);
  const std::vector<std::string> from{"Lab", "Sterilisation", "Radiology", "OperationTheatre", "Washroom1", "ICU", "Pharmacy"};
  std::vector<RobotId> ids;
  for (std::size_t i = 0; i < from.size(); ++i) {
    const RobotClass& cls = er_ua().classes[i % 4];
    const RobotId id{static_cast<int>(i % 4), static_cast<int>(i)};
    world.add_robot(id, cls, at(map.location(map.find(from[i])).position), 0.25 * cls.initial_energy_j);
    world.charge(id, map.path(map.find(from[i]), dock), 1);
    EXPECT_EQ(world.state(id).waiting_for_slot, i >= slots.size()) << id.str();
    ids.push_back(id);
  }
  const Millis limit = seconds_to_millis(240.0) + 2 * model.charging_time();
  bool all_done = false;
  std::vector<double> charged(ids.size(), -1.0);  // the energy when done
  while (!all_done && world.time() < limit) {
    world.step();
    expect_safe(world);
    ASSERT_FALSE(HasFatalFailure());
    all_done = true;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const RobotState& s = world.state(ids[i]);
      all_done = all_done && s.done;
      if (s.done && charged[i] < 0.0) charged[i] = s.energy_j;
      if (s.waiting_for_slot) {  // where it was sent from, or pulled over near it: not at the dock
        ASSERT_LT((s.pose.position - map.location(map.find(from[i])).position).norm(),
                  world.params().pull_over_range_m) << ids[i].str();
        for (const Eigen::Vector2d& q : slots) ASSERT_GT((s.pose.position - q).norm(), 3.0) << ids[i].str();
      }
    }
  }
  ASSERT_TRUE(all_done);
  EXPECT_EQ(world.stats().slot_waits, 2u);
  int moved_off = 0;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const RobotState& s = world.state(ids[i]);
    EXPECT_DOUBLE_EQ(charged[i], er_ua().classes[i % 4].initial_energy_j) << ids[i].str();
    double nearest = 1e9;
    for (const Eigen::Vector2d& q : slots) nearest = std::min(nearest, (q - s.pose.position).norm());
    if (nearest < 0.2) continue;  // still on its slot
    EXPECT_LT(i, slots.size()) << ids[i].str() << " charged off the slots";
    // A parking place: off the lanes, far from the dock's connector.
    EXPECT_GE(world.walls().clearance(s.pose.position, 2.0), world.params().slots.min_clearance_m - 0.1) << ids[i].str();
    ++moved_off;
  }
  EXPECT_EQ(moved_off, 2);  // for the two that waited
}

TEST(WorldMotion, ARobotWaitingForASlotParksOnlyWhereItCanDriveBackFrom) {
  // Dock2's five slots are taken; two more robots wait for one on ways by their rooms. The one
  // with a full battery pulls over to a parking place; the one with 300 J stays where it stands:
  // there and back would cost more than half of it (a CL0 with 355 J, parked 10 m away, ran flat
  // driving back to its slot and blocked the dock).
  const Map& map = hospital();
  World world(map, er_ua().energy);
  const LocationId dock = map.find("Dock2");
  const RobotClass& cls = er_ua().classes[0];
  const std::vector<std::string> on_slots{"Lab", "Sterilisation", "Radiology", "OperationTheatre", "Washroom1"};
  for (std::size_t i = 0; i < on_slots.size(); ++i) {
    const RobotId id{0, static_cast<int>(i)};
    world.add_robot(id, cls, at(map.location(map.find(on_slots[i])).position), 0.25 * cls.initial_energy_j);
    world.charge(id, map.path(map.find(on_slots[i]), dock), 1);
  }
  const RobotId full{0, 5}, low{0, 6};
  const Eigen::Vector2d full_from = map.location(map.find("ICU")).position;
  const Eigen::Vector2d low_from = map.location(map.find("Pharmacy")).position;
  world.add_robot(full, cls, at(full_from), cls.initial_energy_j);
  world.add_robot(low, cls, at(low_from), 300.0);
  world.charge(full, map.path(map.find("ICU"), dock), 1);
  world.charge(low, map.path(map.find("Pharmacy"), dock), 1);
  ASSERT_TRUE(world.state(full).waiting_for_slot);
  ASSERT_TRUE(world.state(low).waiting_for_slot);
  while (world.time() < seconds_to_millis(90.0)) world.step();
  ASSERT_TRUE(world.state(full).waiting_for_slot);
  ASSERT_TRUE(world.state(low).waiting_for_slot);
  EXPECT_GT((world.state(full).pose.position - full_from).norm(), 1.0);
  EXPECT_LT((world.state(low).pose.position - low_from).norm(), 0.5);
  EXPECT_GT(world.state(low).energy_j, 250.0);
}

TEST(WorldMotion, ARobotStayingOnItsSlotKeepsItTaken) {
  // Charged, a robot told to hold stays on its slot (an idle robot does, in the live fleet): the
  // next robot to charge there gets another slot, and both are done. (The slot used to be given
  // up with the command: the next robot was sent onto the parked one, and got there only by
  // pushing it off; in a crowded dock it never did.)
  const Map& map = hospital();
  World world(map, er_ua().energy);
  const LocationId dock = map.find("Dock2");
  const RobotId a{0, 0}, b{0, 1};
  world.add_robot(a, er_ua().classes[0], at(map.location(map.find("Lab")).position));
  world.add_robot(b, er_ua().classes[0], at(map.location(map.find("Radiology")).position));
  world.charge(a, map.path(map.find("Lab"), dock), 1, 20000);
  ASSERT_TRUE(run_until_done(world, a, 120.0));
  world.hold(a, 2);
  const Eigen::Vector2d parked = world.state(a).pose.position;
  world.charge(b, map.path(map.find("Radiology"), dock), 1, 20000);
  ASSERT_TRUE(run_until_done(world, b, 120.0));
  EXPECT_LT((world.state(a).pose.position - parked).norm(), 0.1);
  EXPECT_GT((world.state(b).pose.position - parked).norm(), 0.8);
}

TEST(WorldMotion, ParkingSlotsLeaveTheLanesFree) {
  const Map& map = hospital();
  World world(map, er_ua().energy);
  const double lanes = world.params().lanes.clearance_m + 2.0 * world.effective_radius();
  for (LocationId dock : map.distances().docks()) {
    const std::vector<Eigen::Vector2d>& slots = world.parking_slots(dock);
    ASSERT_EQ(slots.size(), 5u) << map.location(dock).name;
    for (std::size_t i = 0; i < slots.size(); ++i) {
      // In the 3 m connectors where the docks stand: on the centre line, clear of both lanes.
      EXPECT_GE(world.walls().clearance(slots[i], 2.0), lanes - 1e-9);
      EXPECT_LT((slots[i] - map.location(dock).position).norm(), 3.5);
      for (std::size_t j = i + 1; j < slots.size(); ++j)
        EXPECT_GE((slots[i] - slots[j]).norm(), 2.0 * world.effective_radius());
    }
  }
}

TEST(WorldMotion, CommandsAreValidated) {
  const Map& map = hospital();
  World world(map, er_ua().energy);
  const RobotClass& cls = er_ua().classes[0];
  const Eigen::Vector2d lab = map.location(map.find("Lab")).position;
  world.add_robot({0, 0}, cls, at(lab));
  EXPECT_THROW(world.add_robot({0, 0}, cls, at(lab + Eigen::Vector2d(2, 0))), std::invalid_argument);
  EXPECT_THROW(world.add_robot({0, 1}, cls, at(lab + Eigen::Vector2d(0.5, 0))), std::invalid_argument);
  EXPECT_THROW(world.add_robot({0, 2}, cls, at({0.5, 0.5})), std::invalid_argument);  // a wall cell
  EXPECT_THROW(world.add_robot({0, 3}, cls, at({1.2, 1.5})), std::invalid_argument);  // touching one
  EXPECT_THROW(world.hold({3, 3}, 1), std::out_of_range);
  EXPECT_THROW(world.charge({0, 0}, {lab}, 1), std::invalid_argument);  // Lab is no dock
  world.follow({0, 0}, {}, 1.0, 9);
  EXPECT_TRUE(world.state({0, 0}).done);
  EXPECT_EQ(world.state({0, 0}).command_id, 9u);
}

TEST(WorldMotion, SameInputsGiveTheSameStates) {
  const Map& map = hospital();
  const auto run = [&] {
    World world(map, er_ua().energy);
    const std::vector<std::string> names{"Emergency", "Kitchen", "GeneralWard1", "GeneralWard3", "ICU", "Store"};
    for (std::size_t i = 0; i < names.size(); ++i) {
      const RobotId id{static_cast<int>(i % 4), static_cast<int>(i)};
      const LocationId from = map.find(names[i]), to = map.find(names[(i + 3) % names.size()]);
      world.add_robot(id, er_ua().classes[i % 4], at(map.location(from).position, 0.1 * static_cast<double>(i)));
      world.follow(id, map.path(from, to), 2.0, i);
    }
    for (int k = 0; k < 1200; ++k) world.step();
    return world.states();
  };
  const std::vector<RobotState> a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].pose.position, b[i].pose.position);
    EXPECT_EQ(a[i].pose.yaw, b[i].pose.yaw);
    EXPECT_EQ(a[i].energy_j, b[i].energy_j);
    EXPECT_EQ(a[i].done, b[i].done);
  }
}

}  // namespace
}  // namespace hmr::world
