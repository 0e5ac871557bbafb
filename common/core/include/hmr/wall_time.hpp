// Wall time, where a process needs it beside the fleet's simulated time (hmr/time.hpp's Millis):
// protocol windows and timeouts, which are about message delays, not simulated travel. It is
// std::chrono's steady clock, instants WallTime and spans std::chrono durations, so that neither
// passes for a Millis, nor a Millis for either, without a visible conversion.
#pragma once

#include <chrono>

namespace hmr {

using WallClock = std::chrono::steady_clock;
using WallTime = WallClock::time_point;

}  // namespace hmr
