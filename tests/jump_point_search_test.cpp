#include "hmr/jump_point_search.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <optional>
#include <queue>
#include <string>
#include <vector>

namespace hmr {
namespace {

constexpr double kSqrt2 = 1.41421356237309504880;

// Rows are given top first, as they are drawn; '#' is a wall.
OccupancyGrid grid_from_rows(const std::vector<std::string>& rows) {
  const int height = static_cast<int>(rows.size());
  OccupancyGrid grid(static_cast<int>(rows.front().size()), height);
  for (int t = 0; t < height; ++t)
    for (int col = 0; col < grid.width(); ++col)
      grid.set_free({col, height - 1 - t}, rows[static_cast<std::size_t>(t)][static_cast<std::size_t>(col)] != '#');
  return grid;
}

bool diagonal_allowed(const OccupancyGrid& g, GridCell from, int dx, int dy) {
  return g.free({from.col + dx, from.row}) && g.free({from.col, from.row + dy});
}

// Reference: plain Dijkstra over all 8 moves with the same no-corner-cutting rule.
std::optional<double> dijkstra_cost(const OccupancyGrid& g, GridCell start, GridCell goal) {
  if (!g.free(start) || !g.free(goal)) return std::nullopt;
  std::vector<double> dist(static_cast<std::size_t>(g.width() * g.height()), std::numeric_limits<double>::infinity());
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  dist[g.index(start)] = 0.0;
  open.push({0.0, static_cast<int>(g.index(start))});
  while (!open.empty()) {
    const auto [d, v] = open.top();
    open.pop();
    if (d > dist[static_cast<std::size_t>(v)]) continue;
    const GridCell c{v % g.width(), v / g.width()};
    if (c == goal) return d;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const GridCell n{c.col + dx, c.row + dy};
        if (!g.free(n)) continue;
        if (dx != 0 && dy != 0 && !diagonal_allowed(g, c, dx, dy)) continue;
        const double nd = d + (dx != 0 && dy != 0 ? kSqrt2 : 1.0);
        if (nd < dist[g.index(n)]) {
          dist[g.index(n)] = nd;
          open.push({nd, static_cast<int>(g.index(n))});
        }
      }
    }
  }
  return std::nullopt;
}

// Checks that the waypoints are joined by straight or diagonal lines over free cells, without cutting
// corners, and that their length is the reported cost. Returns that length.
double check_path(const OccupancyGrid& g, const GridPath& path, GridCell start, GridCell goal) {
  EXPECT_FALSE(path.waypoints.empty());
  if (path.waypoints.empty()) return -1.0;
  EXPECT_EQ(path.waypoints.front(), start);
  EXPECT_EQ(path.waypoints.back(), goal);
  double length = 0.0;
  for (std::size_t i = 1; i < path.waypoints.size(); ++i) {
    const GridCell a = path.waypoints[i - 1];
    const GridCell b = path.waypoints[i];
    const int dx = b.col - a.col;
    const int dy = b.row - a.row;
    EXPECT_TRUE((dx != 0 || dy != 0) && (dx == 0 || dy == 0 || std::abs(dx) == std::abs(dy)))
        << "segment " << i << " is not a straight or diagonal line";
    const int steps = std::max(std::abs(dx), std::abs(dy));
    const int sx = (dx > 0) - (dx < 0);
    const int sy = (dy > 0) - (dy < 0);
    GridCell c = a;
    for (int s = 0; s < steps; ++s) {
      if (sx != 0 && sy != 0) {
        EXPECT_TRUE(diagonal_allowed(g, c, sx, sy)) << "corner cut at " << c.col << "," << c.row;
      }
      c = {c.col + sx, c.row + sy};
      EXPECT_TRUE(g.free(c)) << "path enters blocked cell " << c.col << "," << c.row;
      length += (sx != 0 && sy != 0) ? kSqrt2 : 1.0;
    }
  }
  EXPECT_NEAR(length, path.cost_cells, 1e-9);
  return length;
}

// SplitMix64: seeded and identical on every platform, unlike the standard distributions.
struct Rng {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  int below(int n) { return static_cast<int>(next() % static_cast<std::uint64_t>(n)); }
  double unit() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

TEST(JumpPointSearch, StraightLine) {
  const OccupancyGrid g(10, 3);
  const auto path = jump_point_search(g, {1, 1}, {6, 1});
  ASSERT_TRUE(path);
  EXPECT_DOUBLE_EQ(path->cost_cells, 5.0);
  EXPECT_EQ(path->waypoints, (std::vector<GridCell>{{1, 1}, {6, 1}}));
}

TEST(JumpPointSearch, DiagonalThenStraightIsOctile) {
  const OccupancyGrid g(20, 20);
  const auto path = jump_point_search(g, {0, 0}, {10, 4});
  ASSERT_TRUE(path);
  EXPECT_NEAR(path->cost_cells, 6.0 + 4.0 * kSqrt2, 1e-12);
  check_path(g, *path, {0, 0}, {10, 4});
}

TEST(JumpPointSearch, AroundAWallWithoutCuttingItsCorner) {
  const OccupancyGrid g = grid_from_rows({
      ".......",
      ".......",
      "...#...",
      "...#...",
      "...#...",
  });
  const auto path = jump_point_search(g, {1, 0}, {5, 0});
  ASSERT_TRUE(path);
  // Up beside the wall, two straight steps across its top, down again: cutting the top corner
  // diagonally would give 4 + 2*sqrt(2) instead.
  EXPECT_NEAR(path->cost_cells, 6.0 + 2.0 * kSqrt2, 1e-12);
  check_path(g, *path, {1, 0}, {5, 0});
}

TEST(JumpPointSearch, DiagonalGapBetweenTwoWallCornersIsClosed) {
  const OccupancyGrid g = grid_from_rows({
      "..#",
      "#..",
  });
  // Both diagonals at the pinch would cut a wall corner, so the path steps around: 3, not 1 + sqrt(2).
  const auto path = jump_point_search(g, {0, 1}, {2, 0});
  ASSERT_TRUE(path);
  EXPECT_NEAR(path->cost_cells, 3.0, 1e-12);
  check_path(g, *path, {0, 1}, {2, 0});
  const OccupancyGrid pinch = grid_from_rows({
      ".#",
      "#.",
  });
  EXPECT_FALSE(jump_point_search(pinch, {0, 1}, {1, 0}));
}

TEST(JumpPointSearch, NoPath) {
  const OccupancyGrid g = grid_from_rows({
      "..#..",
      "..#..",
      "..#..",
  });
  EXPECT_FALSE(jump_point_search(g, {0, 1}, {4, 1}));
}

TEST(JumpPointSearch, StartEqualsGoal) {
  const OccupancyGrid g(4, 4);
  const auto path = jump_point_search(g, {2, 3}, {2, 3});
  ASSERT_TRUE(path);
  EXPECT_EQ(path->waypoints, (std::vector<GridCell>{{2, 3}}));
  EXPECT_EQ(path->cost_cells, 0.0);
}

TEST(JumpPointSearch, BlockedOrOutsideEndpoints) {
  OccupancyGrid g(5, 5);
  g.set_free({2, 2}, false);
  EXPECT_FALSE(jump_point_search(g, {2, 2}, {0, 0}));
  EXPECT_FALSE(jump_point_search(g, {0, 0}, {2, 2}));
  EXPECT_FALSE(jump_point_search(g, {2, 2}, {2, 2}));
  EXPECT_FALSE(jump_point_search(g, {-1, 0}, {0, 0}));
  EXPECT_FALSE(jump_point_search(g, {0, 0}, {5, 0}));
}

TEST(JumpPointSearch, ReusedSearchGivesTheSameAnswers) {
  const OccupancyGrid g = grid_from_rows({
      "..........",
      ".####.###.",
      ".#......#.",
      ".#.####.#.",
      "...#......",
  });
  JumpPointSearch search(g);
  for (int round = 0; round < 3; ++round) {
    const auto a = search.find({0, 0}, {4, 2});
    const auto none = search.find({0, 0}, {1, 1});  // (1,1) is a wall
    const auto b = search.find({9, 0}, {0, 4});
    ASSERT_TRUE(a && b);
    EXPECT_FALSE(none);
    EXPECT_NEAR(a->cost_cells, *dijkstra_cost(g, {0, 0}, {4, 2}), 1e-9);
    EXPECT_NEAR(b->cost_cells, *dijkstra_cost(g, {9, 0}, {0, 4}), 1e-9);
  }
}

TEST(JumpPointSearch, ReverseQueryHasBitIdenticalCost) {
  Rng rng{7};
  OccupancyGrid g(40, 30);
  for (int i = 0; i < 300; ++i) g.set_free({rng.below(40), rng.below(30)}, false);
  g.set_free({0, 0}, true);
  g.set_free({39, 29}, true);
  const auto there = jump_point_search(g, {0, 0}, {39, 29});
  const auto back = jump_point_search(g, {39, 29}, {0, 0});
  ASSERT_TRUE(there && back);
  EXPECT_EQ(there->cost_cells, back->cost_cells);
}

// Random grids of several sizes and wall densities, plus corridor-like ones: the cost must match
// Dijkstra's exactly and the waypoints must be a valid path of that cost.
TEST(JumpPointSearch, MatchesDijkstraOnRandomGrids) {
  Rng rng{20120522};
  int compared = 0;
  int reachable = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int width = 1 + rng.below(60);
    const int height = 1 + rng.below(60);
    OccupancyGrid g(width, height);
    if (trial % 4 == 3) {
      // Rooms and corridors: long walls with gaps, where forced neighbours matter most.
      for (int k = 0; k < (width + height) / 4; ++k) {
        const bool vertical = rng.below(2) == 0;
        const int at = rng.below(vertical ? width : height);
        for (int s = 0; s < (vertical ? height : width); ++s)
          if (rng.unit() > 0.12) g.set_free(vertical ? GridCell{at, s} : GridCell{s, at}, false);
      }
    } else {
      const double density = 0.05 + 0.4 * rng.unit();
      for (int row = 0; row < height; ++row)
        for (int col = 0; col < width; ++col)
          if (rng.unit() < density) g.set_free({col, row}, false);
    }
    JumpPointSearch search(g);
    for (int q = 0; q < 5; ++q) {
      const GridCell start{rng.below(width), rng.below(height)};
      const GridCell goal{rng.below(width), rng.below(height)};
      const std::optional<double> expected = dijkstra_cost(g, start, goal);
      const std::optional<GridPath> path = search.find(start, goal);
      ASSERT_EQ(path.has_value(), expected.has_value())
          << "trial " << trial << " query " << q << " from " << start.col << "," << start.row << " to " << goal.col
          << "," << goal.row;
      ++compared;
      if (!path) continue;
      ++reachable;
      EXPECT_NEAR(path->cost_cells, *expected, 1e-9) << "trial " << trial << " query " << q;
      check_path(g, *path, start, goal);
      if (::testing::Test::HasFailure()) return;
    }
  }
  EXPECT_EQ(compared, 2000);
  EXPECT_GT(reachable, 600);  // the grids must not be so dense that most queries are trivial failures
}

}  // namespace
}  // namespace hmr
