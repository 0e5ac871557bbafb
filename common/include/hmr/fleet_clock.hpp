// The fleet's simulation time as a process sees it: the world's clock messages when a world
// runs (extrapolated between them at its real-time factor), else wall time since start scaled
// by a factor of the process's own. Pure: the caller passes the wall time.
#pragma once

#include "hmr/messages.hpp"
#include "hmr/time.hpp"

namespace hmr {

class FleetClock {
 public:
  // Without a world: sim time = (wall − wall_start) × factor.
  FleetClock(Millis wall_start, double factor = 1.0) : wall_start_(wall_start), factor_(factor) {}

  void on_clock(const msg::Clock& clock, Millis wall) {
    // Never step backwards: a late clock message must not undo time already used in a plan.
    const Millis extrapolated = now(wall);
    world_ = true;
    last_time_ = clock.time_ms;
    last_factor_ = clock.real_time_factor;
    last_wall_ = wall;
    offset_ = clock.time_ms < extrapolated ? extrapolated - clock.time_ms : 0;
  }
  Millis now(Millis wall) const {
    if (!world_) return static_cast<Millis>(static_cast<double>(wall - wall_start_) * factor_);
    return last_time_ + offset_ + static_cast<Millis>(static_cast<double>(wall - last_wall_) * last_factor_);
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
  bool world_ = false;  // a world's clock message has arrived
  Millis last_time_ = 0;
  double last_factor_ = 1.0;
  Millis last_wall_ = 0;
  Millis offset_ = 0;
};

}  // namespace hmr
