// The fleet's simulation time as a process sees it: the world's clock messages when a world
// runs (extrapolated between them at its real-time factor), else wall time since start scaled
// by a factor of the process's own. Pure: the caller passes the wall time.
#pragma once

#include <optional>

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
    last_ = clock;
    last_wall_ = wall;
    if (clock.time_ms < extrapolated) offset_ = extrapolated - clock.time_ms;
    else offset_ = 0;
  }
  Millis now(Millis wall) const {
    if (!last_) return static_cast<Millis>(static_cast<double>(wall - wall_start_) * factor_);
    return last_->time_ms + offset_ +
           static_cast<Millis>(static_cast<double>(wall - last_wall_) * last_->real_time_factor);
  }
  bool world_present() const { return last_.has_value(); }
  double real_time_factor() const { return last_ ? last_->real_time_factor : factor_; }
  // Wall time until sim time reaches `sim` (for sleeping until a planned moment).
  Millis wall_until(Millis sim, Millis wall) const {
    const double factor = real_time_factor();
    const Millis ahead = sim - now(wall);
    return ahead <= 0 || factor <= 0 ? 0 : static_cast<Millis>(static_cast<double>(ahead) / factor) + 1;
  }

 private:
  Millis wall_start_;
  double factor_;
  std::optional<msg::Clock> last_;
  Millis last_wall_ = 0;
  Millis offset_ = 0;
};

}  // namespace hmr
