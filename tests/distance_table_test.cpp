#include "hmr/distance_table.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace hmr {
namespace {

// A line of four points: Dock0 - A - B - Dock3, 10 m apart.
DistanceTable line_table() {
  std::vector<double> m(16);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) m[static_cast<std::size_t>(i * 4 + j)] = 10.0 * std::abs(i - j);
  return DistanceTable({"Dock0", "A", "B", "Dock3"}, {true, false, false, true}, m);
}

TEST(DistanceTable, LooksUpDistancesNamesAndDocks) {
  const DistanceTable t = line_table();
  EXPECT_EQ(t.size(), 4u);
  EXPECT_EQ(t.meters(0, 3), 30.0);
  EXPECT_EQ(t.meters(2, 1), 10.0);
  EXPECT_EQ(t.meters(1, 1), 0.0);
  EXPECT_EQ(t.name(2), "B");
  EXPECT_TRUE(t.is_dock(0));
  EXPECT_FALSE(t.is_dock(1));
  EXPECT_EQ(t.docks(), (std::vector<LocationId>{0, 3}));
  EXPECT_EQ(t.find("B"), 2);
  EXPECT_EQ(t.find("Nowhere"), kNoLocation);
  EXPECT_EQ(t.find(""), kNoLocation);
}

TEST(DistanceTable, NearestDock) {
  const DistanceTable t = line_table();
  EXPECT_EQ(t.nearest_dock(1), 0);
  EXPECT_EQ(t.nearest_dock(2), 3);
  EXPECT_EQ(t.meters_to_nearest_dock(2), 10.0);
  // A dock is its own nearest dock.
  EXPECT_EQ(t.nearest_dock(3), 3);
  EXPECT_EQ(t.meters_to_nearest_dock(3), 0.0);
}

TEST(DistanceTable, NearestDockTieGoesToTheLowestId) {
  // M sits halfway between the docks D1 (id 2) and D0 (id 0).
  const DistanceTable t({"D0", "M", "D1"}, {true, false, true}, {0, 5, 10,  //
                                                                  5, 0, 5,   //
                                                                  10, 5, 0});
  EXPECT_EQ(t.nearest_dock(1), 0);
}

TEST(DistanceTable, EmptyTableIsAllowed) {
  const DistanceTable t;
  EXPECT_EQ(t.size(), 0u);
  EXPECT_TRUE(t.docks().empty());
  EXPECT_EQ(t.find("A"), kNoLocation);
}

TEST(DistanceTable, RejectsInconsistentSizes) {
  EXPECT_THROW(DistanceTable({"A", "B"}, {true}, {0, 1, 1, 0}), std::invalid_argument);
  EXPECT_THROW(DistanceTable({"A", "B"}, {true, false}, {0, 1, 1}), std::invalid_argument);
}

TEST(DistanceTable, RejectsNonFiniteOrNegativeDistances) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(DistanceTable({"A", "B"}, {true, false}, {0, inf, inf, 0}), std::invalid_argument);
  EXPECT_THROW(DistanceTable({"A", "B"}, {true, false}, {0, -1, -1, 0}), std::invalid_argument);
  EXPECT_THROW(DistanceTable({"A", "B"}, {true, false}, {0, std::nan(""), 1, 0}), std::invalid_argument);
}

TEST(DistanceTable, RejectsAsymmetricOrNonZeroDiagonal) {
  EXPECT_THROW(DistanceTable({"A", "B"}, {true, false}, {0, 1, 2, 0}), std::invalid_argument);
  EXPECT_THROW(DistanceTable({"A", "B"}, {true, false}, {1, 1, 1, 0}), std::invalid_argument);
}

TEST(DistanceTable, RejectsAMapWithoutDock) {
  EXPECT_THROW(DistanceTable({"A", "B"}, {false, false}, {0, 1, 1, 0}), std::invalid_argument);
}

TEST(DistanceTable, RejectsDuplicateNames) {
  EXPECT_THROW(DistanceTable({"A", "A"}, {true, false}, {0, 1, 1, 0}), std::invalid_argument);
}

}  // namespace
}  // namespace hmr
