// Traffic rules: how a robot's preferred velocity (its path's, from guidance) yields to the robots
// around it before collision avoidance (orca.hpp) makes it safe. Each rule is a function of the
// robot and the others' shared state, returning the robot's new preferred velocity; World::step
// applies them in turn (docs/world.md):
//
//   1. overtaking:     behind a slower robot, pass it on the left where the floor is clear;
//   2. follow_traffic: else take the speed of the robot ahead in the lane (driving robots not stuck);
//   3. give_way:       robots the deadlock rules made give way (deadlocks.hpp) move out of the way;
//   4. keep_right:     facing oncoming robots, turn right (driving robots not giving way or passing).
//
// A rule sees the others' preferred velocities as the rules before it left them (keep_right the
// robots before it in the list already turned), so the order is part of the rules.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "hmr/world/robot.hpp"
#include "hmr/world/walls.hpp"
#include "hmr/world/world_params.hpp"

namespace hmr::world {

// The robot robots[index] overtakes, or -1. A pass starts behind a robot in its lane (as
// follow_traffic finds it) going at least `pass_min_gain_mps` slower than it wants to, while the
// line `pass_offset_m` left of that robot keeps `pass_wall_clearance_m` from walls over the pass,
// and no other robot is within a lane of that line from 1 m behind to the end of the pass plus
// what an oncoming robot at the fleet's top speed covers meanwhile (plus `pass_margin_m`); not
// within `pass_min_left_m` of its goal. It goes on while those hold, or once it is beside the
// robot, until `pass_merge_gap_m` ahead of it. Robot::passing holds the last step's answer.
int overtaking(std::size_t index, const std::vector<Robot>& robots, const Walls& walls, const WorldParams& params);

// The preferred velocity of `r` overtaking `slower`: its preferred speed, along its path, steered
// towards the line `pass_offset_m` left of the slower robot at `pass_lateral_gain_per_s`.
Eigen::Vector2d passing_velocity(const Robot& r, const Robot& slower, const WorldParams& params);

// Behind a robot going the same way (ahead within `follow_range_m`, less than two effective radii
// aside, at least `follow_min_speed_mps`, driving and not giving way), the preferred speed is at
// most its speed, adjusted at `follow_gain_per_s` towards a gap of `follow_gap_m`. The robot it is
// overtaking (Robot::passing) does not hold it back.
Eigen::Vector2d follow_traffic(const Robot& r, const std::vector<Robot>& robots, const WorldParams& params);

// Facing an oncoming robot within `keep_right_range_m` (ahead, in or left of its lane), the
// preferred velocity turns right by up to `keep_right_rad`, more the nearer it is.
Eigen::Vector2d keep_right(const Robot& r, const std::vector<Robot>& robots, const WorldParams& params);

// Where robot `o`, giving way to `leader`, goes: off the leader's path ahead, to the side it is
// already on (the right when on it), and along the path, away from the leader; the other side, or
// straight along, when a wall is there. Zero once out of the way.
Eigen::Vector2d make_way(const Robot& leader, const Robot& o, const Walls& walls, const WorldParams& params);

// The preferred velocity of `o` giving way to `leader`: make_way() at `yield_speed_mps` (at most
// its class speed) while in the way; out of it, its own, less what would take it back in.
Eigen::Vector2d give_way(const Robot& o, const Robot& leader, const Walls& walls, const WorldParams& params);

}  // namespace hmr::world
