// The ways robots drive (docs/world.md, Following a path and Past the slots): a given path made
// drivable, ways into and out of slots that pass the taken slots with them on the left, detours
// round a jam. None of these change the floor.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "floor.hpp"

namespace hmr::world {

// The path the robot drives for a given one: joined to `from` (where the robot is), shortcut at
// the start, moved into its right lane (right_lane(), keeping off `slots`).
std::vector<Eigen::Vector2d> drivable(const Floor& f, std::vector<Eigen::Vector2d> path, const Eigen::Vector2d& from,
                                      const std::vector<Eigen::Vector2d>& slots);
// Ways past taken slots keep two effective radii from them and have them on the left (the
// robots on the two sides of a line of slots go opposite ways, like the lanes of a corridor).
bool passes_slots_well(const Floor& f, const std::vector<Eigen::Vector2d>& path, const std::vector<Eigen::Vector2d>& slots);
// A path for r to `goal` that keeps off the slot lines: out of a slot sideways onto the lane on
// the right of the way out, into one from the lane on the right of the way in; `given` (or a plan)
// otherwise, made drivable.
std::vector<Eigen::Vector2d> route(const Floor& f, const Robot& r, const Eigen::Vector2d& goal,
                                   std::vector<Eigen::Vector2d> given);
// A plan for r to its goal with the cells of the stopped robots within `detour_range_m` and of
// the taken slots closed; none when there is none at most `detour_extra_m` longer than its way left.
std::optional<std::vector<Eigen::Vector2d>> plan_around_jam(const Floor& f, const Robot& r);

}  // namespace hmr::world
