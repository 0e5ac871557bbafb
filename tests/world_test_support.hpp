// The shipped hospital and fleet, loaded once, for the world's tests.
#pragma once

#include <vector>

#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/world/world.hpp"

namespace hmr::world::test {

inline const Map& hospital() {
  static const Map map = Map::load(HMR_DATA_DIR "/maps/hospital.map");
  return map;
}

inline const Fleet& er_ua() {
  static const Fleet fleet = Fleet::load(HMR_DATA_DIR "/config/fleet-er-ua.json");
  return fleet;
}

// The map's service locations (its docks left out), in id order.
inline std::vector<LocationId> service_locations(const Map& map) {
  std::vector<LocationId> services;
  for (LocationId l = 0; l < map.locations().size(); ++l)
    if (map.location(l).kind == LocationKind::service) services.push_back(l);
  return services;
}

inline Pose at(const Eigen::Vector2d& p, double yaw = 0.0) {
  Pose pose;
  pose.position = p;
  pose.yaw = yaw;
  return pose;
}

}  // namespace hmr::world::test
