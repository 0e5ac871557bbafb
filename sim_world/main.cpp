// sim_world: the simulated hospital floor as its own process. Owns the simulation clock (steps
// of fixed simulated length, paced at a real-time factor), drives every robot body as its agent
// commands, and publishes the bodies' true state and the clock. Real robots would replace it;
// nothing else depends on its internals (docs/world.md).
#include <chrono>
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <map>
#include <thread>

#include "hmr/command_line.hpp"
#include "hmr/stop_signals.hpp"
#include "hmr/dds.hpp"
#include "hmr/fleet.hpp"
#include "hmr/topics.hpp"
#include "hmr/world/world.hpp"

namespace {


using Clock = std::chrono::steady_clock;

}  // namespace

int main(int argc, char** argv) {
  std::string fleet_file = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
  std::string map_file = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  std::uint64_t domain = 0, step_ms = 50, publish_ms = 1000, clock_ms = 200, robots_per_class = 0;
  double rtf = 1.0;
  hmr::CommandLine cli("sim_world",
                       "The simulated world: clock, robot bodies (unicycle), collision avoidance between robots\n"
                       "from shared positions and with the map, energy metering and charging. Publishes the\n"
                       "clock and every body's state over DDS; follows the agents' motion commands.");
  cli.option("fleet", "FILE", "Fleet file: every robot of it gets a body on its start dock", fleet_file);
  cli.option("map", "FILE", "Map file", map_file);
  cli.option("domain", "N", "DDS domain id", domain);
  cli.option("rtf", "X", "Real-time factor: simulated seconds per wall second (1 = wall time)", rtf);
  cli.option("step-ms", "MS", "Simulated length of one integration step", step_ms);
  cli.option("publish-ms", "MS",
             "Wall time between state messages of a body with nothing new (a finished command is sent at once)",
             publish_ms);
  cli.option("clock-ms", "MS", "Wall time between clock messages (readers extrapolate in between)", clock_ms);
  cli.option("robots-per-class", "N", "Only the first N robots of each class get a body (0: all)", robots_per_class);
  cli.parse_or_exit(argc, argv);
  hmr::block_stop_signals();
  if (rtf <= 0 || step_ms == 0) {
    std::cerr << "sim_world: --rtf and --step-ms must be positive\nTry 'sim_world --help'.\n";
    return 2;
  }

  try {
    using namespace hmr;
    const Fleet fleet = Fleet::load(fleet_file);
    Map map = Map::load(map_file);
    fleet.check_against(map.distances(), fleet_file);
    world::WorldParams params;
    params.step_ms = static_cast<Millis>(step_ms);
    world::World sim(std::move(map), fleet.energy, params);

    // Bodies start around their class's dock: up to 40 robots start at one dock in the paper's
    // fleets, more than its charging slots hold, so the world finds free places nearby.
    for (const RobotId& id : fleet.robots()) {
      if (robots_per_class > 0 && static_cast<std::uint64_t>(id.index) >= robots_per_class) continue;
      const RobotClass& cls = fleet.robot_class(id.cls);
      const auto place = sim.start_positions(sim.map().location(sim.map().find(cls.start_dock)).position, 1);
      if (place.empty()) throw std::runtime_error("no room left near " + cls.start_dock + " for " + id.str());
      sim.add_robot(id, cls, {place.front(), 0.0});
    }

    dds::Participant participant(static_cast<std::uint32_t>(domain));
    auto commands = dds::make_reader<msg::MotionCommand>(participant);
    // One writer per body, in its robot's partition: each agent receives its own body only.
    std::map<RobotId, dds::Writer<msg::WorldRobot>> bodies;
    for (const auto& s : sim.states())
      bodies.emplace(s.id, dds::make_writer<msg::WorldRobot>(participant, dds::robot_partition(s.id.str())));
    auto clock_out = dds::make_writer<msg::Clock>(participant);
    dds::GuardCondition shutdown(participant);
    on_stop_signal([&shutdown](const char*) { shutdown.trigger(); });
    dds::WaitSet waitset(participant);
    waitset.attach(commands);
    const auto shutdown_id = waitset.attach(shutdown);

    std::fprintf(stderr, "sim_world: %zu robots, step %llu ms, x%.1f, domain %llu\n", sim.size(),
                 static_cast<unsigned long long>(step_ms), rtf, static_cast<unsigned long long>(domain));
    const auto step_wall = std::chrono::duration<double, std::milli>(static_cast<double>(step_ms) / rtf);
    auto start = Clock::now();
    std::uint64_t steps = 0;  // since `start`
    std::uint64_t dropped_steps = 0;
    // At most this many steps of backlog are caught up at once: a world starved of CPU then runs
    // slower than its factor, smoothly, rather than in bursts the other processes cannot follow.
    constexpr std::uint64_t max_backlog = 4;
    auto last_clock = Clock::now() - std::chrono::hours(1);
    std::map<RobotId, std::pair<std::uint64_t, bool>> reported;  // command id and done, as last published
    std::map<RobotId, Clock::time_point> last_report;
    auto publish = [&](const world::RobotState& s) {
      bodies.at(s.id).write({s.id.str(), sim.time(), s.pose.position.x(), s.pose.position.y(), s.pose.yaw, s.speed_mps,
                    s.energy_j, s.charging, static_cast<std::uint32_t>(s.command_id), s.done});
      reported[s.id] = {s.command_id, s.done};
      last_report[s.id] = Clock::now();
    };
    for (const auto& s : sim.states()) publish(s);

    while (true) {
      const auto due = start + std::chrono::duration_cast<Clock::duration>(step_wall * static_cast<double>(steps + 1));
      const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(due - Clock::now());
      const auto ready = waitset.wait(std::max(wait, std::chrono::milliseconds(0)));
      if (std::find(ready.begin(), ready.end(), shutdown_id) != ready.end()) break;
      for (const msg::MotionCommand& c : commands.take()) {
        const auto id = RobotId::parse(c.robot);
        if (!id || !fleet.contains(*id)) continue;
        try {
          sim.set_load(*id, c.load_kg);
          std::vector<Eigen::Vector2d> path;
          for (const auto& w : c.path) path.emplace_back(w.x, w.y);
          switch (c.goal) {
            case msg::MotionGoal::HOLD: sim.hold(*id, c.command_id); break;
            case msg::MotionGoal::FOLLOW: sim.follow(*id, std::move(path), c.max_speed_mps, c.command_id); break;
            case msg::MotionGoal::CHARGE:  // no duration given: the fleet's charging time
              sim.charge(*id, path, c.command_id, c.charge_ms > 0 ? std::optional<Millis>(c.charge_ms) : std::nullopt);
              break;
          }
        } catch (const std::exception& e) {
          std::fprintf(stderr, "sim_world: command for %s refused: %s\n", c.robot.c_str(), e.what());
        }
      }
      if (Clock::now() < due) continue;
      sim.step();
      ++steps;
      const auto now = Clock::now();
      if (now - due > step_wall * static_cast<double>(max_backlog)) {
        const auto behind = static_cast<std::uint64_t>((now - due) / step_wall);
        dropped_steps += behind;
        start = now;
        steps = 0;
      }
      for (const auto& s : sim.states()) {
        const auto& [command, done] = reported[s.id];
        if (command != s.command_id || done != s.done ||
            now - last_report[s.id] >= std::chrono::milliseconds(publish_ms))
          publish(s);
      }
      if (now - last_clock >= std::chrono::milliseconds(clock_ms)) {
        clock_out.write({sim.time(), rtf});
        last_clock = now;
      }
    }
    const auto& stats = sim.stats();
    std::fprintf(stderr,
                 "sim_world: stopping after %llu steps (%llu emergency stops, %llu give-ways, %llu waits for a "
                 "charging slot); fell behind x%.1f by %.1f s of simulated time\n",
                 static_cast<unsigned long long>(stats.steps), static_cast<unsigned long long>(stats.emergency_stops),
                 static_cast<unsigned long long>(stats.give_ways), static_cast<unsigned long long>(stats.slot_waits), rtf,
                 static_cast<double>(dropped_steps * step_ms) / 1000.0);
  } catch (const std::exception& e) {
    std::cerr << "sim_world: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
