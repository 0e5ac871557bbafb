// Optimal shortest paths on an OccupancyGrid by jump point search (Harabor & Grastien).
//
// Moves: 8-connected, cost 1 straight and sqrt(2) diagonal (octile). No corner cutting: a diagonal
// move needs both orthogonal neighbours free, so a robot never clips a wall corner. This uses the
// pruning rules for that movement model: diagonal moves have no forced neighbours, and a straight
// move has a forced neighbour beside the current cell when the cell diagonally behind it is blocked.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "hmr/occupancy_grid.hpp"

namespace hmr {

struct GridPath {
  // Start, the jump points, goal. Consecutive waypoints lie on one straight or diagonal line.
  // A path whose start is its goal has the single waypoint start.
  std::vector<GridCell> waypoints;
  double cost_cells = 0.0;  // straight steps + sqrt(2) * diagonal steps
};

// Cost of a straight or diagonal segment, and the admissible heuristic between any two cells.
double octile_distance(GridCell a, GridCell b);

// Reusable search: keeps its scratch arrays between queries, so many queries on one grid (a distance
// table) do not pay for clearing them. The grid must outlive the object and not change meanwhile.
class JumpPointSearch {
 public:
  explicit JumpPointSearch(const OccupancyGrid& grid);

  // std::nullopt when start or goal is blocked or outside the grid, or no path joins them.
  std::optional<GridPath> find(GridCell start, GridCell goal);

 private:
  struct OpenEntry {
    double f;
    double g;
    int node;
    // Min-heap on f; among equal f prefer the deeper node (larger g), which reaches the goal sooner.
    bool operator<(const OpenEntry& o) const { return f != o.f ? f > o.f : g < o.g; }
  };

  struct Node {
    std::uint32_t query = 0;  // the node is unset unless it was touched by the current query
    bool closed = false;
    int parent = -1;
    double g = 0.0;
  };

  bool free(int col, int row) const { return grid_->free(GridCell{col, row}); }
  Node& touch(GridCell c);
  std::optional<GridCell> jump(GridCell from, int dx, int dy) const;
  std::optional<GridCell> jump_straight(GridCell from, int dx, int dy) const;
  void push_successor(int from, GridCell from_cell, int dx, int dy);

  const OccupancyGrid* grid_;
  GridCell goal_{};
  std::uint32_t query_ = 0;
  std::vector<Node> nodes_;       // one per cell, row-major
  std::vector<OpenEntry> open_;   // binary heap; kept between queries to reuse its memory
};

// One-off query; prefer a JumpPointSearch object for many queries on the same grid.
std::optional<GridPath> jump_point_search(const OccupancyGrid& grid, GridCell start, GridCell goal);

}  // namespace hmr
