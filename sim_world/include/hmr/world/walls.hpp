// The walls of an occupancy grid as a disc-shaped body sees them: every cell that is not free is a
// solid square, and so is everything outside the grid.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "hmr/occupancy_grid.hpp"

namespace hmr::world {

class Walls {
 public:
  explicit Walls(OccupancyGrid grid);

  const OccupancyGrid& grid() const { return grid_; }

  // Distance from p to the nearest wall, or `range` if none is nearer.
  double clearance(const Eigen::Vector2d& p, double range) const;
  // A disc of `radius` at p touches no wall (and its centre is on a free cell).
  bool disc_clear(const Eigen::Vector2d& p, double radius) const { return clearance(p, radius) >= radius; }
  // The disc swept from a to b keeps `radius` from every wall (exact for the straight segment).
  bool segment_clear(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double radius) const;

  // Appends, for every straight piece of wall within `range` of p and facing it, its point
  // closest to p. Pieces are maximal runs of cell sides between a wall cell and a free one, so a
  // flat wall is one piece: its closest point is straight across, and the supporting line there
  // does not slow a robot driving along the wall (as the corners of the single cells would).
  void closest_points(const Eigen::Vector2d& p, double range, std::vector<Eigen::Vector2d>& out) const;

  struct Piece {
    Eigen::Vector2d a, b;    // end points
    Eigen::Vector2d normal;  // unit, pointing into the free space
  };
  const std::vector<Piece>& pieces() const { return pieces_; }

 private:
  bool wall(int col, int row) const { return !grid_.free(GridCell{col, row}); }
  bool border(int col, int row) const;  // a wall with a free 4-neighbour
  Eigen::Vector2d cell_min(int col, int row) const;
  template <typename F>
  void for_border_cells(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, F&& f) const;

  OccupancyGrid grid_;
  std::vector<std::uint8_t> border_;  // per contained cell
  std::vector<Piece> pieces_;
  // Pieces by bucket of the grid (one bucket per cell, plus a ring of cells around the grid).
  std::vector<std::vector<int>> buckets_;
  mutable std::vector<std::uint32_t> seen_;  // query stamps per piece, so a piece counts once
  mutable std::uint32_t stamp_ = 0;
};

}  // namespace hmr::world
