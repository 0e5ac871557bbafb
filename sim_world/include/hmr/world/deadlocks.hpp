// Deadlock resolution (docs/world.md, Deadlocks). A driving robot whose way left has not shrunk
// for a while is stuck; in each jam the stuck robot first in priority leads, and the robots in its
// way give way to it (Robot::yield_to; how they move is the give_way traffic rule, traffic.hpp).
#pragma once

#include <cstddef>
#include <vector>

#include "hmr/time.hpp"
#include "hmr/world/robot.hpp"
#include "hmr/world/walls.hpp"
#include "hmr/world/world_params.hpp"

namespace hmr::world {

// Priority in jams: driving robots before the others, urgent ones (World::follow) before those
// that are not, then first come first served (the earliest path given), then RobotId. Old paths
// outrank new ones, so nobody waits forever; an agent marks a leg urgent only while a hard
// deadline is at risk.
bool outranks(const Robot& a, const Robot& b);

class DeadlockResolver {
 public:
  void add_robot(std::size_t index) { priority_order_.push_back(index); }

  // Once a step, after the robots' preferred velocities are set: ends the give-ways that are over,
  // marks the stuck robots, and in priority order lets each jam's leader make the robots in its
  // way give way. Counts give-ways in `stats`.
  void resolve(std::vector<Robot>& robots, Millis time, const Walls& walls, const WorldParams& params,
               WorldStats& stats);

 private:
  std::vector<std::size_t> priority_order_;  // robot indices by outranks(), re-sorted (stably) every step
};

}  // namespace hmr::world
