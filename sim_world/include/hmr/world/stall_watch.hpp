// Stall reports: a robot that has driven no closer to its goal for a while, with the robots
// around it, so that a jam on the live fleet can be told from the log (and replayed from a
// recording, recording.hpp). Used by sim_world live and by its --replay.
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>

#include "hmr/fleet.hpp"
#include "hmr/time.hpp"
#include "hmr/world/world.hpp"

namespace hmr::world {

class StallWatch {
 public:
  // Reports go to `log` (sim_world's stderr), one line each.
  StallWatch(Millis after, std::FILE* log) : after_(after), log_(log) {}

  // After each step: reports, once per command, a robot that has got no closer to its goal (by
  // half a metre) for `after` of simulated time. Waiting for a charging slot, charging, holding
  // and a finished command are no stalls.
  void check(const World& world);
  std::uint64_t stalls() const { return stalls_; }  // reported so far

 private:
  struct Progress {
    std::uint64_t command = 0;
    double best_m = 0.0;
    Millis since = 0;
    bool reported = false;
  };
  void report(const World& world, const RobotState& s, const Progress& p);

  Millis after_;
  std::FILE* log_;
  std::map<RobotId, Progress> progress_;
  std::uint64_t stalls_ = 0;
};

}  // namespace hmr::world
