#include "hmr/waiting_places.hpp"

#include <gtest/gtest.h>

#include <map>
#include <set>

namespace hmr {
namespace {

class WaitingPlacesTest : public ::testing::Test {
 protected:
  Fleet fleet = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  Map map = Map::load(std::string(HMR_DATA_DIR) + "/maps/hospital.map");
};

TEST_F(WaitingPlacesTest, SpreadsRobotsOverServicePlacesWithinTheirRoom) {
  const std::vector<LocationId> places = waiting_places(fleet, map);
  const std::vector<int> room = waiting_room(map);
  ASSERT_EQ(places.size(), fleet.robots().size());
  std::map<LocationId, int> waiting;
  for (const LocationId p : places) {
    if (p != kNoLocation) ++waiting[p];
  }
  int total_room = 0;
  for (std::size_t i = 0; i < room.size(); ++i) {
    const auto id = static_cast<LocationId>(i);
    if (map.distances().is_dock(id)) {
      EXPECT_EQ(room[i], 0) << map.location(id).name;  // docks are for charging
    }
    EXPECT_LE(waiting[id], room[i]) << map.location(id).name;
    total_room += room[i];
  }
  // Every place with room is used (80 robots want more than there is), the rest stay put.
  EXPECT_EQ(static_cast<int>(std::count_if(places.begin(), places.end(), [](LocationId p) { return p != kNoLocation; })),
            total_room);
}

TEST_F(WaitingPlacesTest, ASmallRoomHoldsFewerThanAWard) {
  const std::vector<int> room = waiting_room(map);
  EXPECT_LT(room[map.find("Washroom1")], room[map.find("GeneralWard3")]);  // a 3 m x 5 m room
  EXPECT_GE(room[map.find("Washroom1")], 0);
}

TEST_F(WaitingPlacesTest, TheFirstRobotsOfEveryClassWaitApart) {
  const std::vector<RobotId> robots = fleet.robots();
  const std::vector<LocationId> places = waiting_places(fleet, map);
  std::set<LocationId> firsts;
  for (std::size_t k = 0; k < robots.size(); ++k)
    if (robots[k].index == 0) firsts.insert(places[k]);
  EXPECT_EQ(firsts.size(), fleet.classes.size());
  EXPECT_FALSE(firsts.contains(kNoLocation));
}

}  // namespace
}  // namespace hmr
