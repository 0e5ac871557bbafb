#include "hmr/distance_table.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace hmr {

DistanceTable::DistanceTable(std::vector<std::string> names, std::vector<bool> is_dock,
                             std::vector<double> meters)
    : names_(std::move(names)), is_dock_(std::move(is_dock)), meters_(std::move(meters)) {
  const std::size_t n = names_.size();
  if (n >= kNoLocation) throw std::invalid_argument("distance table: too many locations");
  if (is_dock_.size() != n || meters_.size() != n * n)
    throw std::invalid_argument("distance table: sizes of names, dock flags and matrix disagree");
  for (std::size_t i = 0; i < n; ++i) {
    if (is_dock_[i]) docks_.push_back(static_cast<LocationId>(i));
    for (std::size_t j = 0; j < n; ++j) {
      const double d = meters_[i * n + j];
      if (!std::isfinite(d) || d < 0.0)
        throw std::invalid_argument("distance table: no finite distance from '" + names_[i] + "' to '" +
                                    names_[j] + "'");
      const double back = meters_[j * n + i];
      if (std::abs(d - back) > 1e-9 * std::max(1.0, d))
        throw std::invalid_argument("distance table: distance from '" + names_[i] + "' to '" + names_[j] +
                                    "' differs from the way back");
    }
    if (meters_[i * n + i] != 0.0)
      throw std::invalid_argument("distance table: non-zero distance from '" + names_[i] + "' to itself");
    // find() returns the first match, so a repeated name would hide a location.
    if (std::find(names_.begin(), names_.begin() + static_cast<std::ptrdiff_t>(i), names_[i]) !=
        names_.begin() + static_cast<std::ptrdiff_t>(i))
      throw std::invalid_argument("distance table: duplicate name '" + names_[i] + "'");
  }
  if (n > 0 && docks_.empty()) throw std::invalid_argument("distance table: the map has no dock");
  nearest_dock_.resize(n, kNoLocation);
  for (std::size_t i = 0; i < n; ++i) {
    for (LocationId dock : docks_) {
      const LocationId best = nearest_dock_[i];
      if (best == kNoLocation || meters_[i * n + dock] < meters_[i * n + best]) nearest_dock_[i] = dock;
    }
  }
}

LocationId DistanceTable::find(std::string_view name) const {
  for (std::size_t i = 0; i < names_.size(); ++i)
    if (names_[i] == name) return static_cast<LocationId>(i);
  return kNoLocation;
}

}  // namespace hmr
