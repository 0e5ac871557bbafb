#include "hmr/world/docks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <queue>
#include <stdexcept>
#include <string>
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

Docks::Docks(const Map& map, const Walls& walls, const SlotParams& slots, double lane_clearance_m,
             double effective_radius_m) {
  for (LocationId id : map.distances().docks()) {
    Dock& d = docks_[id];
    d.point = map.location(id).position;
    d.slots = world::parking_slots(walls, d.point, slots);
    d.owner.assign(d.slots.size(), -1);
  }
  const double r_eff = effective_radius_m;
  const auto near_slot = [&](const Eigen::Vector2d& q, double distance) {
    for (const auto& [id, d] : docks_)
      for (const Eigen::Vector2d& s : d.slots)
        if ((s - q).norm() < distance - 1e-9) return true;
    return false;
  };
  for (auto& [id, d] : docks_) {
    // Beside each slot, along the lattice's axes: the furthest point up to 1.25 m off that is on a
    // lane (its clearance from walls) and leaves the other slots two effective radii. Robots enter
    // and leave the slot from there, sideways, between the robots on the neighbouring slots.
    for (const Eigen::Vector2d& s : d.slots) {
      std::vector<Eigen::Vector2d> sides;
      for (const Eigen::Vector2d& axis : {Eigen::Vector2d(1, 0), Eigen::Vector2d(-1, 0), Eigen::Vector2d(0, 1), Eigen::Vector2d(0, -1)}) {
        std::optional<Eigen::Vector2d> best;
        for (int k = 0; k <= 8; ++k) {
          const Eigen::Vector2d q = s + (slots.spacing_m + 0.05 * k) * axis;
          if (walls.clearance(q, lane_clearance_m) >= lane_clearance_m &&
              walls.segment_clear(s, q, r_eff) && !near_slot(q, 2.0 * r_eff + 0.05))
            best = q;
        }
        if (best) sides.push_back(*best);
      }
      d.sides.push_back(std::move(sides));
    }
    // Lateral sides are those across the line of slots (the opposite point is no slot): the lanes
    // beside the line. The others continue the line at its ends.
    for (std::size_t k = 0; k < d.slots.size(); ++k) {
      std::vector<Eigen::Vector2d> lateral;
      for (const Eigen::Vector2d& q : d.sides[k]) {
        const Eigen::Vector2d opposite = 2.0 * d.slots[k] - q;
        bool slot = false;
        for (const Eigen::Vector2d& o : d.slots) slot = slot || (o - opposite).norm() < 0.5 * slots.spacing_m;
        if (!slot) lateral.push_back(q);
      }
      d.lanes.push_back(std::move(lateral));
    }
  }
}

const std::vector<Eigen::Vector2d>& Docks::slots_of(LocationId dock) const {
  const auto it = docks_.find(dock);
  if (it == docks_.end()) throw std::out_of_range("world: location " + std::to_string(dock) + " is not a dock");
  return it->second.slots;
}

void Docks::note_taken_slots(std::vector<char> taken) {
  if (taken != slots_taken_) {
    slots_taken_ = std::move(taken);
    ++slots_version_;
  }
}

}  // namespace hmr::world
