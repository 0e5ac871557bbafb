#include "hmr/world/docks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <tuple>

namespace hmr::world {

std::vector<Eigen::Vector2d> parking_slots(const Walls& walls, const Eigen::Vector2d& dock, const SlotParams& params) {
  const OccupancyGrid& grid = walls.grid();
  const GridCell start = grid.cell_of(dock);
  if (!grid.free(start)) return {};
  // Floor distance from the dock's cell: Dijkstra on the planner's moves (8-connected, no corner
  // cutting), bounded by max_distance.
  const double res = grid.resolution();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(static_cast<std::size_t>(grid.width()) * static_cast<std::size_t>(grid.height()), inf);
  using Entry = std::pair<double, int>;  // distance, cell index
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  dist[grid.index(start)] = 0.0;
  open.emplace(0.0, static_cast<int>(grid.index(start)));
  while (!open.empty()) {
    const auto [d, index] = open.top();
    open.pop();
    if (d > dist[static_cast<std::size_t>(index)]) continue;
    const GridCell c{index % grid.width(), index / grid.width()};
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const GridCell n{c.col + dx, c.row + dy};
        if (!grid.free(n)) continue;
        if (dx != 0 && dy != 0 && (!grid.free({c.col + dx, c.row}) || !grid.free({c.col, c.row + dy}))) continue;
        const double nd = d + res * (dx != 0 && dy != 0 ? std::sqrt(2.0) : 1.0);
        if (nd > params.max_distance_m || nd >= dist[grid.index(n)]) continue;
        dist[grid.index(n)] = nd;
        open.emplace(nd, static_cast<int>(grid.index(n)));
      }
  }

  struct Candidate {
    double key;
    int j, i;
    Eigen::Vector2d p;
  };
  std::vector<Candidate> candidates;
  const int n = static_cast<int>(std::ceil(params.max_distance_m / params.spacing_m));
  for (int j = -n; j <= n; ++j)
    for (int i = -n; i <= n; ++i) {
      const Eigen::Vector2d p = dock + params.spacing_m * Eigen::Vector2d(i, j);
      const GridCell c = grid.cell_of(p);
      if (!grid.free(c) || !std::isfinite(dist[grid.index(c)])) continue;
      if (walls.clearance(p, params.min_clearance_m) < params.min_clearance_m) continue;
      const double key = dist[grid.index(c)] + (p - grid.center_of(c)).norm();
      if (key > params.max_distance_m) continue;
      candidates.push_back({key, j, i, p});
    }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) {
    return std::tie(x.key, x.j, x.i) < std::tie(y.key, y.j, y.i);
  });
  std::vector<Eigen::Vector2d> slots;
  for (const Candidate& c : candidates) slots.push_back(c.p);
  return slots;
}

}  // namespace hmr::world
