// The floor as the World's parts see it during a call: the map, walls and parameters, the robots,
// the docks, the counters, and the world time. World makes one for each step or command (a World
// may move, so its parts keep no references to it); const, it lends everything out as const.
#pragma once

#include <cstddef>
#include <vector>

#include "hmr/energy.hpp"
#include "hmr/map.hpp"
#include "hmr/time.hpp"
#include "hmr/world/docks.hpp"
#include "hmr/world/robot.hpp"
#include "hmr/world/walls.hpp"
#include "hmr/world/world_params.hpp"

namespace hmr::world {

class Floor {
 public:
  Floor(const Map& map, const Walls& walls, const EnergyModel& energy, const WorldParams& params, Millis time,
        std::vector<Robot>& robots, Docks& docks, WorldStats& stats)
      : map(map), walls(walls), energy(energy), params(params), time(time), robots_(robots), docks_(docks), stats_(stats) {}

  const Map& map;
  const Walls& walls;
  const EnergyModel& energy;
  const WorldParams& params;
  const Millis time;

  std::vector<Robot>& robots() { return robots_; }
  const std::vector<Robot>& robots() const { return robots_; }
  std::size_t index_of(const Robot& r) const { return static_cast<std::size_t>(&r - robots_.data()); }
  Docks& docks() { return docks_; }
  const Docks& docks() const { return docks_; }
  WorldStats& stats() { return stats_; }
  double effective_radius() const { return world::effective_radius(params); }

 private:
  std::vector<Robot>& robots_;
  Docks& docks_;
  WorldStats& stats_;
};

}  // namespace hmr::world
