#include "hmr/jump_point_search.hpp"

#include <algorithm>
#include <cstdlib>
#include <limits>

namespace hmr {
namespace {

constexpr double kSqrt2 = 1.41421356237309504880;

int sign(int v) { return (v > 0) - (v < 0); }

}  // namespace

double octile_distance(GridCell a, GridCell b) {
  const int dx = std::abs(a.col - b.col);
  const int dy = std::abs(a.row - b.row);
  return std::max(dx, dy) - std::min(dx, dy) + kSqrt2 * std::min(dx, dy);
}

JumpPointSearch::JumpPointSearch(const OccupancyGrid& grid)
    : grid_(&grid), nodes_(static_cast<std::size_t>(grid.width()) * static_cast<std::size_t>(grid.height())) {}

JumpPointSearch::Node& JumpPointSearch::touch(GridCell c) {
  Node& n = nodes_[grid_->index(c)];
  if (n.query != query_) n = Node{query_, false, -1, std::numeric_limits<double>::infinity()};
  return n;
}

// Scans from `from` along a row or column. Stops at the goal or at a cell with a forced neighbour: a
// free cell beside it whose counterpart beside the previous cell is blocked. Without corner cutting
// that side cell can then only be reached optimally through the current cell.
std::optional<GridCell> JumpPointSearch::jump_straight(GridCell from, int dx, int dy) const {
  int x = from.col;
  int y = from.row;
  for (;;) {
    x += dx;
    y += dy;
    if (!free(x, y)) return std::nullopt;
    if (x == goal_.col && y == goal_.row) return GridCell{x, y};
    if (dx != 0) {
      if ((free(x, y + 1) && !free(x - dx, y + 1)) || (free(x, y - 1) && !free(x - dx, y - 1)))
        return GridCell{x, y};
    } else {
      if ((free(x + 1, y) && !free(x + 1, y - dy)) || (free(x - 1, y) && !free(x - 1, y - dy)))
        return GridCell{x, y};
    }
  }
}

// A diagonal scan stops where one of its two straight sub-scans finds a jump point: diagonal moves
// have no forced neighbours when corners cannot be cut.
std::optional<GridCell> JumpPointSearch::jump(GridCell from, int dx, int dy) const {
  if (dx == 0 || dy == 0) return jump_straight(from, dx, dy);
  int x = from.col;
  int y = from.row;
  for (;;) {
    if (!free(x + dx, y) || !free(x, y + dy) || !free(x + dx, y + dy)) return std::nullopt;
    x += dx;
    y += dy;
    if (x == goal_.col && y == goal_.row) return GridCell{x, y};
    if (jump_straight({x, y}, dx, 0) || jump_straight({x, y}, 0, dy)) return GridCell{x, y};
  }
}

void JumpPointSearch::push_successor(int from, GridCell from_cell, int dx, int dy) {
  const std::optional<GridCell> jp = jump(from_cell, dx, dy);
  if (!jp) return;
  Node& n = touch(*jp);
  // The heuristic is consistent, so a closed node already has its optimal cost.
  if (n.closed) return;
  const double g = nodes_[static_cast<std::size_t>(from)].g + octile_distance(from_cell, *jp);
  if (g >= n.g) return;
  n.g = g;
  n.parent = from;
  open_.push_back({g + octile_distance(*jp, goal_), g, static_cast<int>(grid_->index(*jp))});
  std::push_heap(open_.begin(), open_.end());
}

std::optional<GridPath> JumpPointSearch::find(GridCell start, GridCell goal) {
  if (!grid_->free(start) || !grid_->free(goal)) return std::nullopt;
  if (start == goal) return GridPath{{start}, 0.0};

  if (++query_ == 0) {  // the stamp wrapped: forget every node explicitly, once in 2^32 queries
    std::fill(nodes_.begin(), nodes_.end(), Node{});
    query_ = 1;
  }
  goal_ = goal;
  open_.clear();
  touch(start).g = 0.0;
  open_.push_back({octile_distance(start, goal), 0.0, static_cast<int>(grid_->index(start))});

  const int width = grid_->width();
  const int goal_node = static_cast<int>(grid_->index(goal));
  while (!open_.empty()) {
    std::pop_heap(open_.begin(), open_.end());
    const OpenEntry top = open_.back();
    open_.pop_back();
    Node& n = nodes_[static_cast<std::size_t>(top.node)];
    if (n.closed || top.g > n.g) continue;  // a stale heap entry
    n.closed = true;

    const GridCell c{top.node % width, top.node / width};
    if (top.node == goal_node) break;

    if (n.parent < 0) {
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (dx != 0 || dy != 0) push_successor(top.node, c, dx, dy);
      continue;
    }
    const int dx = sign(c.col - n.parent % width);
    const int dy = sign(c.row - n.parent / width);
    if (dx != 0 && dy != 0) {
      push_successor(top.node, c, dx, 0);
      push_successor(top.node, c, 0, dy);
      push_successor(top.node, c, dx, dy);
    } else if (dx != 0) {
      push_successor(top.node, c, dx, 0);
      for (int s : {-1, 1}) {
        if (free(c.col, c.row + s) && !free(c.col - dx, c.row + s)) {
          push_successor(top.node, c, 0, s);
          push_successor(top.node, c, dx, s);
        }
      }
    } else {
      push_successor(top.node, c, 0, dy);
      for (int s : {-1, 1}) {
        if (free(c.col + s, c.row) && !free(c.col + s, c.row - dy)) {
          push_successor(top.node, c, s, 0);
          push_successor(top.node, c, s, dy);
        }
      }
    }
  }

  const Node& last = nodes_[static_cast<std::size_t>(goal_node)];
  if (last.query != query_ || !last.closed) return std::nullopt;

  GridPath path;
  for (int v = goal_node; v >= 0; v = nodes_[static_cast<std::size_t>(v)].parent)
    path.waypoints.push_back({v % width, v / width});
  std::reverse(path.waypoints.begin(), path.waypoints.end());
  // Sum whole steps, not the search's running doubles: a cost a + b*sqrt(2) then has one exact
  // representation, so the path and its reverse report bit-identical costs.
  long long straight = 0;
  long long diagonal = 0;
  for (std::size_t i = 1; i < path.waypoints.size(); ++i) {
    const int dx = std::abs(path.waypoints[i].col - path.waypoints[i - 1].col);
    const int dy = std::abs(path.waypoints[i].row - path.waypoints[i - 1].row);
    diagonal += std::min(dx, dy);
    straight += std::max(dx, dy) - std::min(dx, dy);
  }
  path.cost_cells = static_cast<double>(straight) + kSqrt2 * static_cast<double>(diagonal);
  return path;
}

std::optional<GridPath> jump_point_search(const OccupancyGrid& grid, GridCell start, GridCell goal) {
  JumpPointSearch search(grid);
  return search.find(start, goal);
}

}  // namespace hmr
