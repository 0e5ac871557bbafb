// The world as the live fleet uses it: the 80 robots of ER-UA start at their docks and run
// errands for many minutes: FOLLOW between named service points along the map's paths (each path
// starts at the point the robot was last sent to, wherever its body stands), a service pause,
// and now and then a full CHARGE at the class's dock (300 s; the 40 CL0 and CL2 robots share
// Dock2). Every command must finish within a generous bound and bodies must keep apart: no robot
// is stuck forever.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hmr/energy.hpp"
#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/world/recording.hpp"
#include "hmr/world/world.hpp"
#include "world_test_support.hpp"

namespace hmr::world {
namespace {

using test::at;
using test::er_ua;
using test::hospital;

struct FleetRun {
  int commands = 0;  // completed
  int follows = 0;
  int charges = 0;
  int waits = 0;                 // commands that waited for a parking slot
  double longest_follow_s = 0.0;  // not counting the wait for a slot
  double longest_charge_s = 0.0;  // from the command to the end of the charge, not counting the wait
  double longest_wait_s = 0.0;
  double most_used_waiting_j = 0.0;  // battery used during one wait for a slot (nudged, pulled over)
  double worst_ratio = 0.0;  // time taken / bound, over completed and open commands
  double min_pair = 1e9, min_wall = 1e9;
  double step_median_us = 0.0, step_p99_us = 0.0;
  WorldStats stats;
  std::vector<std::string> late;  // commands past their bound
};

double length_of(const std::vector<Eigen::Vector2d>& path) {
  double length = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) length += (path[k] - path[k - 1]).norm();
  return length;
}

// A robot and what stands around it, for the failure message.
std::string describe(const World& world, const RobotState& s) {
  char line[256];
  std::snprintf(line, sizeof line, "%s at (%.2f, %.2f) v %.2f, %.0f J, %s %llu%s%s%s%s, %.1f m left", s.id.str().c_str(),
                s.pose.position.x(), s.pose.position.y(), s.speed_mps, s.energy_j, to_string(s.command),
                static_cast<unsigned long long>(s.command_id), s.done ? " done" : "", s.charging ? " charging" : "",
                s.waiting_for_slot ? " waiting for a slot" : "", s.stuck ? " stuck" : "", s.remaining_m);
  std::string text = line;
  for (const RobotState& o : world.states())
    if (o.id != s.id && (o.pose.position - s.pose.position).norm() < 2.0) {
      std::snprintf(line, sizeof line, "\n    near: %s at (%.2f, %.2f) v %.2f %s%s%s%s", o.id.str().c_str(),
                    o.pose.position.x(), o.pose.position.y(), o.speed_mps, to_string(o.command),
                    o.done ? " done" : "", o.charging ? " charging" : "", o.giving_way ? " giving way" : "");
      text += line;
    }
  return text;
}

// The ER-UA fleet at its docks, for `minutes` of simulated time, as its agents use the world: each
// robot is sent between random service points along the map's paths (from the point it was last
// sent to), serves there 0-20 s, and now and then stays idle there 30-120 s (most of the live
// fleet is idle most of the time: a robot then holds idle, and the world may park it off the
// ways).
// It charges at its class's dock every 6-10 errands or below 50 % of its battery: half of the
// charges as the agents send them now (FOLLOW to the dock, then CHARGE naming the dock), half as
// one CHARGE along the route.
//
// Bounds: a follow within four times its free-floor time plus three minutes; a charge within that
// plus the charging time; neither counting the wait for a parking slot, which must end within
// one charge and five minutes per slot's worth of robots waiting ahead at that dock.
FleetRun run_fleet(std::uint64_t seed, double minutes, bool print) {
  const Map& map = hospital();
  const Fleet& fleet = er_ua();
  const EnergyModel model(fleet.energy);
  World world(map, fleet.energy);
  std::mt19937_64 rng(seed);
  const auto draw = [&](std::size_t n) { return static_cast<std::size_t>(rng() % n); };
  const std::vector<LocationId> services = test::service_locations(map);

  enum class Phase { errand, to_dock, charge, rest };
  struct Agent {
    RobotId id;
    LocationId at = kNoLocation;  // the named point it was last sent to
    LocationId dock = kNoLocation;
    Phase phase = Phase::rest;
    std::uint64_t command = 0;
    Millis start = 0, bound = 0, resume = 0;
    Millis waited = 0, wait_bound = 0;  // for a parking slot, this command
    bool waiting = false;
    double energy_at_wait = 0.0;
    int since_charge = 0, charge_every = 4;
    bool late = false;
  };
  std::vector<Agent> agents;
  for (RobotId id : fleet.robots()) {
    const RobotClass& cls = fleet.robot_class(id.cls);
    Agent a;
    a.id = id;
    a.dock = a.at = map.find(cls.start_dock);
    const std::vector<Eigen::Vector2d> places = world.start_positions(map.location(a.dock).position, 1);
    EXPECT_EQ(places.size(), 1u);
    if (places.empty()) return {};
    world.add_robot(id, cls, at(places.front(), 0.5 * static_cast<double>(draw(12))));
    world.hold(id, ++a.command, true);  // idle until its first errand, as an agent starts
    a.charge_every = 6 + static_cast<int>(draw(5));
    a.resume = static_cast<Millis>(draw(120001));  // the first requests come in over two minutes
    agents.push_back(a);
  }
  const Millis charge_ms = model.charging_time();

  FleetRun run;
  const auto begin = [&](Agent& a, Phase phase, const std::vector<Eigen::Vector2d>& path) {
    const RobotClass& cls = fleet.robot_class(a.id.cls);
    a.phase = phase;
    a.start = world.time();
    a.bound = seconds_to_millis(4.0 * length_of(path) / cls.speed_mps + 180.0) + (phase == Phase::charge ? charge_ms : 0);
    a.waited = a.wait_bound = 0;
    a.waiting = a.late = false;
  };
  const auto dispatch = [&](Agent& a) {
    const RobotClass& cls = fleet.robot_class(a.id.cls);
    const RobotState& s = world.state(a.id);
    LocationId to = a.at;
    while (to == a.at) to = services[draw(services.size())];
    // Below 50 %, or short of three times the errand and the way to the dock after it (jams,
    // detours, giving way and waiting for a slot cost more than the plan): charge first.
    const double need = model.travel_energy(cls, map.distances().meters(a.at, to) + map.distances().meters(to, a.dock), 0.0);
    const double left = s.energy_j;
    if (a.at != a.dock && (a.since_charge >= a.charge_every || left < 0.5 * cls.initial_energy_j || left < 3.0 * need)) {
      const std::vector<Eigen::Vector2d> path = map.path(a.at, a.dock);
      if (draw(2) == 0) {  // as the agents do: drive there, then charge naming the dock
        world.follow(a.id, path, cls.speed_mps, ++a.command);
        begin(a, Phase::to_dock, path);
      } else {
        world.charge(a.id, path, ++a.command, charge_ms);
        begin(a, Phase::charge, path);
      }
      a.at = a.dock;
      return;
    }
    const std::vector<Eigen::Vector2d> path = map.path(a.at, to);
    world.follow(a.id, path, cls.speed_mps, ++a.command);
    begin(a, Phase::errand, path);
    a.at = to;
    ++a.since_charge;
  };

  using Clock = std::chrono::steady_clock;
  std::vector<double> step_us;
  const long steps = static_cast<long>(minutes * 60000.0) / world.params().step_ms;
  step_us.reserve(static_cast<std::size_t>(steps));
  const double r = world.params().body_radius_m;
  for (long k = 0; k < steps; ++k) {
    const Clock::time_point t0 = Clock::now();
    world.step();
    step_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    const std::vector<RobotState>& states = world.states();
    for (std::size_t i = 0; i < states.size(); ++i) {
      const Eigen::Vector2d& p = states[i].pose.position;
      if (!map.grid().free(map.grid().cell_of(p))) run.min_wall = 0.0;
      run.min_wall = std::min(run.min_wall, world.walls().clearance(p, 1.0));
      for (std::size_t j = i + 1; j < states.size(); ++j)
        run.min_pair = std::min(run.min_pair, (p - states[j].pose.position).norm());
    }
    if (run.min_wall < r - 1e-9 || run.min_pair < 2.0 * r - 1e-9) {
      ADD_FAILURE() << "bodies touched at t=" << world.time() << " (closest pair " << run.min_pair << ", wall "
                    << run.min_wall << ")";
      break;
    }
    for (Agent& a : agents) {
      const RobotState& s = world.state(a.id);
      if (s.energy_j <= 0.0 && !a.late) {
        a.late = true;
        run.late.push_back("t=" + std::to_string(world.time() / 1000) + " s, battery flat: " + describe(world, s));
      }
      if (a.phase == Phase::rest) {
        if (world.time() >= a.resume) dispatch(a);
        continue;
      }
      if (s.waiting_for_slot) {
        if (!a.waiting) {  // first come first served: those waiting ahead at the dock fill the slots first
          a.waiting = true;
          a.energy_at_wait = s.energy_j;
          ++run.waits;
          double ahead = 0.0;
          for (const Agent& o : agents) ahead += o.id != a.id && o.dock == a.dock && world.state(o.id).waiting_for_slot;
          const double slots = static_cast<double>(world.parking_slots(a.dock).size());
          a.wait_bound = static_cast<Millis>(std::floor(ahead / slots) + 1.0) * (charge_ms + seconds_to_millis(300.0));
        }
        a.waited += world.params().step_ms;
        run.longest_wait_s = std::max(run.longest_wait_s, millis_to_seconds(a.waited));
        run.most_used_waiting_j = std::max(run.most_used_waiting_j, a.energy_at_wait - s.energy_j);
      }
      const Millis taken = world.time() - a.start - a.waited;
      run.worst_ratio = std::max(run.worst_ratio, static_cast<double>(taken) / static_cast<double>(a.bound));
      if (!s.done || s.command_id != a.command) {
        if ((taken > a.bound || (a.waiting && a.waited > a.wait_bound)) && !a.late) {
          a.late = true;
          run.late.push_back("t=" + std::to_string(world.time() / 1000) + " s, " + std::to_string(taken / 1000) +
                             " s on its way, " + std::to_string(a.waited / 1000) + " s waiting for a slot: " +
                             describe(world, s));
        }
        continue;
      }
      ++run.commands;
      if (a.phase == Phase::charge) {
        ++run.charges;
        run.longest_charge_s = std::max(run.longest_charge_s, millis_to_seconds(taken));
        a.since_charge = 0;
        EXPECT_DOUBLE_EQ(s.energy_j, fleet.robot_class(a.id.cls).initial_energy_j) << a.id.str() << " charged full";
      } else {
        ++run.follows;
        run.longest_follow_s = std::max(run.longest_follow_s, millis_to_seconds(taken));
      }
      if (a.phase == Phase::to_dock) {  // there: charge, naming the dock
        world.charge(a.id, {map.location(a.dock).position}, ++a.command, charge_ms);
        begin(a, Phase::charge, {});
        continue;
      }
      // Serving there, or idle (an empty HOLD, as the agents send it: the world may park it).
      const bool idle = draw(4) == 0;
      world.hold(a.id, ++a.command, idle);
      a.phase = Phase::rest;
      a.resume = world.time() + static_cast<Millis>(draw(20001)) +
                 (idle ? seconds_to_millis(30.0) + static_cast<Millis>(draw(90001)) : 0);
    }
  }
  std::sort(step_us.begin(), step_us.end());
  if (!step_us.empty()) {
    run.step_median_us = step_us[step_us.size() / 2];
    run.step_p99_us = step_us[step_us.size() * 99 / 100];
  }
  run.stats = world.stats();
  if (print) {
    const WorldStats& st = run.stats;
    const auto n = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
    std::printf("[fleet, seed %llu] %.0f s: %d commands done: %d follows (longest %.0f s), %d charges (longest %.0f s), "
                "%d waits for a slot (longest %.0f s, using at most %.0f J); worst %.2f of a bound; closest bodies %.3f m, wall %.3f m; "
                "emergency stops %llu in %llu body-steps, give-ways %llu, detours %llu, replans %llu, crowded arrivals "
                "%llu, parked off %llu; step median %.0f us, 99th percentile %.0f us\n",
                n(seed), millis_to_seconds(world.time()), run.commands, run.follows, run.longest_follow_s, run.charges,
                run.longest_charge_s, run.waits, run.longest_wait_s, run.most_used_waiting_j, run.worst_ratio, run.min_pair, run.min_wall,
                n(st.emergency_stops), n(st.steps * world.size()), n(st.give_ways), n(st.detours), n(st.replans),
                n(st.crowded_arrivals), n(st.parked_off), run.step_median_us, run.step_p99_us);
    for (const std::string& l : run.late) std::printf("  late: %s\n", l.c_str());
  }
  return run;
}

TEST(WorldFleet, EightyRobotsRunErrandsAndChargeForTwentyMinutes) {
  const FleetRun run = run_fleet(7, 20.0, true);
  EXPECT_TRUE(run.late.empty()) << run.late.size() << " commands late, first: " << run.late.front();
  EXPECT_GE(run.commands, 400);
  EXPECT_GE(run.charges, 20);
  EXPECT_GE(run.waits, 10);  // 40 robots share Dock2's five slots
  EXPECT_GE(run.stats.parked_off, 1u);
  EXPECT_GE(run.min_pair, 0.6 - 1e-9);
  EXPECT_GE(run.min_wall, 0.3 - 1e-9);
}

// Sixteen seeds of half an hour (about 50 s): --gtest_also_run_disabled_tests.
TEST(WorldFleet, DISABLED_SixteenSeedsOfHalfAnHour) {
  for (std::uint64_t seed = 1; seed <= 16; ++seed) {
    const FleetRun run = run_fleet(seed, 30.0, true);
    EXPECT_TRUE(run.late.empty()) << "seed " << seed;
  }
}

}  // namespace
}  // namespace hmr::world
