// sim_world --replay: a recorded command log (recording.hpp) run again in-process, each command
// given before the step from its time, as fast as the CPU goes. The World is deterministic, so a
// log of the unchanged world reproduces the live bodies bit for bit (docs/world.md).
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "hmr/fleet.hpp"
#include "hmr/time.hpp"
#include "hmr/world/recording.hpp"
#include "hmr/world/world.hpp"

namespace hmr::world {

struct ReplayOptions {
  double extra_s = 120.0;       // simulated seconds to go on after the last command
  Millis stall_after = 60000;   // StallWatch's
  std::string watch;            // a robot whose state is logged every simulated second, "all", or none
};

struct ReplayOutcome {
  Millis end = 0;                  // the world time it stopped at
  std::uint64_t stalls = 0;        // StallWatch reports
  std::size_t unfinished = 0;      // robots whose command is not done at the end
  std::uint64_t emergency_stops = 0;
};

// Replays `recording`, read from `file` (its header's fleet and map files are relative to the
// recording's folder, unless absolute). Logs to `log`: a first line, every command the world
// refuses, the stall reports, the watched states, a closing line. Throws what loading the fleet
// and map throws.
ReplayOutcome replay(const Recording& recording, const std::string& file, const ReplayOptions& options, std::FILE* log);

}  // namespace hmr::world
