// A 2-D occupancy grid: the floor plan that paths are planned on.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace hmr {

// Column and row of a grid cell. Row 0 is the bottom row: y grows with the row, as in the world frame.
struct GridCell {
  int col = 0;
  int row = 0;
  friend bool operator==(GridCell, GridCell) = default;
};

class OccupancyGrid {
 public:
  OccupancyGrid() = default;
  // All cells start free. `origin` is the world (x, y) of the lower-left corner of cell (0, 0).
  // Throws std::invalid_argument on a non-positive size or resolution.
  OccupancyGrid(int width, int height, double resolution = 1.0,
                const Eigen::Vector2d& origin = Eigen::Vector2d::Zero());

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution() const { return resolution_; }  // metres per cell
  const Eigen::Vector2d& origin() const { return origin_; }

  bool contains(GridCell c) const { return c.col >= 0 && c.row >= 0 && c.col < width_ && c.row < height_; }
  // Out of bounds is not free, so searches need no separate bounds checks.
  bool free(GridCell c) const { return contains(c) && free_[index(c)] != 0; }
  void set_free(GridCell c, bool is_free);
  std::size_t free_count() const;

  // The cell holding a world point; may be outside the grid (check with contains()).
  GridCell cell_of(const Eigen::Vector2d& world) const;
  Eigen::Vector2d center_of(GridCell c) const;

  // Row-major index, row 0 first; valid only for contained cells.
  std::size_t index(GridCell c) const {
    return static_cast<std::size_t>(c.row) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(c.col);
  }

 private:
  int width_ = 0;
  int height_ = 0;
  double resolution_ = 1.0;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  std::vector<std::uint8_t> free_;  // bytes, not vector<bool>: the planner reads this in its inner loop
};

}  // namespace hmr
