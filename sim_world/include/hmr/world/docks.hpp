// Where robots park at a dock. A dock is a point of the map, yet the fleet model lets any number
// of robots charge at one dock at once: the world treats the dock as a charging area and gives
// each robot its own parking slot, as near the dock as free floor allows. Docks holds every
// dock's area and who holds or waits for its slots; the rules that use it are in docking.cpp.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include <Eigen/Core>

#include "hmr/map.hpp"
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

// A dock's charging area: its slots, who holds them, who waits for one.
struct Dock {
  Eigen::Vector2d point = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> slots;               // nearest first
  std::vector<std::vector<Eigen::Vector2d>> sides;  // per slot: where it is entered and left
  std::vector<std::vector<Eigen::Vector2d>> lanes;  // the sides across the line of slots
  std::vector<int> owner;                           // robot index per slot, -1 when free
  std::vector<std::size_t> queue;                   // robots waiting for a slot, in order of asking
};

// Every dock of a map, by location id.
class Docks {
 public:
  // The slots of every dock (parking_slots()), and beside each the points it is entered and left
  // from: on a lane (`lane_clearance_m` from walls), leaving the other slots two effective radii.
  Docks(const Map& map, const Walls& walls, const SlotParams& slots, double lane_clearance_m, double effective_radius_m);

  Dock& at(LocationId dock) { return docks_.at(dock); }
  const Dock& at(LocationId dock) const { return docks_.at(dock); }
  // Throws std::out_of_range for a location that is no dock.
  const std::vector<Eigen::Vector2d>& slots_of(LocationId dock) const;
  std::map<LocationId, Dock>::iterator begin() { return docks_.begin(); }
  std::map<LocationId, Dock>::iterator end() { return docks_.end(); }
  std::map<LocationId, Dock>::const_iterator begin() const { return docks_.begin(); }
  std::map<LocationId, Dock>::const_iterator end() const { return docks_.end(); }

  // Which slots are taken (per slot of every dock, in order), as last noted: when that changes,
  // the version does, and driving robots check their ways past the slots.
  void note_taken_slots(std::vector<char> taken);
  std::uint64_t slots_version() const { return slots_version_; }
  // A raster of where traffic goes (off_the_ways()), built on first use.
  std::vector<char>& ways() const { return ways_; }

 private:
  std::map<LocationId, Dock> docks_;
  std::vector<char> slots_taken_;
  std::uint64_t slots_version_ = 0;
  mutable std::vector<char> ways_;
};

}  // namespace hmr::world
