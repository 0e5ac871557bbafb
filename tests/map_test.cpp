#include "hmr/map.hpp"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>
#include <unistd.h>

namespace hmr {
namespace {

namespace fs = std::filesystem;
constexpr double kSqrt2 = 1.41421356237309504880;
const fs::path kHospital = fs::path(HMR_DATA_DIR) / "maps" / "hospital.map";
const fs::path kTestData = HMR_TEST_DATA_DIR;

// A fresh folder per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("hmr_map_test_" + std::to_string(::getpid()) + "_" + info->test_suite_name() + "_" + info->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }
  fs::path write(const std::string& name, const std::string& content) const {
    std::ofstream(path_ / name, std::ios::binary) << content;
    return path_ / name;
  }

 private:
  fs::path path_;
};

// Expects `make()` to throw a MapError whose message contains every fragment.
template <typename F>
void expect_map_error(F make, std::initializer_list<std::string> fragments) {
  try {
    make();
    ADD_FAILURE() << "no MapError thrown; expected one mentioning '" << *fragments.begin() << "'";
  } catch (const MapError& e) {
    for (const std::string& f : fragments) EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
  }
}

// A valid 6 x 3 map with a gap at the top of the wall at column 3; `extra` is appended.
std::string small_map(const std::string& extra = "dock D 0 0\nlocation A 5 0\n") {
  return "hmr-map 1\n"
         "resolution 1.0\n"
         "origin 0 0\n"
         "grid 6 3\n"
         "......\n"
         "...#..\n"
         "...#..\n"
         "end\n" +
         extra;
}

double polyline_length(const std::vector<Eigen::Vector2d>& points) {
  double length = 0.0;
  for (std::size_t i = 1; i < points.size(); ++i) length += (points[i] - points[i - 1]).norm();
  return length;
}

// Waypoints of a named-point path are cell centres on straight or diagonal lines; walk them.
void expect_collision_free(const Map& map, const std::vector<Eigen::Vector2d>& points) {
  const OccupancyGrid& g = map.grid();
  for (std::size_t i = 1; i < points.size(); ++i) {
    const GridCell a = g.cell_of(points[i - 1]);
    const GridCell b = g.cell_of(points[i]);
    const int dx = b.col - a.col, dy = b.row - a.row;
    ASSERT_TRUE(dx == 0 || dy == 0 || std::abs(dx) == std::abs(dy));
    const int sx = (dx > 0) - (dx < 0), sy = (dy > 0) - (dy < 0);
    for (GridCell c = a; c != b;) {
      if (sx != 0 && sy != 0) {
        EXPECT_TRUE(g.free({c.col + sx, c.row}) && g.free({c.col, c.row + sy})) << "corner cut";
      }
      c = {c.col + sx, c.row + sy};
      EXPECT_TRUE(g.free(c)) << "path crosses a wall at " << c.col << "," << c.row;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The shipped hospital floor

TEST(HospitalMap, LoadsWithServiceLocationsAndThreeDocks) {
  const Map map = Map::load(kHospital);
  EXPECT_EQ(map.name(), "hospital");
  EXPECT_EQ(map.grid().width(), 52);
  EXPECT_EQ(map.grid().height(), 25);
  EXPECT_EQ(map.grid().resolution(), 1.0);
  std::size_t services = 0;
  for (const NamedLocation& l : map.locations()) services += l.kind == LocationKind::service;
  EXPECT_GE(services, 20u);
  EXPECT_EQ(map.dock_count(), 3u);
  for (const char* dock : {"Dock1", "Dock2", "Dock3"}) {
    const LocationId id = map.find(dock);
    ASSERT_NE(id, kNoLocation) << dock;
    EXPECT_EQ(map.location(id).kind, LocationKind::dock);
    EXPECT_TRUE(map.distances().is_dock(id));
  }
  for (const char* room : {"GeneralWard1", "OperationTheatre", "DoctorOffice1", "Store", "Pharmacy", "Lab",
                           "Washroom1", "WaitingRoom", "Reception", "Emergency", "ICU", "Radiology"})
    EXPECT_NE(map.find(room), kNoLocation) << room;
  EXPECT_EQ(map.find("Nowhere"), kNoLocation);
}

// The time it takes is printed, not asserted: tests run beside others on a shared machine.
TEST(HospitalMap, LoadsAndComputesTheDistanceTable) {
  const auto t0 = std::chrono::steady_clock::now();
  const Map map = Map::load(kHospital);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(map.distances().size(), map.locations().size());
  std::printf("[ figures  ] hospital map loaded, %zu x %zu distance table, in %.3f s\n", map.distances().size(),
              map.distances().size(), seconds);
  RecordProperty("load_ms", static_cast<int>(seconds * 1000));
}

TEST(HospitalMap, DistanceTableIsAMetricAboveTheStraightLine) {
  const Map map = Map::load(kHospital);
  const DistanceTable& d = map.distances();
  const auto n = static_cast<LocationId>(d.size());
  for (LocationId a = 0; a < n; ++a) {
    EXPECT_EQ(d.meters(a, a), 0.0);
    for (LocationId b = 0; b < n; ++b) {
      EXPECT_EQ(d.meters(a, b), d.meters(b, a));
      const double straight = (map.location(a).position - map.location(b).position).norm();
      EXPECT_GE(d.meters(a, b), straight - 1e-9) << d.name(a) << " - " << d.name(b);
      if (a != b) {
        EXPECT_GT(d.meters(a, b), 0.0);
      }
      for (LocationId c = 0; c < n; ++c)
        EXPECT_LE(d.meters(a, c), d.meters(a, b) + d.meters(b, c) + 1e-9) << d.name(a) << " " << d.name(b) << " " << d.name(c);
    }
  }
}

TEST(HospitalMap, PathsFollowTheFloorAndHaveTheTableLength) {
  const Map map = Map::load(kHospital);
  const DistanceTable& d = map.distances();
  for (LocationId a = 0; a < d.size(); ++a) {
    for (LocationId b = 0; b < d.size(); ++b) {
      const std::vector<Eigen::Vector2d> p = map.path(a, b);
      ASSERT_FALSE(p.empty());
      EXPECT_EQ(p.front(), map.location(a).position);
      EXPECT_EQ(p.back(), map.location(b).position);
      EXPECT_NEAR(polyline_length(p), d.meters(a, b), 1e-9);
      expect_collision_free(map, p);
    }
  }
  const LocationId a = map.find("Emergency"), b = map.find("GeneralWard3");
  std::vector<Eigen::Vector2d> back = map.path(b, a);
  std::reverse(back.begin(), back.end());
  EXPECT_EQ(back, map.path(a, b));
  EXPECT_THROW((void)map.path(a, static_cast<LocationId>(d.size())), std::out_of_range);
}

TEST(HospitalMap, RosCopyGivesTheSameDistanceTable) {
  const Map text = Map::load(kHospital);
  const Map ros = Map::load(fs::path(HMR_DATA_DIR) / "maps" / "hospital.yaml");
  // The ROS files are generated from the text map; they must not drift apart.
  ASSERT_EQ(ros.grid().width(), text.grid().width());
  ASSERT_EQ(ros.grid().height(), text.grid().height());
  for (int row = 0; row < text.grid().height(); ++row)
    for (int col = 0; col < text.grid().width(); ++col)
      ASSERT_EQ(ros.grid().free({col, row}), text.grid().free({col, row})) << col << "," << row;
  ASSERT_EQ(ros.distances().size(), text.distances().size());
  for (LocationId a = 0; a < text.distances().size(); ++a) {
    EXPECT_EQ(ros.distances().name(a), text.distances().name(a));
    EXPECT_EQ(ros.distances().is_dock(a), text.distances().is_dock(a));
    for (LocationId b = 0; b < text.distances().size(); ++b)
      EXPECT_NEAR(ros.distances().meters(a, b), text.distances().meters(a, b), 1e-9);
  }
}

// ---------------------------------------------------------------------------------------------
// Distances and planning on small maps

TEST(Map, HandCheckedDistances) {
  const Map map = Map::load(kTestData / "tiny.map");
  const DistanceTable& d = map.distances();
  EXPECT_NEAR(d.meters(map.find("Home"), map.find("Top")), 5.0, 1e-12);
  EXPECT_NEAR(d.meters(map.find("West"), map.find("East")), 6.0 + 2.0 * kSqrt2, 1e-12);
  EXPECT_EQ(d.nearest_dock(map.find("East")), map.find("Home"));
  EXPECT_EQ(map.location(map.find("Top")).position, Eigen::Vector2d(5.5, 4.5));
}

TEST(Map, DistancesAreInMetresAtAnyResolution) {
  const Map map = Map::from_text(
      "hmr-map 1\nresolution 0.5\norigin -1 2\ngrid 7 1\n.......\nend\ndock A 0 0\nlocation B 5 0\n", "half.map");
  EXPECT_NEAR(map.distances().meters(0, 1), 2.5, 1e-12);
  EXPECT_EQ(map.location(1).position, Eigen::Vector2d(-1.0 + 0.5 * 5.5, 2.0 + 0.5 * 0.5));
  EXPECT_EQ(map.name(), "half");
}

TEST(Map, PlansBetweenArbitraryFreePoints) {
  const Map map = Map::load(kTestData / "tiny.map");
  const Eigen::Vector2d from(1.2, 0.3), to(5.9, 0.1);
  const auto p = map.plan(from, to);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->front(), from);
  EXPECT_EQ(p->back(), to);
  // Interior waypoints are the cell centres of the shortest cell path.
  std::vector<Eigen::Vector2d> inner(p->begin() + 1, p->end() - 1);
  EXPECT_NEAR(polyline_length(inner), 6.0 + 2.0 * kSqrt2, 1e-9);  // cells (1,0) -> (5,0), as West -> East
  expect_collision_free(map, inner);

  EXPECT_FALSE(map.plan(from, Eigen::Vector2d(3.5, 1.5)));    // inside the wall
  EXPECT_FALSE(map.plan(from, Eigen::Vector2d(-0.5, 1.0)));   // outside the grid
  const auto same = map.plan(from, Eigen::Vector2d(1.7, 0.9));  // same cell
  ASSERT_TRUE(same);
  EXPECT_EQ(same->front(), from);
  EXPECT_EQ(same->back(), Eigen::Vector2d(1.7, 0.9));
}

// Where an idle robot parked off its place is free from (robot_agent): along the floor, not
// through walls. A point in ICU, 3.3 m from its point and 2.7 m from Sterilisation's through the wall.
TEST(Map, TheNearestPlaceIsNearestAlongTheFloor) {
  const Map map = Map::load(kHospital);
  const Eigen::Vector2d in_icu(12.8, 12.5);
  ASSERT_LT((map.location(map.find("Sterilisation")).position - in_icu).norm(),
            (map.location(map.find("ICU")).position - in_icu).norm());
  const auto nearest = map.nearest_along_floor(in_icu);
  ASSERT_TRUE(nearest);
  EXPECT_EQ(nearest->id, map.find("ICU"));
  EXPECT_NEAR(nearest->meters, 3.3, 1e-9);  // in a straight line: ICU's point is in the same row
  EXPECT_EQ(map.nearest_along_floor(Eigen::Vector2d(15.4, 20.6))->id, map.find("GeneralWard2"));
  EXPECT_FALSE(map.nearest_along_floor(Eigen::Vector2d(10.5, 21.5)));  // in the wall between the wards
}

TEST(Map, PlanReportsNoPathAcrossASplitFloor) {
  // The right-hand pocket holds no named point, so the map loads, but nothing reaches the pocket.
  const Map map = Map::from_text("hmr-map 1\nresolution 1\norigin 0 0\ngrid 5 1\n..#..\nend\ndock D 0 0\n", "split");
  EXPECT_FALSE(map.plan({0.5, 0.5}, {4.5, 0.5}));
  EXPECT_TRUE(map.plan({0.5, 0.5}, {1.5, 0.5}));
}

TEST(Map, FromGridChecksThePoints) {
  OccupancyGrid g(4, 1);
  g.set_free({2, 0}, false);
  const auto at = [&](const char* name, LocationKind kind, int col) {
    return NamedLocation{name, kind, {col, 0}, g.center_of({col, 0})};
  };
  const Map ok = Map::from_grid("line", g, {at("D", LocationKind::dock, 0), at("S", LocationKind::service, 1)});
  EXPECT_NEAR(ok.distances().meters(0, 1), 1.0, 1e-12);
  expect_map_error([&] { Map::from_grid("x", g, {at("D", LocationKind::dock, 0), at("S", LocationKind::service, 3)}); },
                   {"<grid>", "'S' is not reachable from 'D'"});
  NamedLocation off = at("S", LocationKind::service, 1);
  off.position = g.center_of({0, 0});
  expect_map_error([&] { Map::from_grid("x", g, {at("D", LocationKind::dock, 0), off}); }, {"not inside its cell"});
}

// ---------------------------------------------------------------------------------------------
// The octree

TEST(MapOctree, WallsAreOccupiedAndFloorIsFree) {
  const Map map = Map::load(kTestData / "tiny.map");
  const octomap::OcTree& tree = map.octree();
  EXPECT_DOUBLE_EQ(tree.getResolution(), 1.0);
  for (int row = 0; row < map.grid().height(); ++row) {
    for (int col = 0; col < map.grid().width(); ++col) {
      const Eigen::Vector2d c = map.grid().center_of({col, row});
      for (double z : {0.5, 1.5}) {
        const octomap::OcTreeNode* node = tree.search(c.x(), c.y(), z);
        ASSERT_NE(node, nullptr) << col << "," << row << " z " << z;
        EXPECT_EQ(tree.isNodeOccupied(node), !map.grid().free({col, row})) << col << "," << row << " z " << z;
      }
      EXPECT_EQ(tree.search(c.x(), c.y(), 2.5), nullptr);  // unknown above the ~2 m walls
      EXPECT_EQ(tree.search(c.x(), c.y(), -0.5), nullptr);
    }
  }
  EXPECT_EQ(&map.octree(), &tree);  // built once
}

TEST(MapOctree, WallsAreAboutTwoMetresHighAtAnyResolution) {
  const Map map = Map::from_text("hmr-map 1\nresolution 0.25\norigin 0 0\ngrid 4 2\n#...\n....\nend\ndock D 1 0\n", "fine");
  const octomap::OcTree& tree = map.octree();
  const Eigen::Vector2d wall = map.grid().center_of({0, 1});
  for (double z = 0.125; z < 2.0; z += 0.25) {
    const octomap::OcTreeNode* node = tree.search(wall.x(), wall.y(), z);
    ASSERT_NE(node, nullptr) << z;
    EXPECT_TRUE(tree.isNodeOccupied(node)) << z;
  }
  EXPECT_EQ(tree.search(wall.x(), wall.y(), 2.125), nullptr);
}

TEST(MapOctree, BinaryFileRoundTrip) {
  const TempDir tmp;
  const Map map = Map::load(kHospital);
  const fs::path file = tmp.path() / "hospital.bt";
  map.write_octree(file);
  octomap::OcTree back(0.1);
  ASSERT_TRUE(back.readBinary(file.string()));
  EXPECT_DOUBLE_EQ(back.getResolution(), 1.0);
  EXPECT_EQ(back.getNumLeafNodes(), map.octree().getNumLeafNodes());
  const Eigen::Vector2d wall = map.grid().center_of({0, 0});
  const Eigen::Vector2d floor = map.location(map.find("Reception")).position;
  ASSERT_NE(back.search(wall.x(), wall.y(), 0.5), nullptr);
  EXPECT_TRUE(back.isNodeOccupied(back.search(wall.x(), wall.y(), 0.5)));
  ASSERT_NE(back.search(floor.x(), floor.y(), 0.5), nullptr);
  EXPECT_FALSE(back.isNodeOccupied(back.search(floor.x(), floor.y(), 0.5)));
  expect_map_error([&] { map.write_octree(tmp.path() / "no" / "such" / "dir.bt"); }, {"cannot write"});
}

// ---------------------------------------------------------------------------------------------
// Errors in our text format: each names the source, the line and the problem

TEST(MapTextErrors, UnknownKeyword) {
  expect_map_error([] { Map::from_text(small_map("dock D 0 0\ncolour red\n"), "k.map"); },
                   {"k.map:10:", "unknown keyword 'colour'"});
}

TEST(MapTextErrors, BadGridRowLength) {
  expect_map_error([] { Map::from_text("hmr-map 1\nresolution 1\norigin 0 0\ngrid 4 2\n....\n...\nend\n", "r.map"); },
                   {"r.map:6:", "grid row 2 has 3 cells, expected 4"});
  expect_map_error([] { Map::from_text("hmr-map 1\nresolution 1\norigin 0 0\ngrid 4 2\n....\nend\n", "r.map"); },
                   {"r.map:6:", "grid ended after 1 rows, expected 2"});
  expect_map_error([] { Map::from_text("hmr-map 1\nresolution 1\norigin 0 0\ngrid 2 1\n..\n..\nend\n", "r.map"); },
                   {"r.map:6:", "expected 'end'"});
  expect_map_error([] { Map::from_text("hmr-map 1\nresolution 1\norigin 0 0\ngrid 2 1\n.x\nend\n", "r.map"); },
                   {"r.map:5:", "unexpected character 'x'"});
  expect_map_error([] { Map::from_text("hmr-map 1\nresolution 1\norigin 0 0\ngrid 2 2\n..\n", "r.map"); },
                   {"r.map", "file ended inside the grid"});
}

TEST(MapTextErrors, LocationOutsideTheGrid) {
  expect_map_error([] { Map::from_text(small_map("dock D 0 0\nlocation Far 6 1\n"), "o.map"); },
                   {"o.map:10:", "location 'Far' at cell (6, 1) is outside the 6x3 grid"});
  expect_map_error([] { Map::from_text(small_map("dock D 0 -1\n"), "o.map"); }, {"o.map:9:", "outside"});
}

TEST(MapTextErrors, LocationInsideAWall) {
  expect_map_error([] { Map::from_text(small_map("dock D 0 0\nlocation Brick 3 1\n"), "w.map"); },
                   {"w.map:10:", "location 'Brick' at cell (3, 1) is inside a wall"});
}

TEST(MapTextErrors, DuplicateName) {
  expect_map_error([] { Map::from_text(small_map("dock D 0 0\nlocation A 4 0\nlocation A 5 0\n"), "d.map"); },
                   {"d.map:11:", "duplicate location name 'A'", "d.map:10"});
  expect_map_error([] { Map::from_text(small_map("dock D 0 0\nlocation A 0 0\n"), "d.map"); },
                   {"d.map:10:", "shares cell (0, 0) with 'D'"});
}

TEST(MapTextErrors, NoDock) {
  expect_map_error([] { Map::from_text(small_map("location A 0 0\n"), "n.map"); }, {"n.map:", "the map has no dock"});
  expect_map_error([] { Map::from_text(small_map(""), "n.map"); }, {"no dock"});
}

TEST(MapTextErrors, UnreachableLocation) {
  const std::string walled_in =
      "hmr-map 1\nresolution 1\norigin 0 0\ngrid 5 3\n"
      "..#..\n"
      "..#..\n"
      "..#..\n"
      "end\n"
      "dock Dock1 0 0\nlocation Ward 1 2\nlocation Island 4 1\n";
  expect_map_error([&] { Map::from_text(walled_in, "u.map"); }, {"u.map", "location 'Island' is not reachable from 'Dock1'"});
  // A diagonal gap between two wall corners does not connect: no corner cutting.
  const std::string pinch = "hmr-map 1\nresolution 1\norigin 0 0\ngrid 2 2\n.#\n#.\nend\ndock A 0 1\nlocation B 1 0\n";
  expect_map_error([&] { Map::from_text(pinch, "p.map"); }, {"location 'B' is not reachable from 'A'"});
}

TEST(MapTextErrors, HeaderAndSettings) {
  expect_map_error([] { Map::from_text("resolution 1\n", "h.map"); }, {"h.map:1:", "expected the header 'hmr-map 1'"});
  expect_map_error([] { Map::from_text("# only a comment\n\n", "h.map"); }, {"h.map:", "empty map"});
  expect_map_error([] { Map::from_text("hmr-map 2\n", "h.map"); }, {"h.map:1:", "unsupported format version '2'"});
  expect_map_error([] { Map::from_text("hmr-map 1\nresolution -1\n", "h.map"); }, {"h.map:2:", "resolution"});
  expect_map_error([] { Map::from_text("hmr-map 1\nresolution 1\nresolution 1\n", "h.map"); },
                   {"h.map:3:", "duplicate 'resolution'"});
  expect_map_error([] { Map::from_text("hmr-map 1\norigin 0\n", "h.map"); }, {"h.map:2:", "'origin' expects"});
  expect_map_error([] { Map::from_text("hmr-map 1\norigin 0 0\ngrid 1 1\n.\nend\ndock D 0 0\n", "h.map"); },
                   {"h.map:", "missing 'resolution'"});
  expect_map_error([] { Map::from_text(small_map("dock D 0 x\n"), "h.map"); }, {"h.map:9:", "whole numbers"});
  expect_map_error([] { Map::from_text(small_map("dock Bad/Name 0 0\n"), "h.map"); }, {"h.map:9:", "invalid location name"});
}

TEST(MapTextErrors, CommentsAndBlankLinesAreAllowedOutsideTheGrid) {
  const Map map = Map::from_text(
      "# comment\n\nhmr-map 1   # version\nname  t\n  resolution 2 # metres\norigin 0 0\ngrid 2 1\n..\nend\n\n"
      "# points\ndock D 0 0 # here\nlocation L 1 0\n",
      "c.map");
  EXPECT_EQ(map.name(), "t");
  EXPECT_NEAR(map.distances().meters(0, 1), 2.0, 1e-12);
}

TEST(MapLoad, UnknownFormatOrMissingFile) {
  const TempDir tmp;
  expect_map_error([&] { Map::load(tmp.write("m.txt", "")); }, {"m.txt", "unknown map format '.txt'"});
  expect_map_error([&] { Map::load(tmp.path() / "absent.map"); }, {"absent.map", "cannot open"});
  expect_map_error([&] { Map::load(tmp.path() / "absent.yaml"); }, {"absent.yaml", "cannot open"});
}

// ---------------------------------------------------------------------------------------------
// ROS map_server maps

TEST(RosMap, ImageRowZeroIsTheTopAndOriginIsTheLowerLeftCorner) {
  const Map map = Map::load(kTestData / "asym.yaml");
  const OccupancyGrid& g = map.grid();
  EXPECT_EQ(map.name(), "asym");
  ASSERT_EQ(g.width(), 4);
  ASSERT_EQ(g.height(), 3);
  EXPECT_EQ(g.resolution(), 0.5);
  EXPECT_EQ(g.origin(), Eigen::Vector2d(10.0, -2.0));
  EXPECT_FALSE(g.free({0, 2}));  // top-left pixel: black
  EXPECT_FALSE(g.free({1, 2}));  // unknown (205) counts as occupied
  EXPECT_FALSE(g.free({3, 0}));  // bottom-right pixel: black
  EXPECT_TRUE(g.free({0, 0}));
  EXPECT_TRUE(g.free({3, 2}));
  EXPECT_EQ(g.free_count(), 9u);
  // The side file's world points land in their cells and keep their exact positions.
  const NamedLocation& corner = map.location(map.find("Corner"));
  EXPECT_EQ(corner.cell, (GridCell{3, 2}));
  EXPECT_EQ(corner.position, Eigen::Vector2d(11.8, -0.6));
  EXPECT_EQ(map.location(map.find("Dock")).kind, LocationKind::dock);
  // (0,0) -> (1,1) -> (2,1) -> (3,2): the direct diagonal would cut the unknown cell's corner.
  EXPECT_NEAR(map.distances().meters(0, 1), 0.5 * (1.0 + 2.0 * kSqrt2), 1e-12);
}

TEST(RosMap, NegateAndBinaryPgmAndNamedSideFile) {
  const TempDir tmp;
  // The same picture as asym.pgm, inverted (negate: 1 reads white as occupied), in binary P5.
  std::string pgm = "P5\n4 3\n255\n";
  for (int v : {255, 50, 1, 1, 1, 1, 1, 1, 1, 1, 1, 255}) pgm.push_back(static_cast<char>(v));
  tmp.write("inv.pgm", pgm);
  tmp.write("points.json", R"({"locations":[{"name":"Dock","kind":"dock","x":10.25,"y":-1.75},
                                             {"name":"Corner","kind":"service","x":11.8,"y":-0.6}]})");
  const fs::path yaml = tmp.write("inv.yaml",
                                  "image: inv.pgm\nresolution: 0.5\norigin: [10, -2, 0]\nnegate: 1\n"
                                  "occupied_thresh: 0.65\nfree_thresh: 0.196\nhmr_locations: points.json\n");
  const Map inv = Map::load(yaml);
  const Map ref = Map::load(kTestData / "asym.yaml");
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 4; ++col) EXPECT_EQ(inv.grid().free({col, row}), ref.grid().free({col, row})) << col << "," << row;
  EXPECT_NEAR(inv.distances().meters(0, 1), ref.distances().meters(0, 1), 1e-12);
}

TEST(RosMap, ExportRoundTrip) {
  const TempDir tmp;
  const Map original = Map::from_text(
      "hmr-map 1\nname ward\nresolution 0.5\norigin -3.25 7\ngrid 5 4\n"
      "#....\n"
      "..#..\n"
      "..#..\n"
      ".....\n"
      "end\n"
      "dock D 0 0\nlocation A 4 3\nlocation B 1 2\n",
      "ward.map");
  original.write_ros(tmp.path() / "out" / "ward");
  for (const char* f : {"ward.yaml", "ward.pgm", "ward.locations.json"}) EXPECT_TRUE(fs::exists(tmp.path() / "out" / f)) << f;
  const Map back = Map::load(tmp.path() / "out" / "ward.yaml");
  EXPECT_EQ(back.name(), "ward");
  ASSERT_EQ(back.grid().width(), 5);
  ASSERT_EQ(back.grid().height(), 4);
  EXPECT_EQ(back.grid().resolution(), 0.5);
  EXPECT_EQ(back.grid().origin(), original.grid().origin());
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 5; ++col) EXPECT_EQ(back.grid().free({col, row}), original.grid().free({col, row}));
  ASSERT_EQ(back.locations().size(), 3u);
  for (LocationId i = 0; i < 3; ++i) {
    EXPECT_EQ(back.location(i).name, original.location(i).name);
    EXPECT_EQ(back.location(i).kind, original.location(i).kind);
    EXPECT_EQ(back.location(i).cell, original.location(i).cell);
    EXPECT_EQ(back.location(i).position, original.location(i).position);
    for (LocationId j = 0; j < 3; ++j)
      EXPECT_NEAR(back.distances().meters(i, j), original.distances().meters(i, j), 1e-9);
  }
}

TEST(RosMap, Errors) {
  const TempDir tmp;
  const std::string good_yaml = "image: m.pgm\nresolution: 1\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
  tmp.write("m.pgm", "P2\n3 1\n255\n254 254 254\n");
  const auto load_with = [&](const std::string& yaml, const std::string& json) {
    tmp.write("m.yaml", yaml);
    tmp.write("m.locations.json", json);
    return Map::load(tmp.path() / "m.yaml");
  };
  const std::string good_json = R"({"locations":[{"name":"D","kind":"dock","x":0.5,"y":0.5}]})";
  EXPECT_NO_THROW(load_with(good_yaml, good_json));

  expect_map_error([&] { load_with("resolution: 1\n", good_json); }, {"m.yaml", "missing key 'image'"});
  expect_map_error([&] { load_with(good_yaml + "mode: raw\n", good_json); }, {"m.yaml", "unsupported mode 'raw'"});
  expect_map_error([&] { load_with("image: m.pgm\nresolution: 1\norigin: [0, 0, 0.5]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
                                   good_json); },
                   {"m.yaml", "yaw"});
  expect_map_error([&] { load_with("image: [", good_json); }, {"m.yaml", "invalid YAML"});
  expect_map_error([&] { load_with(good_yaml, "{"); }, {"m.locations.json", "invalid JSON"});
  expect_map_error([&] { load_with(good_yaml, R"({"locations":[{"name":"D","kind":"dock","x":0.5}]})"); },
                   {"m.locations.json", "missing 'y'"});
  expect_map_error([&] { load_with(good_yaml, R"({"locations":[{"name":"D","kind":"charger","x":0.5,"y":0.5}]})"); },
                   {"m.locations.json", "kind must be"});
  expect_map_error([&] { load_with(good_yaml, R"({"locations":[{"name":"D","kind":"dock","x":3.5,"y":0.5}]})"); },
                   {"m.locations.json", "'D'", "outside"});
  expect_map_error([&] { load_with(good_yaml, R"({"locations":[{"name":"S","kind":"service","x":1.5,"y":0.5}]})"); },
                   {"m.yaml", "no dock"});
  tmp.write("m.pgm", "P2\n3 1\n255\n254 0 254\n");
  expect_map_error([&] { load_with(good_yaml, R"({"locations":[{"name":"D","kind":"dock","x":1.5,"y":0.5}]})"); },
                   {"m.locations.json", "inside a wall"});
  expect_map_error([&] { load_with(good_yaml, R"({"locations":[{"name":"D","kind":"dock","x":0.5,"y":0.5},
                                                                {"name":"S","kind":"service","x":2.5,"y":0.5}]})"); },
                   {"m.yaml", "location 'S' is not reachable from 'D'"});
  tmp.write("m.pgm", "\x89PNG\r\n");
  expect_map_error([&] { load_with(good_yaml, good_json); }, {"m.pgm", "not a PGM image"});
  tmp.write("m.pgm", "P5\n3 1\n255\n\xfe");
  expect_map_error([&] { load_with(good_yaml, good_json); }, {"m.pgm", "truncated"});
  tmp.write("m.pgm", "P2\n3 1\n65535\n1 2 3\n");
  expect_map_error([&] { load_with(good_yaml, good_json); }, {"m.pgm", "8-bit"});
  fs::remove(tmp.path() / "m.pgm");
  expect_map_error([&] { load_with(good_yaml, good_json); }, {"m.pgm", "cannot open"});
}

}  // namespace
}  // namespace hmr
