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

// A named point of the hospital, and the map's path between two of them.
inline Eigen::Vector2d place(const char* name) { return hospital().location(hospital().find(name)).position; }
inline std::vector<Eigen::Vector2d> path(const char* from, const char* to) {
  return hospital().path(hospital().find(from), hospital().find(to));
}

inline Pose at(const Eigen::Vector2d& p, double yaw = 0.0) {
  Pose pose;
  pose.position = p;
  pose.yaw = yaw;
  return pose;
}

}  // namespace hmr::world::test
