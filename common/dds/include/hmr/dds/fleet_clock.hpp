// The fleet's simulation time as a process sees it: the world's clock messages when a world
// runs (extrapolated between them at its real-time factor), else wall time since start scaled
// by a factor of the process's own. Pure: the caller passes the wall time. Simulated time is
// Millis, wall time WallTime and std::chrono durations (hmr/wall_time.hpp).
#pragma once

#include <algorithm>
#include <chrono>

#include "hmr/msg/messages.hpp"
#include "hmr/time.hpp"
#include "hmr/wall_time.hpp"

namespace hmr {

class FleetClock {
 public:
  // Without a world: sim time = (wall − wall_start) × factor. With one, extrapolation runs at
  // most `max_extrapolation` of wall past the last clock message: a world that stalls (a starved
  // CPU) stalls every process's time with it instead of letting each run ahead by its own
  // amount, which would leave the fleet disagreeing about "now".
  explicit FleetClock(WallTime wall_start, double factor = 1.0,
                      std::chrono::milliseconds max_extrapolation = std::chrono::milliseconds(500))
      : wall_start_(wall_start), factor_(factor), max_extrapolation_(max_extrapolation) {}

  void on_clock(const msg::Clock& clock, WallTime wall) {
    // Never step backwards: time already handed out (and used in a plan) is a floor until the
    // world's clock passes it. The floor does not carry over as an offset, so a process that got
    // ahead converges back onto the world's time.
    floor_ = now(wall);
    world_ = true;
    last_time_ = clock.time_ms;
    last_factor_ = clock.real_time_factor;
    last_wall_ = wall;
  }
  Millis now(WallTime wall) const {
    if (!world_) return simulated(wall - wall_start_, factor_);
    const WallClock::duration since =
        std::clamp<WallClock::duration>(wall - last_wall_, WallClock::duration::zero(), max_extrapolation_);
    return std::max(floor_, last_time_ + simulated(since, last_factor_));
  }
  bool world_present() const { return world_; }
  double real_time_factor() const { return world_ ? last_factor_ : factor_; }
  // Wall time until sim time reaches `sim` (for sleeping until a planned moment).
  std::chrono::milliseconds wall_until(Millis sim, WallTime wall) const {
    const double factor = real_time_factor();
    const Millis ahead = sim - now(wall);
    if (ahead <= 0 || factor <= 0) return std::chrono::milliseconds(0);
    return std::chrono::milliseconds(static_cast<Millis>(static_cast<double>(ahead) / factor) + 1);
  }

 private:
  // The simulated ms that `wall` of wall time make at `factor`.
  static Millis simulated(WallClock::duration wall, double factor) {
    return static_cast<Millis>(std::chrono::duration<double, std::milli>(wall).count() * factor);
  }

  WallTime wall_start_;
  double factor_;
  std::chrono::milliseconds max_extrapolation_;
  bool world_ = false;  // a world's clock message has arrived
  Millis last_time_ = 0;
  double last_factor_ = 1.0;
  WallTime last_wall_;
  Millis floor_ = 0;
};

}  // namespace hmr
