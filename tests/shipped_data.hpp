// The fleet and map the project ships (deploy/config, deploy/maps), loaded once: what the tests
// and the fuzz targets check input against.
#pragma once

#include <string>

#include "hmr/fleet.hpp"
#include "hmr/map.hpp"

namespace hmr::test {

inline const Fleet& shipped_fleet() {
  static const Fleet f = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  return f;
}
inline const Map& shipped_map() {
  static const Map m = Map::load(std::string(HMR_DATA_DIR) + "/maps/hospital.map");
  return m;
}

}  // namespace hmr::test
