// The world's state as a sim_world restart needs it: the clock and, per body, where it stands,
// its battery and its load. sim_world --state keeps one current in a file (rewritten with each
// clock message) and resumes from it when it starts, so a world killed and started again carries
// on where it stopped instead of putting every robot back on its start dock at time 0. What the
// robots were doing comes back from their agents: their last motion commands are transient-local
// (docs/protocol.md), so a new world receives them as it joins (docs/world.md, "Restarts").
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "hmr/fleet.hpp"
#include "hmr/time.hpp"
#include "hmr/world/world.hpp"

namespace hmr::world {

struct WorldSnapshot {
  struct BodyState {
    RobotId robot;
    Pose pose;
    double energy_j = 0.0;
    double load_kg = 0.0;
  };
  Millis time = 0;
  std::vector<BodyState> bodies;  // in the world's order
};

WorldSnapshot snapshot(const World& world);

std::string to_json(const WorldSnapshot& snapshot);
// Throws std::runtime_error saying what is missing or wrong.
WorldSnapshot snapshot_from_json(const std::string& text);

// Into a world with no robots yet: its clock at the snapshot's time and a body for every robot
// of `fleet` the snapshot has, where it stood (or, should that touch another body, as near as
// there is room), with its battery and load, holding until its agent's command comes. Robots of
// the fleet the snapshot lacks start on their class's dock as add_fleet() starts them; robots
// the fleet lacks are left out. `robots_per_class` as add_fleet's.
void restore(World& world, const Fleet& fleet, const WorldSnapshot& snapshot, std::uint64_t robots_per_class = 0);

// The file's snapshot; nothing when there is no file. Throws std::runtime_error naming the file
// when it cannot be read or parsed.
std::optional<WorldSnapshot> read_snapshot(const std::string& path);
// Writes it whole or not at all (a temporary file renamed over the old one): a world killed
// while writing leaves the previous snapshot. Throws std::runtime_error naming the file.
void write_snapshot(const std::string& path, const WorldSnapshot& snapshot);

}  // namespace hmr::world
