// The world as a DDS node (the sim_world process): it reads the agents' motion commands, steps
// the World paced at a real-time factor, and publishes every body's state (each in its robot's
// partition, so an agent receives its own body only) and the fleet clock. Topics and QoS:
// hmr/dds/topics.hpp; what it publishes when: docs/world.md.
#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <cstdint>
#include <map>
#include <ostream>

#include "hmr/dds/entities.hpp"
#include "hmr/fleet.hpp"
#include "hmr/time.hpp"
#include "hmr/world/stall_watch.hpp"
#include "hmr/world/world.hpp"

namespace hmr::world {

// How the world is doing, as run()'s thread sees it after each step: the process tells systemd
// it is ready once the clock is out and feeds its watchdog from it (a loop that hangs stops it).
struct WorldBeat {
  bool clock_published = false;  // at least one clock message written
  Millis time = 0;               // the world's clock
  std::size_t robots = 0;
  double behind_s = 0;  // simulated seconds dropped by steps the world could not keep up with
};

struct WorldNodeParams {
  std::uint32_t domain_id = 0;
  double real_time_factor = 1.0;  // simulated seconds per wall second
  // Wall time between state messages of a body with nothing new (a changed command or a finished
  // one is sent at once), and between clock messages (readers extrapolate in between).
  std::chrono::milliseconds publish_interval{1000};
  std::chrono::milliseconds clock_interval{200};
  Millis stall_after = 60000;  // StallWatch's
  // When set, every command applied is written to it as a JSON line (recording.hpp), flushed, so
  // a killed world keeps its log.
  std::ostream* record = nullptr;
  std::filesystem::path dds_security;  // DDS Security credentials folder; empty: plain DDS
  // When set, the world's snapshot (snapshot.hpp) is rewritten here with each clock message,
  // for a restarted world to resume from.
  std::filesystem::path state_file;
  // Called on run()'s thread after each step; keep it short.
  std::function<void(const WorldBeat&)> on_beat;
};

class WorldNode {
 public:
  // Joins the domain: the reader of motion commands, a state writer per body of `world`, the
  // clock writer. `world` and `fleet` (whose robots' commands are taken) must outlive the node.
  WorldNode(World& world, const Fleet& fleet, const WorldNodeParams& params);

  // Steps the world until stop(), then logs a summary on stderr. Between steps it applies the
  // commands that arrive, each before the next step.
  void run();
  // From any thread (the stop-signal thread): run() returns after the current step.
  void stop() { shutdown_.trigger(); }

 private:
  using Clock = std::chrono::steady_clock;

  void apply_commands();
  void publish(const RobotState& s);
  void publish_changes(Clock::time_point now);

  World& world_;
  const Fleet& fleet_;
  WorldNodeParams params_;
  StallWatch stalls_;
  dds::Participant participant_;
  dds::Reader<msg::MotionCommand> commands_;
  std::map<RobotId, dds::Writer<msg::WorldRobot>> bodies_;
  dds::Writer<msg::Clock> clock_;
  dds::GuardCondition shutdown_;
  dds::WaitSet waitset_;
  dds::WaitSet::Id shutdown_id_;
  // What each body's last state message said (command id, done), and when it was sent.
  std::map<RobotId, std::pair<std::uint64_t, bool>> reported_;
  std::map<RobotId, Clock::time_point> last_report_;
};

}  // namespace hmr::world
