// Simulation time in integer milliseconds. Integers make schedule arithmetic exact, so the
// Floyd-Warshall reference and the fast planner agree to the millisecond, not to a tolerance.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

namespace hmr {

using Millis = std::int64_t;

inline constexpr Millis kNever = std::numeric_limits<Millis>::max() / 4;  // "no bound"; sums stay finite

inline Millis seconds_to_millis(double seconds) { return static_cast<Millis>(std::llround(seconds * 1000.0)); }
inline constexpr double millis_to_seconds(Millis ms) { return static_cast<double>(ms) / 1000.0; }

}  // namespace hmr
