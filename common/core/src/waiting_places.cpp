#include "hmr/waiting_places.hpp"

#include <algorithm>
#include <deque>
#include <set>

namespace hmr {

namespace {

// Free floor, in m², reachable from `start` without leaving `radius_m` of it (a room's, not the
// corridor's behind its wall).
double free_floor_m2(const OccupancyGrid& grid, GridCell start, double radius_m) {
  const double r_cells = radius_m / grid.resolution();
  std::set<std::pair<int, int>> seen{{start.col, start.row}};
  std::deque<GridCell> frontier{start};
  while (!frontier.empty()) {
    const GridCell c = frontier.front();
    frontier.pop_front();
    for (const GridCell n : {GridCell{c.col + 1, c.row}, GridCell{c.col - 1, c.row}, GridCell{c.col, c.row + 1},
                             GridCell{c.col, c.row - 1}}) {
      const double dc = n.col - start.col, dr = n.row - start.row;
      if (!grid.free(n) || dc * dc + dr * dr > r_cells * r_cells || !seen.insert({n.col, n.row}).second) continue;
      frontier.push_back(n);
    }
  }
  return static_cast<double>(seen.size()) * grid.resolution() * grid.resolution();
}

}  // namespace

std::vector<int> waiting_room(const Map& map, const WaitingOptions& options) {
  std::vector<int> room;
  for (std::size_t i = 0; i < map.locations().size(); ++i) {
    const NamedLocation& place = map.locations()[i];
    if (map.distances().is_dock(static_cast<LocationId>(i))) {
      room.push_back(0);
      continue;
    }
    const double floor = free_floor_m2(map.grid(), place.cell, options.radius_m);
    room.push_back(std::clamp(static_cast<int>(floor / options.floor_per_robot_m2), 0, options.most_per_place));
  }
  return room;
}

std::vector<LocationId> waiting_places(const Fleet& fleet, const Map& map, const WaitingOptions& options) {
  const std::vector<RobotId> robots = fleet.robots();
  std::vector<LocationId> out(robots.size(), kNoLocation);
  std::vector<int> room = waiting_room(map, options);
  // Robots in turn across classes: the k-th robot of every class before the (k+1)-th of any.
  std::vector<std::size_t> order(robots.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::tie(robots[a].index, robots[a].cls) < std::tie(robots[b].index, robots[b].cls);
  });
  std::size_t next = 0;  // the place the next robot tries first
  for (const std::size_t r : order) {
    for (std::size_t tried = 0; tried < room.size(); ++tried, next = (next + 1) % room.size()) {
      if (room[next] <= 0) continue;
      --room[next];
      out[r] = static_cast<LocationId>(next);
      next = (next + 1) % room.size();
      break;
    }
  }
  return out;
}

}  // namespace hmr
