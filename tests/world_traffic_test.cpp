// Many robots: passing in a 2 m corridor, swapping through junctions, and the paper's 80-robot
// fleet criss-crossing the hospital. Every step: no two bodies closer than two radii, no body
// touching a wall; every robot gets where it is sent.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/world/world.hpp"
#include "world_test_support.hpp"

namespace hmr::world {
namespace {

using test::at;
using test::er_ua;
using test::hospital;

// The smallest gap seen between bodies and between a body and a wall, over every step.
struct Safety {
  double min_pair = 1e9;
  double min_wall = 1e9;

  void check(const World& world) {
    const double r = world.params().body_radius_m;
    const std::vector<RobotState>& s = world.states();
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Eigen::Vector2d& p = s[i].pose.position;
      ASSERT_TRUE(world.map().grid().free(world.map().grid().cell_of(p))) << s[i].id.str() << " in a wall cell";
      min_wall = std::min(min_wall, world.walls().clearance(p, 1.0));
      for (std::size_t j = i + 1; j < s.size(); ++j)
        min_pair = std::min(min_pair, (p - s[j].pose.position).norm());
    }
    ASSERT_GE(min_wall, r - 1e-9) << "a body touched a wall at t=" << world.time();
    ASSERT_GE(min_pair, 2.0 * r - 1e-9) << "two bodies touched at t=" << world.time();
  }
};

// Runs until every robot's command is done; false after `limit_s`.
bool run_all(World& world, Safety& safety, double limit_s) {
  const Millis end = world.time() + seconds_to_millis(limit_s);
  while (world.time() < end) {
    world.step();
    safety.check(world);
    if (::testing::Test::HasFatalFailure()) return false;
    if (std::all_of(world.states().begin(), world.states().end(), [](const RobotState& s) { return s.done; }))
      return true;
  }
  return false;
}

void report(const char* what, const World& world, const Safety& safety) {
  const WorldStats& s = world.stats();
  const auto n = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::printf("[%s] %.1f s simulated; closest bodies %.3f m, closest wall %.3f m; held back %llu, "
              "LP fallbacks %llu of %llu, give-ways %llu, replans %llu, detours %llu, crowded arrivals %llu\n",
              what, millis_to_seconds(world.time()), safety.min_pair, safety.min_wall, n(s.emergency_stops),
              n(s.lp_fallbacks), n(s.steps * world.size()), n(s.give_ways), n(s.replans), n(s.detours),
              n(s.crowded_arrivals));
}

// A corridor 2 m wide and 30 m long, closed at both ends: no room to step aside anywhere.
Map narrow_corridor() {
  std::string text = "hmr-map 1\nname narrow\nresolution 1.0\norigin 0 0\ngrid 32 4\n";
  text += std::string(32, '#') + "\n";
  for (int row = 0; row < 2; ++row) text += "#" + std::string(30, '.') + "#\n";
  text += std::string(32, '#') + "\nend\ndock West 1 1\nlocation East 30 1\n";
  return Map::from_text(text, "narrow");
}

TEST(WorldTraffic, HeadOnInANarrowCorridorPass) {
  // Exactly head-on along the corridor's centre line, for every pair of class speeds.
  const Map map = narrow_corridor();
  for (std::size_t a = 0; a < 4; ++a)
    for (std::size_t b = a; b < 4; ++b) {
      World world(map, er_ua().energy);
      const Eigen::Vector2d west(3.0, 2.0), east(29.0, 2.0);
      world.add_robot({0, 0}, er_ua().classes[a], at(west, 0.0));
      world.add_robot({1, 0}, er_ua().classes[b], at(east, std::numbers::pi));
      world.follow({0, 0}, {west, east}, 2.0, 1);
      world.follow({1, 0}, {east, west}, 2.0, 1);
      Safety safety;
      const double nominal = 26.0 / std::min(er_ua().classes[a].speed_mps, er_ua().classes[b].speed_mps);
      ASSERT_TRUE(run_all(world, safety, 1.5 * nominal + 20.0)) << a << " vs " << b;
      EXPECT_LE((world.state({0, 0}).pose.position - east).norm(), 0.15);
      EXPECT_LE((world.state({1, 0}).pose.position - west).norm(), 0.15);
      if (a == 0 && b == 0) report("corridor, 1.5 vs 1.5 m/s", world, safety);
    }
}

// A CL0 (1.5 m/s) 2 m behind a CL3 (0.5 m/s), both sent east along the 2 m corridor; with
// `oncoming`, a CL0 comes the other way from 9 m ahead, in the lane a pass would take. The time
// the CL0 took to the east end; `faced` is the least distance ahead at which the CL0 had the
// oncoming robot in front of it while in the passing lane (infinite: never).
double east_behind_a_slower_robot(const WorldParams& params, bool oncoming, WorldStats& stats, double& faced) {
  World world(narrow_corridor(), er_ua().energy, params);
  const Eigen::Vector2d slow_from(5.0, 1.5), fast_from(3.0, 1.5), east(29.0, 1.5);
  world.add_robot({3, 0}, er_ua().classes[3], at(slow_from));
  world.add_robot({0, 0}, er_ua().classes[0], at(fast_from));
  world.follow({3, 0}, {slow_from, east}, 2.0, 1);
  world.follow({0, 0}, {fast_from, east}, 2.0, 1);
  if (oncoming) {
    const Eigen::Vector2d from(14.0, 2.5), west(2.0, 2.5);
    world.add_robot({0, 1}, er_ua().classes[0], at(from, std::numbers::pi));
    world.follow({0, 1}, {from, west}, 2.0, 1);
  }
  Safety safety;
  double fast_done_s = -1.0;
  while (world.time() < seconds_to_millis(120.0)) {
    world.step();
    safety.check(world);
    if (::testing::Test::HasFatalFailure()) return -1.0;
    if (fast_done_s < 0.0 && world.state({0, 0}).done) fast_done_s = millis_to_seconds(world.time());
    const Eigen::Vector2d fast = world.state({0, 0}).pose.position;
    if (oncoming && fast.y() > 2.1) {
      const double ahead = world.state({0, 1}).pose.position.x() - fast.x();
      if (ahead > 0.0) faced = std::min(faced, ahead);
    }
    if (std::all_of(world.states().begin(), world.states().end(), [](const RobotState& s) { return s.done; })) break;
  }
  EXPECT_TRUE(std::all_of(world.states().begin(), world.states().end(), [](const RobotState& s) { return s.done; }));
  stats = world.stats();
  return fast_done_s;
}

TEST(WorldTraffic, AFasterRobotOvertakesASlowerOneWhereTheCorridorIsClear) {
  WorldParams no_overtaking;
  no_overtaking.pass_offset_m = 0.0;
  WorldStats stats;
  double faced = std::numeric_limits<double>::infinity();
  const double behind_s = east_behind_a_slower_robot(no_overtaking, false, stats, faced);
  EXPECT_EQ(stats.passes, 0u);
  const double passing_s = east_behind_a_slower_robot(WorldParams{}, false, stats, faced);
  EXPECT_GE(stats.passes, 1u);
  // Held behind, the CL0 takes the CL3's 24 m at 0.5 m/s; passing, little more than 26 m at 1.5.
  EXPECT_GT(behind_s, 45.0);
  EXPECT_LT(passing_s, 30.0);
  std::printf("[overtaking] CL0 behind a CL3 over 26 m of a 2 m corridor: %.1f s held behind, %.1f s passing\n",
              behind_s, passing_s);
}

TEST(WorldTraffic, NobodyOvertakesIntoOncomingTraffic) {
  WorldStats stats;
  double faced = std::numeric_limits<double>::infinity();
  const double s = east_behind_a_slower_robot(WorldParams{}, true, stats, faced);
  EXPECT_GT(s, 0.0);  // and every step kept the bodies apart (Safety)
  // The oncoming CL0 is in the passing lane from the start: the pass waits until it has gone by,
  // then the CL0 still passes.
  EXPECT_EQ(faced, std::numeric_limits<double>::infinity()) << "in the passing lane facing it " << faced << " m ahead";
  EXPECT_GE(stats.passes, 1u);
  EXPECT_LT(s, 45.0);
  std::printf("[overtaking] with a robot coming the other way: %.1f s, %llu passes, %llu held back\n", s,
              static_cast<unsigned long long>(stats.passes), static_cast<unsigned long long>(stats.emergency_stops));
}

TEST(WorldTraffic, ConvoysMeetInTheHospitalCorridor) {
  // Three robots each way along the south corridor, on the planner's paths.
  const Map& map = hospital();
  World world(map, er_ua().energy);
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector2d w(5.5 + 1.5 * k, 7.5 + (k % 2)), e(46.5 - 1.5 * k, 8.5 - (k % 2));
    world.add_robot({0, k}, er_ua().classes[static_cast<std::size_t>(k)], at(w));
    world.add_robot({1, k}, er_ua().classes[static_cast<std::size_t>(k + 1)], at(e, std::numbers::pi));
    world.follow({0, k}, *map.plan(w, e), 2.0, 1);
    world.follow({1, k}, *map.plan(e, w), 2.0, 1);
  }
  Safety safety;
  ASSERT_TRUE(run_all(world, safety, 150.0));
  report("hospital corridor, 3 + 3", world, safety);
}

// Two 2 m corridors crossing: arms 8 m long.
Map crossing() {
  std::vector<std::string> rows(20, std::string(20, '#'));
  for (int i = 1; i < 19; ++i) {
    rows[9][static_cast<std::size_t>(i)] = rows[10][static_cast<std::size_t>(i)] = '.';
    rows[static_cast<std::size_t>(i)][9] = rows[static_cast<std::size_t>(i)][10] = '.';
  }
  std::string text = "hmr-map 1\nname crossing\nresolution 1.0\norigin 0 0\ngrid 20 20\n";
  for (const std::string& r : rows) text += r + "\n";
  text += "end\ndock Centre 9 9\n";
  return Map::from_text(text, "crossing");
}

void swap_through(const Map& map, const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& trips,
                  const char* name) {
  World world(map, er_ua().energy);
  for (std::size_t i = 0; i < trips.size(); ++i) {
    const auto& [from, to] = trips[i];
    const Eigen::Vector2d d = to - from;
    const RobotId id{static_cast<int>(i), 0};
    world.add_robot(id, er_ua().classes[i % 4], at(from, std::atan2(d.y(), d.x())));
    world.follow(id, *map.plan(from, to), 2.0, 1);
  }
  Safety safety;
  ASSERT_TRUE(run_all(world, safety, 120.0)) << name;
  for (std::size_t i = 0; i < trips.size(); ++i)
    EXPECT_LE((world.state({static_cast<int>(i), 0}).pose.position - trips[i].second).norm(), 2.0);
  report(name, world, safety);
}

TEST(WorldTraffic, FourRobotsSwapThroughACrossing) {
  const Map map = crossing();
  const Eigen::Vector2d n(10.0, 17.0), s(10.0, 3.0), w(3.0, 10.0), e(17.0, 10.0);
  swap_through(map, {{n, s}, {s, n}, {w, e}, {e, w}}, "crossing 2 m, 4 robots");
}

// Two rooms 5 m x 5 m joined by a door 1.5 m wide and 1 m deep: two robots cannot pass in it
// without one holding back. Two CL1 robots 4.5 m from the door on either side drive through it at
// once, one way each, robot `urgent` (0 or 1; else neither) urgent; the time each takes.
std::vector<double> door_times(int urgent) {
  std::vector<std::string> rows(12, std::string(24, '#'));
  for (std::size_t y = 1; y <= 10; ++y)
    for (std::size_t x = 1; x <= 22; ++x)
      if (x <= 10 || x >= 13 || (y >= 5 && y <= 7)) rows[y][x] = '.';
  std::string text = "hmr-map 1\nname door\nresolution 0.5\norigin 0 0\ngrid 24 12\n";
  for (auto it = rows.rbegin(); it != rows.rend(); ++it) text += *it + "\n";
  text += "end\ndock West 1 3\n";
  const Map map = Map::from_text(text, "door");
  const Eigen::Vector2d west(1.5, 3.0), east(10.5, 3.0);
  const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> trips{{west, east}, {east, west}};
  World world(map, er_ua().energy);
  for (std::size_t i = 0; i < trips.size(); ++i) {
    const auto& [from, to] = trips[i];
    const RobotId id{1, static_cast<int>(i)};
    world.add_robot(id, er_ua().classes[1], at(from, i == 0 ? 0.0 : std::numbers::pi));
    world.follow(id, *map.plan(from, to), 2.0, 1, static_cast<int>(i) == urgent);
  }
  std::vector<double> times(trips.size(), -1.0);
  Safety safety;
  while (world.time() < seconds_to_millis(120.0) && std::count(times.begin(), times.end(), -1.0) > 0) {
    world.step();
    safety.check(world);
    if (::testing::Test::HasFatalFailure()) return times;
    for (std::size_t i = 0; i < trips.size(); ++i)
      if (times[i] < 0.0 && world.states()[i].done) times[i] = millis_to_seconds(world.time());
  }
  return times;
}

TEST(WorldTraffic, AnUrgentRobotGoesThroughADoorFirst) {
  for (const int urgent : {-1, 0, 1}) {
    const std::vector<double> t = door_times(urgent);
    ASSERT_FALSE(HasFatalFailure());
    ASSERT_GT(t[0], 0.0) << "the eastbound robot never got through";
    ASSERT_GT(t[1], 0.0) << "the westbound robot never got through";
    std::printf("[door 1.5 m, 2 x CL1, urgent %d] eastbound %.1f s, westbound %.1f s\n", urgent, t[0], t[1]);
    if (urgent < 0) continue;
    const std::size_t u = static_cast<std::size_t>(urgent);
    EXPECT_LT(t[u], t[1 - u]) << "the urgent robot " << u << " did not go through first";
  }
}

TEST(WorldTraffic, FourRobotsSwapThroughTheHospitalJunction) {
  // The centre connector meets the north corridor and the operating theatre's door.
  const Map& map = hospital();
  const Eigen::Vector2d n(25.5, 20.5), s(25.5, 11.5), w(19.5, 17.0), e(31.5, 16.5);
  swap_through(map, {{n, s}, {s, n}, {w, e}, {e, w}}, "hospital junction, 4 robots");
}

// The paper's ER-UA fleet, 20 robots of each class (1.5, 1.0, 0.75, 0.5 m/s), parked around random
// service points, for four simulated minutes: each is sent to a random service point, waits there
// up to 20 s (the service), and is sent on; every eighth errand is a 20 s charge at the nearest
// dock.
// Batteries are made too big to run out: energy has its own tests, this one is about traffic.
void criss_cross(std::uint64_t seed, bool print) {
  const Map& map = hospital();
  Fleet fleet = er_ua();
  for (RobotClass& c : fleet.classes) c.initial_energy_j = 1e9;
  World world(map, fleet.energy);
  std::mt19937_64 rng(seed);
  const auto draw = [&](std::size_t n) { return static_cast<std::size_t>(rng() % n); };
  const std::vector<LocationId> services = test::service_locations(map);
  std::vector<std::vector<Eigen::Vector2d>> slots;
  SlotParams around;  // places to start from, around each service point: anywhere clear
  around.min_clearance_m = world.effective_radius() + 0.05;
  around.max_distance_m = 12.0;
  for (LocationId l : services) slots.push_back(parking_slots(world.walls(), map.location(l).position, around));
  std::vector<std::size_t> taken(services.size(), 0);
  std::vector<RobotId> ids;
  for (RobotId id : fleet.robots()) {
    const std::size_t s = draw(services.size());
    world.add_robot(id, fleet.robot_class(id.cls), at(slots[s][taken[s]++], 0.5 * static_cast<double>(draw(12))));
    ids.push_back(id);
  }
  ASSERT_EQ(ids.size(), 80u);

  struct Errand {
    Millis start = 0, bound = 0, resume = -1;
    Millis waited = 0;  // for a parking slot: not counted against the bound
  };
  std::vector<Errand> errands(ids.size());
  std::vector<int> completed(ids.size(), 0);
  int dispatched = 0;
  Millis longest = 0;
  const auto send = [&](std::size_t i) {
    const RobotId& id = ids[i];
    const double speed = fleet.robot_class(id.cls).speed_mps;
    const Eigen::Vector2d here = world.state(id).pose.position;
    const bool charge = ++dispatched % 8 == 0;
    LocationId to = services.front();
    if (charge) {  // the nearest dock, as the planner would choose
      double best = 1e9;
      for (LocationId d : map.distances().docks()) {
        const double straight = (map.location(d).position - here).norm();
        if (straight < best) {
          best = straight;
          to = d;
        }
      }
    } else {
      do {
        to = services[draw(services.size())];
      } while ((map.location(to).position - here).norm() < 3.0);
    }
    const std::vector<Eigen::Vector2d> path = *map.plan(here, map.location(to).position);
    double length = 0.0;
    for (std::size_t k = 1; k < path.size(); ++k) length += (path[k] - path[k - 1]).norm();
    // Generous: four times the free-floor time, plus three minutes (plus the charge).
    errands[i] = {world.time(), world.time() + seconds_to_millis(4.0 * length / speed + 180.0 + (charge ? 20.0 : 0.0))};
    const std::uint64_t command = world.state(id).command_id + 1;
    if (charge) {
      world.charge(id, path, command, 20000);
    } else {
      world.follow(id, path, speed, command);
    }
  };
  for (std::size_t i = 0; i < ids.size(); ++i) send(i);

  Safety safety;
  using Clock = std::chrono::steady_clock;
  std::vector<double> step_us;
  const int steps = 4800;  // 240 s
  for (int k = 0; k < steps; ++k) {
    const Clock::time_point t0 = Clock::now();
    world.step();
    step_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    safety.check(world);
    ASSERT_FALSE(::testing::Test::HasFatalFailure());
    for (std::size_t i = 0; i < ids.size(); ++i) {
      Errand& e = errands[i];
      if (!world.state(ids[i]).done) {
        if (world.state(ids[i]).waiting_for_slot) e.waited += world.params().step_ms;
        ASSERT_LE(world.time() - e.waited, e.bound) << ids[i].str() << " has not got there in time (stuck?), seed " << seed;
        continue;
      }
      if (e.resume < 0) {  // just arrived: serve for up to 20 s
        ++completed[i];
        longest = std::max(longest, world.time() - e.start);
        e.resume = world.time() + static_cast<Millis>(draw(20001));
      }
      if (world.time() >= e.resume) send(i);
    }
  }
  // The bound checked every step is the liveness check: a CL3 robot's first errand across the
  // floor can outlast the four minutes, so "every robot finished one" is no criterion.
  const int fewest = *std::min_element(completed.begin(), completed.end());
  int total = 0;
  for (int c : completed) total += c;
  EXPECT_GE(total, 120) << "seed " << seed;
  if (!print) return;
  double mean_us = 0.0;
  for (double us : step_us) mean_us += us / steps;
  std::sort(step_us.begin(), step_us.end());
  std::printf("[80 robots] %d errands done in %.0f s (fewest by one robot: %d, longest: %.0f s); "
              "step time mean %.0f us, median %.0f us, 99th percentile %.0f us, max %.0f us\n",
              total, millis_to_seconds(world.time()), fewest, millis_to_seconds(longest), mean_us,
              step_us[step_us.size() / 2], step_us[step_us.size() * 99 / 100], step_us.back());
  report("80 robots", world, safety);
}

TEST(WorldTraffic, EightyRobotsCrissCrossTheHospital) { criss_cross(2024, true); }

TEST(WorldTraffic, TheFleetLeavesItsDocks) {
  // The ER-UA fleet as it starts: 40 robots around Dock2, 20 around Dock3, 20 around Dock1
  // (start_positions), all sent at once to random service points.
  const Map& map = hospital();
  const Fleet& fleet = er_ua();
  World world(map, fleet.energy);
  std::mt19937_64 rng(11);
  const std::vector<LocationId> services = test::service_locations(map);
  for (RobotId id : fleet.robots()) {
    const RobotClass& cls = fleet.robot_class(id.cls);
    const std::vector<Eigen::Vector2d> places =
        world.start_positions(map.location(map.find(cls.start_dock)).position, 1);
    ASSERT_EQ(places.size(), 1u);
    world.add_robot(id, cls, at(places.front()));
  }
  for (RobotId id : fleet.robots()) {
    const LocationId to = services[static_cast<std::size_t>(rng() % services.size())];
    world.follow(id, *map.plan(world.state(id).pose.position, map.location(to).position),
                 fleet.robot_class(id.cls).speed_mps, 1);
  }
  Safety safety;
  ASSERT_TRUE(run_all(world, safety, 300.0));
  report("the fleet leaves its docks", world, safety);
}

// More seeds, for robustness (about a second each); seeds 13-48 with --gtest_also_run_disabled_tests.
TEST(WorldTraffic, EightyRobotsManySeeds) {
  for (std::uint64_t seed = 1; seed <= 12 && !HasFatalFailure(); ++seed) criss_cross(seed, false);
}

TEST(WorldTraffic, DISABLED_EightyRobotsMoreSeeds) {
  for (std::uint64_t seed = 13; seed <= 48 && !HasFatalFailure(); ++seed) criss_cross(seed, true);
}

}  // namespace
}  // namespace hmr::world
