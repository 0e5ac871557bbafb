// sim_world: the simulated hospital floor as its own process. Owns the simulation clock (steps
// of fixed simulated length, paced at a real-time factor), drives every robot body as its agent
// commands, and publishes the bodies' true state and the clock (WorldNode). Real robots would
// replace it; nothing else depends on its internals (docs/world.md).
#include <cstdio>
#include <fstream>
#include <iostream>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/process/command_line.hpp"
#include "hmr/process/dds_security_option.hpp"
#include "hmr/process/memory.hpp"
#include "hmr/process/service_manager.hpp"
#include "hmr/process/stop_signals.hpp"
#include "hmr/world/recording.hpp"
#include "hmr/world/replay.hpp"
#include "hmr/world/snapshot.hpp"
#include "hmr/world/world.hpp"
#include "hmr/world/world_node.hpp"

using namespace hmr;

namespace {

// Every robot's body: where the state file left it when there is one (a restarted world), else
// on its start dock. True when resumed.
bool add_bodies(world::World& sim, const Fleet& fleet, const std::string& state_file, std::uint64_t robots_per_class) {
  const std::optional<world::WorldSnapshot> resumed = state_file.empty() ? std::nullopt : world::read_snapshot(state_file);
  if (!resumed) {
    world::add_fleet(sim, fleet, robots_per_class);
    return false;
  }
  world::restore(sim, fleet, *resumed, robots_per_class);
  std::fprintf(stderr, "sim_world: resuming from %s at %.1f s with %zu bodies where they stood\n", state_file.c_str(),
               static_cast<double>(resumed->time) / 1000.0, resumed->bodies.size());
  return true;
}

// --record's file with its header, or nothing. A replay starts from a fresh world (replay.hpp):
// the commands of a resumed one would not reproduce it, so it is not recorded, and the previous
// world's recording stays as it was.
std::optional<std::ofstream> open_recording(const std::string& record_file, bool resumed,
                                            const world::RecordingHeader& header) {
  if (record_file.empty()) return std::nullopt;
  if (resumed) {
    std::fprintf(stderr, "sim_world: not recording to %s: a resumed world's commands do not replay\n",
                 record_file.c_str());
    return std::nullopt;
  }
  std::optional<std::ofstream> record(std::in_place, record_file);
  if (!*record) throw std::runtime_error("cannot write " + record_file);
  *record << world::to_json_line(header) << "\n";
  return record;
}

}  // namespace

int main(int argc, char** argv) {
  hmr::bound_malloc_arenas();
  std::string fleet_file = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
  std::string map_file = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  std::uint64_t domain = 0, step_ms = 50, publish_ms = 1000, clock_ms = 200, robots_per_class = 0;
  double rtf = 1.0, stall_report_s = 60.0, replay_extra_s = 120.0;
  std::string record_file, replay_file, watch, overtaking = "on", state_file;
  CommandLine cli("sim_world",
                  "The simulated world: clock, robot bodies (unicycle), collision avoidance between robots\n"
                  "from shared positions and with the map, energy metering and charging. Publishes the\n"
                  "clock and every body's state over DDS; follows the agents' motion commands. Stops cleanly on\n"
                  "SIGTERM. Under systemd (Type=notify) it is ready once its clock is out, and feeds the unit's\n"
                  "watchdog from its stepping loop (docs/deployment.md).");
  cli.option("fleet", "FILE", "Fleet file: every robot of it gets a body on its start dock", fleet_file);
  cli.option("map", "FILE", "Map file", map_file);
  cli.option("domain", "N", "DDS domain id", domain);
  DdsJoin dds;
  add_dds_join_options(cli, "sim_world", dds);
  cli.option("rtf", "X", "Real-time factor: simulated seconds per wall second (1 = wall time)", rtf);
  cli.option("step-ms", "MS", "Simulated length of one integration step", step_ms);
  cli.option("publish-ms", "MS",
             "Wall time between state messages of a body with nothing new (a finished command is sent at once)",
             publish_ms);
  cli.option("clock-ms", "MS", "Wall time between clock messages (readers extrapolate in between)", clock_ms);
  cli.choice("overtaking", {"on", "off"}, "Whether robots pass slower ones where the corridor is clear (docs/world.md)",
             overtaking);
  cli.option("robots-per-class", "N", "Only the first N robots of each class get a body (0: all)", robots_per_class);
  cli.option("stall-report-s", "S",
             "Log a robot that got no closer to its goal for this many simulated seconds (with its neighbours)",
             stall_report_s);
  cli.option("state", "FILE",
             "Keep the world's state in FILE (clock, every body's pose, battery and load; rewritten with each\n"
             "      clock message) and resume from it when FILE exists: a world killed and started again carries on\n"
             "      where it stopped (docs/world.md, \"Restarts\")",
             state_file);
  cli.option("record", "FILE", "Write every command applied, with its world time, to FILE (JSON Lines) for --replay",
             record_file);
  cli.option("replay", "FILE",
             "No DDS: replay a --record file in-process as fast as possible, log stalls, exit 1 if any",
             replay_file);
  cli.option("replay-extra-s", "S", "With --replay: simulated seconds to go on after the last command", replay_extra_s);
  cli.option("watch", "ROBOT", "With --replay: print this robot's (or 'all' robots') state every simulated second", watch);
  cli.parse_or_exit(argc, argv);
  if (replay_file.empty()) require_dds_join_choice(cli, dds);  // a replay joins no domain
  block_stop_signals();
  if (rtf <= 0 || step_ms == 0 || stall_report_s <= 0) cli.usage_error("--rtf, --step-ms and --stall-report-s must be positive");
  const auto stall_after = static_cast<Millis>(stall_report_s * 1000.0);

  try {
    if (!replay_file.empty()) {
      std::ifstream in(replay_file);
      if (!in) {
        std::cerr << "sim_world: cannot read " << replay_file << "\n";
        return 2;
      }
      const world::ReplayOutcome outcome =
          world::replay(world::read_recording(in), replay_file, {replay_extra_s, stall_after, watch}, stderr);
      return outcome.stalls == 0 ? 0 : 1;
    }
    const Fleet fleet = Fleet::load(fleet_file);
    Map map = Map::load(map_file);
    fleet.check_against(map.distances(), fleet_file);
    world::WorldParams params;
    params.step_ms = static_cast<Millis>(step_ms);
    if (overtaking == "off") params.pass_offset_m = 0.0;
    world::World sim(std::move(map), fleet.energy, params);
    const bool resumed = add_bodies(sim, fleet, state_file, robots_per_class);
    // The replay reads the fleet and map files beside the recording (a folder moved keeps working):
    // their paths are written relative to it, whatever this process's working folder.
    const auto beside_record = [&](const std::string& file) {
      if (record_file.empty()) return file;
      return std::filesystem::absolute(file).lexically_relative(std::filesystem::absolute(record_file).parent_path()).string();
    };
    std::optional<std::ofstream> record =
        open_recording(record_file, resumed,
                       {beside_record(fleet_file), beside_record(map_file), params.step_ms, robots_per_class,
                        overtaking == "on"});
    ServiceManager systemd;
    world::WorldNodeParams params_node{static_cast<std::uint32_t>(domain), rtf, std::chrono::milliseconds(publish_ms),
                                       std::chrono::milliseconds(clock_ms), stall_after, record ? &*record : nullptr,
                                       dds.security_dir, state_file, {}};
    // Ready once the clock is out (agents ordered after this unit find it at once); the status
    // says every 5 s where the world's time is.
    params_node.on_beat = [&systemd, ready = false, last_status = ServiceManager::Clock::time_point()](
                              const world::WorldBeat& beat) mutable {
      systemd.feed_watchdog();  // from the stepping loop itself: a hung loop starves the watchdog
      if (!systemd.supervised() || !beat.clock_published) return;
      const auto now = ServiceManager::Clock::now();
      if (ready && now - last_status < std::chrono::seconds(5)) return;
      char status[160];
      std::snprintf(status, sizeof status, "serving the clock: t=%.1f s, %zu robots, behind by %.1f s",
                    static_cast<double>(beat.time) / 1000.0, beat.robots, beat.behind_s);
      if (ready) systemd.status(status);
      else systemd.ready(status);
      ready = true;
      last_status = now;
    };
    world::WorldNode node(sim, fleet, params_node);
    on_stop_signal([&node, &systemd](const char* signal) {
      systemd.stopping(std::string("stopping on ") + signal);
      node.stop();
    });
    node.run();
  } catch (const std::exception& e) {
    std::cerr << log_prefix(LogPriority::err) << "sim_world: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
