// Docks (docs/world.md, Charging): parking slots, the queues for them, and parking places for
// robots that stand in the way. The state is Docks (docks.hpp) and the robots' dock fields.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "floor.hpp"

namespace hmr::world {

// The dock within one grid cell of p, kNoLocation when none.
LocationId dock_near(const Floor& f, const Eigen::Vector2d& p);
// The dock and slot p is on (within `tolerance`), {kNoLocation, -1} when none.
std::pair<LocationId, int> slot_at(const Floor& f, const Eigen::Vector2d& p, double tolerance);
// The slots a way of robot r to `goal` must keep off: taken ones (reserved, or with a robot at
// rest on it), not its own nor its goal.
std::vector<Eigen::Vector2d> slots_in_the_way(const Floor& f, const Robot& r, const Eigen::Vector2d& goal);

// Robot i asks for a slot at `dock`: keeps its own there, takes a free one and drives to it, or
// waits in the dock's queue (first come first served).
void ask_slot(Floor& f, std::size_t i, LocationId dock);
// The robot holds a slot: drives to it (or, on a follow, to the dock point while that is free).
void go_to_dock(Floor& f, Robot& r);
// Gives up its dock (the slot stays taken until its body has left it).
void leave_dock(Floor& f, Robot& r);

// Once a step, first: frees the slots their robots have left, gives free slots to the robots
// waiting, notes which slots are taken, and moves idle and waiting robots that stand in the way
// to a slot or a parking place (WorldParams: dock_idle_s, parking_range_m, pull_over_range_m).
void update_docks(Floor& f);
// Robots at rest on a slot are anchored, and with robots at rest waiting for a slot or on a
// parking place, still: they leave the avoiding to the others (World::avoid()).
void mark_still(Floor& f);

}  // namespace hmr::world
