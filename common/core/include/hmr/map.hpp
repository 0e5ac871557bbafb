// The static world of one hospital floor: occupancy grid, named points (service locations and
// docks), the geodesic distances between them, and the same world as an OctoMap.
//
// Formats: our line-oriented text format (.map, see docs/map.md) and ROS map_server maps (.yaml +
// PGM image + a side JSON file with the named points).
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "hmr/distance_table.hpp"
#include "hmr/occupancy_grid.hpp"

namespace octomap {
class OcTree;
}

namespace hmr {

// Anything wrong with a map file. The message names the file (and line, for the text format).
class MapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class LocationKind { service, dock };

struct NamedLocation {
  std::string name;  // letters, digits, '_' and '-'
  LocationKind kind = LocationKind::service;
  GridCell cell;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // world metres, inside `cell`
};

class Map {
 public:
  // By extension: ".map" is our text format, ".yaml"/".yml" a ROS map_server map.
  static Map load(const std::filesystem::path& file);
  static Map from_text(std::string_view text, std::string_view source_name = "<text>");
  // `source_name` only labels error messages. Checks the points as load() does.
  static Map from_grid(std::string name, OccupancyGrid grid, std::vector<NamedLocation> locations,
                       std::string_view source_name = "<grid>");

  const std::string& name() const { return name_; }
  const OccupancyGrid& grid() const { return grid_; }
  // Indexed by LocationId, in the order of the file.
  const std::vector<NamedLocation>& locations() const { return locations_; }
  LocationId find(std::string_view name) const { return distances_.find(name); }  // kNoLocation if none
  const NamedLocation& location(LocationId id) const { return locations_.at(id); }
  std::size_t dock_count() const { return distances_.docks().size(); }

  // Shortest octile path length in metres between every pair of named points, computed at load.
  const DistanceTable& distances() const { return distances_; }

  // World waypoints of a shortest path between two named points: the points' positions at both
  // ends, cell centres at the turns. Its length is distances().meters(from, to) up to the sub-cell
  // offsets of the end points. Throws std::out_of_range on a bad id.
  std::vector<Eigen::Vector2d> path(LocationId from, LocationId to) const;
  // The same for any two world points; std::nullopt if either is outside the free space or no
  // path joins them.
  std::optional<std::vector<Eigen::Vector2d>> plan(const Eigen::Vector2d& from, const Eigen::Vector2d& to) const;
  // The named point nearest `point` along the floor (not through walls) and the way's length
  // there; std::nullopt when the point is outside the free space or joins none.
  struct Nearest {
    LocationId id = kNoLocation;
    double meters = 0.0;
  };
  std::optional<Nearest> nearest_along_floor(const Eigen::Vector2d& point) const;

  // The floor as a 3-D OctoMap at the grid's resolution: walls are occupied and free cells free
  // from z = 0 up to about 2 m. Built on first use (thread-safe), then kept.
  const octomap::OcTree& octree() const;
  // Writes octree() as an OctoMap binary (.bt) file. Throws MapError if it cannot be written.
  void write_octree(const std::filesystem::path& file) const;

  // Writes PREFIX.yaml, PREFIX.pgm and PREFIX.locations.json, which load() reads back to the same
  // grid and points. A trailing ".yaml" on the prefix is dropped.
  void write_ros(const std::filesystem::path& prefix) const;

 private:
  struct OctreeCache;

  Map() = default;

  std::string name_;
  OccupancyGrid grid_;
  std::vector<NamedLocation> locations_;
  DistanceTable distances_;
  // Cells of the shortest path i -> j for i < j, at i * n + j; j -> i is its reverse.
  std::vector<std::vector<GridCell>> paths_;
  // Shared by copies: the octree is a pure function of the grid.
  std::shared_ptr<OctreeCache> octree_;
};

}  // namespace hmr
