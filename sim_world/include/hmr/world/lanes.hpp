// Keeping right. The planner's paths run along cell centres, and two robots going opposite ways
// along a corridor often get the same line: head-on. Moving every path to the right, as far as the
// walls allow (up to a metre), puts the two directions of a 2 m corridor or door in two lanes
// 1 m apart, wider than two effective radii: they pass without having to avoid each other at all.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "hmr/world/walls.hpp"

namespace hmr::world {

struct LaneParams {
  double offset_m = 1.0;     // at most this far to the right of the path
  double clearance_m = 0.5;  // lane points keep this from walls
  double segment_clearance_m = 0.4;  // and lane segments this (the effective radius)
  double taper_m = 2.0;      // no offset at the start and the goal, full offset this far along
  double spacing_m = 0.5;    // the path is resampled at this spacing, so the offset can vary
  double max_slope = 0.3;    // metres of offset change per metre along the path
};

// `path` moved right (offsets in multiples of 5 cm; an offset is only kept where the lane point and
// the lane segments around it are clear, so the lane is as safe as the path). The first and last
// points are unchanged. Lane points and segments moved off the path also keep `keep_out_m` from
// every point of `keep_out` (the parking slots, where robots stand still).
std::vector<Eigen::Vector2d> right_lane(const std::vector<Eigen::Vector2d>& path, const Walls& walls,
                                        const LaneParams& params = {},
                                        const std::vector<Eigen::Vector2d>& keep_out = {}, double keep_out_m = 0.0);

}  // namespace hmr::world
