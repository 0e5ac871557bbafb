// Where robots park at a dock. A dock is a point of the map, yet the fleet model lets any number
// of robots charge at one dock at once: the world treats the dock as a charging area and gives
// each robot its own parking slot, as near the dock as free floor allows.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "hmr/world/walls.hpp"

namespace hmr::world {

struct SlotParams {
  // Slots lie on a square lattice through the dock point, aligned with the grid; the spacing
  // keeps parked robots apart by more than twice the effective radius, so collision avoidance
  // leaves them at rest.
  double spacing_m = 0.85;
  // From walls: the right lanes run half a metre from walls, and a parked robot must leave them
  // two effective radii, so traffic passes parked robots without slowing down. In the hospital's
  // 3 m connectors this is the centre line.
  double min_clearance_m = 1.3;
  double max_distance_m = 3.5;  // along the floor from the dock
};

// Every slot within max_distance of the dock along free floor, nearest first (distance along the
// floor, octile like the planner, then lattice position). May be empty where the floor is narrow:
// robots then charge as near the dock point as the others let them (world.hpp).
std::vector<Eigen::Vector2d> parking_slots(const Walls& walls, const Eigen::Vector2d& dock,
                                           const SlotParams& params = {});

}  // namespace hmr::world
