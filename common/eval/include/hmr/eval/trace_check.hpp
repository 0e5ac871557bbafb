// Checks a lifecycle trace (docs/trace.md) of a run, live or simulated, for what must never
// happen whatever the floor does: a request served by two robots, or twice; a robot carrying more
// than its capacity; a pickup before its earliest time; a robot between two places sooner than
// its class speed allows along the straight line (less the 2 m either end within which the world
// counts a crowded robot arrived); a request that never became final.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/trace.hpp"

namespace hmr {

// A request's window as the fleet was given it (the live fleet's are shifted to when it was sent).
struct RequestWindow {
  Millis earliest = 0;
  Millis deadline = 0;
};

// One sentence per violation, naming the request or robot and the time; empty when none.
std::vector<std::string> check_trace(const std::vector<TraceRecord>& records,
                                     const std::map<RequestId, RequestWindow>& windows, const Fleet& fleet,
                                     const Map& map);

}  // namespace hmr
