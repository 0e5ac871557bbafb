// A world's command log: every command a World was given, with the world time it was applied at,
// one JSON object a line after a header naming the fleet, map and step. The World is
// deterministic, so replaying a log of a live fleet in-process (sim_world --replay) reproduces
// that run's bodies step for step: a jam seen once on the live fleet can be studied at leisure.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hmr/fleet.hpp"
#include "hmr/time.hpp"
#include "hmr/world/world.hpp"

namespace hmr::world {

struct RecordingHeader {
  std::string fleet_file;
  std::string map_file;
  Millis step_ms = 50;
  std::uint64_t robots_per_class = 0;  // 0: all
  bool overtaking = true;  // WorldParams::pass_offset_m > 0; recordings from before it have none
};

struct RecordedCommand {
  Millis time = 0;  // World::time() when applied, before the step from it
  RobotId robot;
  CommandKind kind = CommandKind::hold;
  std::uint64_t command_id = 0;
  std::vector<Eigen::Vector2d> path;  // hold: empty when the robot has nothing to do (MotionCommand)
  double max_speed_mps = 0.0;
  double load_kg = 0.0;
  std::optional<Millis> charge_ms;  // charge: how long, else the fleet's charging time
  bool urgent = false;              // follow: right of way (recordings from before it have none)
};

const char* to_string(CommandKind kind);  // "hold", "follow", "charge"

// Gives the command to the world (set_load, then hold, follow or charge); throws as they do.
void apply(World& world, const RecordedCommand& command);

std::string to_json_line(const RecordingHeader& header);
std::string to_json_line(const RecordedCommand& command);

struct Recording {
  RecordingHeader header;
  std::vector<RecordedCommand> commands;  // in the order applied
};
// Throws std::runtime_error naming the line that is not a header or a command.
Recording read_recording(std::istream& in);

}  // namespace hmr::world
