// sim_world: the simulated hospital floor as its own process. Owns the simulation clock (steps
// of fixed simulated length, paced at a real-time factor), drives every robot body as its agent
// commands, and publishes the bodies' true state and the clock. Real robots would replace it;
// nothing else depends on its internals (docs/world.md).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>

#include "hmr/dds/entities.hpp"
#include "hmr/dds/topics.hpp"
#include "hmr/fleet.hpp"
#include "hmr/process/command_line.hpp"
#include "hmr/process/stop_signals.hpp"
#include "hmr/world/recording.hpp"
#include "hmr/world/world.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using namespace hmr;

// Bodies start around their class's dock: up to 40 robots start at one dock in the paper's
// fleets, more than its charging slots hold, so the world finds free places nearby.
void add_fleet(world::World& sim, const Fleet& fleet, std::uint64_t robots_per_class) {
  for (const RobotId& id : fleet.robots()) {
    if (robots_per_class > 0 && static_cast<std::uint64_t>(id.index) >= robots_per_class) continue;
    const RobotClass& cls = fleet.robot_class(id.cls);
    const auto place = sim.start_positions(sim.map().location(sim.map().find(cls.start_dock)).position, 1);
    if (place.empty()) throw std::runtime_error("no room left near " + cls.start_dock + " for " + id.str());
    sim.add_robot(id, cls, {place.front(), 0.0});
  }
}

// Reports, once per command, a robot that has driven no closer to its goal for `after` of
// simulated time (waiting for a charging slot is not a stall): with the robots around it, so a
// jam on the live fleet can be told from the log (and replayed from a recording).
class StallWatch {
 public:
  explicit StallWatch(Millis after) : after_(after) {}

  void check(const world::World& sim) {
    for (const auto& s : sim.states()) {
      Progress& p = progress_[s.id];
      const bool active = !s.done && !s.charging && !s.waiting_for_slot && s.command != world::CommandKind::hold;
      if (!active || p.command != s.command_id || s.remaining_m < p.best_m - 0.5) {
        p = {s.command_id, s.remaining_m, sim.time(), p.command == s.command_id && p.reported};
        continue;
      }
      if (p.reported || sim.time() - p.since < after_) continue;
      p.reported = true;
      ++stalls_;
      std::fprintf(stderr, "sim_world: t=%.1f s %s has not got closer to its goal for %.0f s: command %llu (%s, %.1f m left)%s at (%.2f, %.2f); within 2 m:",
                   static_cast<double>(sim.time()) / 1000.0, s.id.str().c_str(), static_cast<double>(sim.time() - p.since) / 1000.0,
                   static_cast<unsigned long long>(s.command_id), world::to_string(s.command), s.remaining_m,
                   s.giving_way ? (" giving way to " + s.giving_way_to.str()).c_str() : "", s.pose.position.x(), s.pose.position.y());
      for (const auto& o : sim.states()) {
        if (o.id == s.id || (o.pose.position - s.pose.position).norm() > 2.0) continue;
        std::fprintf(stderr, " %s (%.2f, %.2f, %s%s%s)", o.id.str().c_str(), o.pose.position.x(), o.pose.position.y(),
                     o.done ? "done " : "", world::to_string(o.command),
                     o.charging ? ", charging" : o.waiting_for_slot ? ", waiting for a slot" : o.stuck ? ", stuck" : "");
      }
      std::fprintf(stderr, "\n");
    }
  }
  std::uint64_t stalls() const { return stalls_; }

 private:
  struct Progress {
    std::uint64_t command = 0;
    double best_m = 0.0;
    Millis since = 0;
    bool reported = false;
  };
  Millis after_;
  std::map<RobotId, Progress> progress_;
  std::uint64_t stalls_ = 0;
};

// sim_world --replay: the recorded commands again at their times, as fast as the CPU goes.
int replay(const std::string& file, double extra_s, Millis stall_after, const std::string& watch) {
  std::ifstream in(file);
  if (!in) {
    std::cerr << "sim_world: cannot read " << file << "\n";
    return 2;
  }
  const world::Recording rec = world::read_recording(in);
  // Relative paths in the header are relative to the recording (a run folder moved, a test's data).
  const auto beside_recording = [&](const std::string& path) {
    const std::filesystem::path p(path);
    return p.is_absolute() ? p : std::filesystem::path(file).parent_path() / p;
  };
  const Fleet fleet = Fleet::load(beside_recording(rec.header.fleet_file));
  world::WorldParams params;
  params.step_ms = rec.header.step_ms;
  world::World sim(Map::load(beside_recording(rec.header.map_file)), fleet.energy, params);
  add_fleet(sim, fleet, rec.header.robots_per_class);
  const Millis end = (rec.commands.empty() ? 0 : rec.commands.back().time) + static_cast<Millis>(extra_s * 1000.0);
  std::fprintf(stderr, "sim_world: replaying %zu commands to %s for %zu robots until t=%.1f s\n", rec.commands.size(),
               file.c_str(), sim.size(), static_cast<double>(end) / 1000.0);
  StallWatch stalls(stall_after);
  std::size_t next = 0;
  while (sim.time() <= end) {
    for (; next < rec.commands.size() && rec.commands[next].time <= sim.time(); ++next) {
      try {
        world::apply(sim, rec.commands[next]);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "sim_world: command for %s refused: %s\n", rec.commands[next].robot.str().c_str(), e.what());
      }
    }
    sim.step();
    stalls.check(sim);
    if (!watch.empty() && sim.time() % 1000 == 0) {
      for (const auto& s : sim.states()) {
        if (watch != "all" && s.id.str() != watch) continue;
        std::fprintf(stderr, "  t=%.1f %s at (%.2f, %.2f) yaw %.2f v %.2f, %.0f J, command %llu %s%s, %.1f m left%s%s%s, wants (%.2f, %.2f), goes (%.2f, %.2f)\n",
                     static_cast<double>(sim.time()) / 1000.0, s.id.str().c_str(), s.pose.position.x(), s.pose.position.y(), s.pose.yaw,
                     s.speed_mps, s.energy_j, static_cast<unsigned long long>(s.command_id), world::to_string(s.command), s.done ? " done" : "",
                     s.remaining_m, s.stuck ? ", stuck" : "", s.waiting_for_slot ? ", waiting for a slot" : "",
                     s.giving_way ? (", giving way to " + s.giving_way_to.str()).c_str() : "", s.preferred_velocity.x(),
                     s.preferred_velocity.y(), s.avoiding_velocity.x(), s.avoiding_velocity.y());
      }
    }
  }
  std::size_t unfinished = 0;
  for (const auto& s : sim.states()) unfinished += s.done ? 0 : 1;
  std::fprintf(stderr, "sim_world: replay over at t=%.1f s: %llu stalls, %zu commands unfinished, %llu emergency stops\n",
               static_cast<double>(sim.time()) / 1000.0, static_cast<unsigned long long>(stalls.stalls()), unfinished,
               static_cast<unsigned long long>(sim.stats().emergency_stops));
  return stalls.stalls() == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string fleet_file = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
  std::string map_file = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  std::uint64_t domain = 0, step_ms = 50, publish_ms = 1000, clock_ms = 200, robots_per_class = 0;
  double rtf = 1.0, stall_report_s = 60.0, replay_extra_s = 120.0;
  std::string record_file, replay_file, watch;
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
  cli.option("stall-report-s", "S",
             "Log a robot that got no closer to its goal for this many simulated seconds (with its neighbours)",
             stall_report_s);
  cli.option("record", "FILE", "Write every command applied, with its world time, to FILE (JSON Lines) for --replay",
             record_file);
  cli.option("replay", "FILE",
             "No DDS: replay a --record file in-process as fast as possible, log stalls, exit 1 if any",
             replay_file);
  cli.option("replay-extra-s", "S", "With --replay: simulated seconds to go on after the last command", replay_extra_s);
  cli.option("watch", "ROBOT", "With --replay: print this robot's (or 'all' robots') state every simulated second", watch);
  cli.parse_or_exit(argc, argv);
  hmr::block_stop_signals();
  if (rtf <= 0 || step_ms == 0 || stall_report_s <= 0) {
    std::cerr << "sim_world: --rtf, --step-ms and --stall-report-s must be positive\nTry 'sim_world --help'.\n";
    return 2;
  }
  const auto stall_after = static_cast<hmr::Millis>(stall_report_s * 1000.0);

  try {
    if (!replay_file.empty()) return replay(replay_file, replay_extra_s, stall_after, watch);
    const Fleet fleet = Fleet::load(fleet_file);
    Map map = Map::load(map_file);
    fleet.check_against(map.distances(), fleet_file);
    world::WorldParams params;
    params.step_ms = static_cast<Millis>(step_ms);
    world::World sim(std::move(map), fleet.energy, params);
    add_fleet(sim, fleet, robots_per_class);
    std::optional<std::ofstream> record;
    if (!record_file.empty()) {
      record.emplace(record_file);
      if (!*record) throw std::runtime_error("cannot write " + record_file);
      *record << world::to_json_line(world::RecordingHeader{fleet_file, map_file, params.step_ms, robots_per_class})
              << "\n";
    }
    StallWatch stalls(stall_after);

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
        world::RecordedCommand command{sim.time(), *id, world::CommandKind::hold, c.command_id, {}, c.max_speed_mps,
                                       c.load_kg, std::nullopt};
        for (const auto& w : c.path) command.path.emplace_back(w.x, w.y);
        switch (c.goal) {
          case msg::MotionGoal::HOLD: break;
          case msg::MotionGoal::FOLLOW: command.kind = world::CommandKind::follow; break;
          case msg::MotionGoal::CHARGE:  // no duration given: the fleet's charging time
            command.kind = world::CommandKind::charge;
            if (c.charge_ms > 0) command.charge_ms = c.charge_ms;
            break;
        }
        if (record) *record << world::to_json_line(command) << std::endl;  // flushed: a killed world keeps its log
        try {
          world::apply(sim, command);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "sim_world: command for %s refused: %s\n", c.robot.c_str(), e.what());
        }
      }
      if (Clock::now() < due) continue;
      sim.step();
      stalls.check(sim);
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
                 "charging slot, %llu stalls); fell behind x%.1f by %.1f s of simulated time\n",
                 static_cast<unsigned long long>(stats.steps), static_cast<unsigned long long>(stats.emergency_stops),
                 static_cast<unsigned long long>(stats.give_ways), static_cast<unsigned long long>(stats.slot_waits),
                 static_cast<unsigned long long>(stalls.stalls()), rtf,
                 static_cast<double>(dropped_steps * step_ms) / 1000.0);
  } catch (const std::exception& e) {
    std::cerr << "sim_world: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
