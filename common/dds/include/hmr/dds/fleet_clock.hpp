// The fleet's simulation time as a process sees it: the world's clock messages when a world
// runs (extrapolated between them at its real-time factor), else wall time since start scaled
// by a factor of the process's own. Pure: the caller passes the wall time.
#pragma once

#include <algorithm>

#include "hmr/msg/messages.hpp"
#include "hmr/time.hpp"

namespace hmr {

class FleetClock {
 public:
  // Without a world: sim time = (wall − wall_start) × factor. With one, extrapolation runs at
  // most `max_extrapolation_ms` of wall past the last clock message: a world that stalls (a
  // starved CPU) stalls every process's time with it instead of letting each run ahead by its own
  // amount, which would leave the fleet disagreeing about "now".
  explicit FleetClock(Millis wall_start, double factor = 1.0, Millis max_extrapolation_ms = 500)
      : wall_start_(wall_start), factor_(factor), max_extrapolation_ms_(max_extrapolation_ms) {}

  void on_clock(const msg::Clock& clock, Millis wall) {
    // Never step backwards: time already handed out (and used in a plan) is a floor until the
    // world's clock passes it. The floor does not carry over as an offset, so a process that got
    // ahead converges back onto the world's time.
    floor_ = now(wall);
    world_ = true;
    last_time_ = clock.time_ms;
    last_factor_ = clock.real_time_factor;
    last_wall_ = wall;
  }
  Millis now(Millis wall) const {
    if (!world_) return static_cast<Millis>(static_cast<double>(wall - wall_start_) * factor_);
    const Millis since = std::clamp<Millis>(wall - last_wall_, 0, max_extrapolation_ms_);
    return std::max(floor_, last_time_ + static_cast<Millis>(static_cast<double>(since) * last_factor_));
  }
  bool world_present() const { return world_; }
  double real_time_factor() const { return world_ ? last_factor_ : factor_; }
  // Wall time until sim time reaches `sim` (for sleeping until a planned moment).
  Millis wall_until(Millis sim, Millis wall) const {
    const double factor = real_time_factor();
    const Millis ahead = sim - now(wall);
    return ahead <= 0 || factor <= 0 ? 0 : static_cast<Millis>(static_cast<double>(ahead) / factor) + 1;
  }

 private:
  Millis wall_start_;
  double factor_;
  Millis max_extrapolation_ms_;
  bool world_ = false;  // a world's clock message has arrived
  Millis last_time_ = 0;
  double last_factor_ = 1.0;
  Millis last_wall_ = 0;
  Millis floor_ = 0;
};

}  // namespace hmr
