// Where free robots wait for their next request (docs/model.md, "Where free robots wait"): a
// lever the paper does not use. Pure: from the fleet and the map alone.
#pragma once

#include <vector>

#include "hmr/fleet.hpp"
#include "hmr/map.hpp"

namespace hmr {

struct WaitingOptions {
  // Free floor a waiting robot needs around its place (so that it waits out of the way of the
  // robots that come to serve there), counted within `radius_m` of the place.
  double floor_per_robot_m2 = 12.0;
  double radius_m = 3.0;
  int most_per_place = 3;
};

// A waiting place for every robot of the fleet, in Fleet::robots() order, or kNoLocation (it
// stays where it is). The generated requests' pickups are uniform over the service places, so
// robots are spread evenly over them: taken in turn across classes (R0_0, R1_0, R2_0, R3_0,
// R0_1, ...), each to the next service place that still has room, until none has.
std::vector<LocationId> waiting_places(const Fleet& fleet, const Map& map, const WaitingOptions& options = {});

// How many robots may wait at each named place (0 at docks).
std::vector<int> waiting_room(const Map& map, const WaitingOptions& options = {});

}  // namespace hmr
