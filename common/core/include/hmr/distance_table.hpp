// Geodesic distances between the named points of a map: the only view of the world the
// allocator needs. Built once by Map (from jump point search); tests may build one by hand.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace hmr {

// Index of a named point (service location or dock) in its map.
using LocationId = std::uint16_t;
inline constexpr LocationId kNoLocation = std::numeric_limits<LocationId>::max();

class DistanceTable {
 public:
  DistanceTable() = default;
  // `meters` is row-major, names.size()² entries, symmetric, zero diagonal, all finite.
  DistanceTable(std::vector<std::string> names, std::vector<bool> is_dock, std::vector<double> meters);

  std::size_t size() const { return names_.size(); }
  double meters(LocationId from, LocationId to) const { return meters_[from * names_.size() + to]; }
  const std::string& name(LocationId id) const { return names_.at(id); }
  bool is_dock(LocationId id) const { return is_dock_.at(id); }
  const std::vector<LocationId>& docks() const { return docks_; }
  // kNoLocation when there is no such name.
  LocationId find(std::string_view name) const;

  // The dock closest to `from` (ties: lowest id) and its distance.
  LocationId nearest_dock(LocationId from) const { return nearest_dock_[from]; }
  double meters_to_nearest_dock(LocationId from) const { return meters(from, nearest_dock_[from]); }

 private:
  std::vector<std::string> names_;
  std::vector<bool> is_dock_;
  std::vector<double> meters_;
  std::vector<LocationId> docks_;
  std::vector<LocationId> nearest_dock_;
};

}  // namespace hmr
