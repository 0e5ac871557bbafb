#include "hmr/occupancy_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hmr {

OccupancyGrid::OccupancyGrid(int width, int height, double resolution, const Eigen::Vector2d& origin)
    : width_(width), height_(height), resolution_(resolution), origin_(origin) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("occupancy grid: width and height must be positive");
  // Cell indices are ints in the planner; keep width * height representable.
  if (static_cast<long long>(width) * height > std::numeric_limits<int>::max())
    throw std::invalid_argument("occupancy grid: too many cells");
  if (!std::isfinite(resolution) || resolution <= 0.0)
    throw std::invalid_argument("occupancy grid: resolution must be a positive number of metres per cell");
  if (!origin.allFinite()) throw std::invalid_argument("occupancy grid: origin must be finite");
  free_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 1);
}

void OccupancyGrid::set_free(GridCell c, bool is_free) {
  if (!contains(c)) throw std::out_of_range("occupancy grid: cell outside the grid");
  free_[index(c)] = is_free ? 1 : 0;
}

std::size_t OccupancyGrid::free_count() const {
  return static_cast<std::size_t>(std::count(free_.begin(), free_.end(), std::uint8_t{1}));
}

GridCell OccupancyGrid::cell_of(const Eigen::Vector2d& world) const {
  const auto to_index = [this](double offset) {
    const double i = std::floor(offset / resolution_);
    // Far-away or non-finite points map to an index that is outside every grid.
    if (!(i >= -1.0 && i <= static_cast<double>(std::numeric_limits<int>::max() - 1))) return -1;
    return static_cast<int>(i);
  };
  return {to_index(world.x() - origin_.x()), to_index(world.y() - origin_.y())};
}

Eigen::Vector2d OccupancyGrid::center_of(GridCell c) const {
  return origin_ + resolution_ * Eigen::Vector2d(c.col + 0.5, c.row + 0.5);
}

}  // namespace hmr
