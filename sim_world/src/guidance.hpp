// Guidance, a robot's path-following controller (nav2's FollowPath, with its progress and goal
// checkers): the preferred velocity of each robot for the step, from its path or its station;
// replans when lost, detours round a jam when stuck, and decides arrival (docs/world.md).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "floor.hpp"

namespace hmr::world {

// Starts driving `path`, drivable as it is (route()), at up to `cruise`: a new leg.
void start_path(Floor& f, Robot& r, std::vector<Eigen::Vector2d> path, double cruise);
// Moves a robot to `target` without changing its command (like a return to its station).
void move_station(Floor& f, Robot& r, const Eigen::Vector2d& target);
// Sets r.preferred for this step, and whatever following its path changes (Robot: guidance).
void guide(Floor& f, Robot& r);

}  // namespace hmr::world
