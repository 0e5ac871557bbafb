#include "routes.hpp"

#include <algorithm>
#include <limits>
#include <utility>

#include "docking.hpp"
#include "geometry.hpp"
#include "hmr/jump_point_search.hpp"
#include "hmr/world/lanes.hpp"
#include "hmr/world/orca.hpp"

namespace hmr::world {

namespace {

// The segment ab keeps two effective radii from every one of `slots`.
bool clear_of_slots(const Floor& f, const Eigen::Vector2d& a, const Eigen::Vector2d& b, const std::vector<Eigen::Vector2d>& slots) {
  const double apart = 2.0 * f.effective_radius() - 1e-9;
  for (const Eigen::Vector2d& s : slots)
    if (segment_distance(s, a, b) < apart) return false;
  return true;
}

GridCell start_cell(const Floor& f, OccupancyGrid& grid, const Eigen::Vector2d& from, const std::vector<Eigen::Vector2d>& slots) {
  // The robot's own cell, or where that is closed (it stands beside a robot on a slot, say), the
  // nearest open neighbour in clear sight; else its own cell opened again.
  const GridCell own = grid.cell_of(from);
  if (grid.free(own)) return own;
  GridCell best = own;
  double best_d = std::numeric_limits<double>::infinity();
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const GridCell c{own.col + dx, own.row + dy};
      const Eigen::Vector2d q = grid.center_of(c);
      if (!grid.free(c) || !f.walls.segment_clear(from, q, f.effective_radius()) || !clear_of_slots(f, from, q, slots)) continue;
      if ((q - from).norm() < best_d) {
        best_d = (q - from).norm();
        best = c;
      }
    }
  if (best == own) grid.set_free(own, f.map.grid().free(own));
  return best;
}

std::vector<Eigen::Vector2d> plan_beside_slots(const Floor& f, const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                               const std::vector<Eigen::Vector2d>& slots) {
  // On the grid with the slots' cells closed; where the plan passes slots with them on its right
  // (the wrong way), those cells are closed too and it plans again.
  OccupancyGrid grid = f.map.grid();
  GridCell a = grid.cell_of(from);
  const GridCell b = grid.cell_of(to);
  for (const Eigen::Vector2d& q : slots)
    if (!(grid.cell_of(q) == b)) grid.set_free(grid.cell_of(q), false);
  a = start_cell(f, grid, from, slots);
  const double beside = f.params.slots.min_clearance_m;
  std::vector<Eigen::Vector2d> best;
  for (int attempt = 0; attempt < 6; ++attempt) {
    const std::optional<GridPath> cells = jump_point_search(grid, a, b);
    if (!cells) break;
    std::vector<Eigen::Vector2d> path{from};
    for (GridCell c : cells->waypoints) append(path, {grid.center_of(c)});
    append(path, {to});
    best = path;
    bool closed = false;
    for (std::size_t k = 0; k + 1 < path.size(); ++k) {
      const Eigen::Vector2d ab = path[k + 1] - path[k];
      const double len = ab.norm();
      if (len < 1e-9) continue;
      const Eigen::Vector2d d = ab / len;
      for (double t = 0.0; t <= len; t += 0.25) {
        const Eigen::Vector2d q = path[k] + t * d;
        const GridCell c = grid.cell_of(q);
        if (c == a || c == b || !grid.free(c)) continue;
        for (const Eigen::Vector2d& s : slots)
          if ((q - s).norm() < beside && orca::det(d, s - q) < 0.0) {
            grid.set_free(c, false);
            closed = true;
            break;
          }
      }
    }
    if (!closed) break;
  }
  if (best.empty()) best = f.map.plan(from, to).value_or(std::vector<Eigen::Vector2d>{from, to});
  return best;
}

// The direction of travel at a slot, from the plain plan from a to b: towards its first point
// 2 m away (from its last, at the end).
Eigen::Vector2d heading_at(const Floor& f, const Eigen::Vector2d& a, const Eigen::Vector2d& b, bool at_start) {
  std::vector<Eigen::Vector2d> plain = f.map.plan(a, b).value_or(std::vector<Eigen::Vector2d>{a, b});
  if (!at_start) std::reverse(plain.begin(), plain.end());
  const Eigen::Vector2d& from = plain.front();
  Eigen::Vector2d to = plain.back();
  for (const Eigen::Vector2d& q : plain)
    if ((q - from).norm() >= 2.0) {
      to = q;
      break;
    }
  return normalized_or_zero(at_start ? Eigen::Vector2d(to - from) : Eigen::Vector2d(from - to));
}

// Of the points beside a slot, the one most to the right of the direction of travel: the line
// of slots is then on the robot's left, as on every way past them.
Eigen::Vector2d right_side(const Eigen::Vector2d& slot, const std::vector<Eigen::Vector2d>& sides,
                           const Eigen::Vector2d& travel) {
  const Eigen::Vector2d right(travel.y(), -travel.x());
  Eigen::Vector2d best = slot;
  double best_dot = -2.0;
  for (const Eigen::Vector2d& q : sides) {
    const double dot = normalized_or_zero(q - slot).dot(right);
    if (dot > best_dot) {
      best_dot = dot;
      best = q;
    }
  }
  return best;
}

// Where a robot coming from `from` enters slot k of dock d: already in a lane beside the slots,
// from that side; else from the right of the way in.
Eigen::Vector2d side_into(const Floor& f, const Dock& d, std::size_t k, const Eigen::Vector2d& from) {
  bool beside = false;
  for (const std::vector<Eigen::Vector2d>& lanes : d.lanes)
    for (const Eigen::Vector2d& q : lanes) beside = beside || (q - from).norm() <= f.effective_radius();
  Eigen::Vector2d side = right_side(d.slots[k], d.sides[k], heading_at(f, from, d.slots[k], false));
  if (beside)
    for (const Eigen::Vector2d& q : d.sides[k])
      if ((q - from).norm() < (side - from).norm()) side = q;
  return side;
}

// Between the points beside the slots: past the slots the right way, shortcut while clear of
// walls and slots, in its lane.
std::vector<Eigen::Vector2d> way_between(const Floor& f, const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                                         const std::vector<Eigen::Vector2d>& slots) {
  std::vector<Eigen::Vector2d> mid = plan_beside_slots(f, from, to, slots);
  const double clearance = f.effective_radius() + 0.05;
  const auto clear = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return f.walls.segment_clear(a, b, clearance) && clear_of_slots(f, a, b, slots);
  };
  while (mid.size() >= 3 && clear(mid[0], mid[2])) mid.erase(mid.begin() + 1);
  while (mid.size() >= 3 && clear(mid[mid.size() - 3], mid.back())) mid.erase(mid.end() - 2);
  return right_lane(mid, f.walls, f.params.lanes, slots, 2.0 * f.effective_radius());
}

// The way past the slots may be a long way round (a lane closed by a slot's line in a
// connector). Its agent planned the plain way: a round way the battery cannot afford with a
// margin would leave the robot flat on the floor (a CL0 ran out 1.5 m from Washroom1, blocking
// its door), so then it passes the slots the wrong way, as its agent planned.
bool round_way_unaffordable(const Floor& f, const Robot& r, const std::vector<Eigen::Vector2d>& path,
                            const std::vector<Eigen::Vector2d>& plain) {
  const double extra_m = path_length(path) - path_length(plain);
  const double per_m = r.meter.rolling_j_per_m();
  const double left_after_plain = r.meter.energy() - per_m * path_length(plain);
  return extra_m > 0.0 && per_m * extra_m > f.params.round_way_energy_share * left_after_plain;
}

}  // namespace

std::vector<Eigen::Vector2d> drivable(const Floor& f, std::vector<Eigen::Vector2d> path, const Eigen::Vector2d& from, const std::vector<Eigen::Vector2d>& slots) {
  // Plans start at the robot's cell centre, which may lie behind it: go straight to the first
  // waypoint in clear sight instead. A robot moved off to park since its agent last heard of it
  // may be out of sight of the path's start: it drives there on the map first.
  const double clearance = f.effective_radius() + 0.05;
  if (!path.empty() && (path.front() - from).norm() > 1e-9) {
    std::optional<std::vector<Eigen::Vector2d>> lead;
    if (!f.walls.segment_clear(from, path.front(), clearance)) lead = f.map.plan(from, path.front());
    if (lead && lead->size() >= 2) path.insert(path.begin(), lead->begin(), lead->end() - 1);
    else path.insert(path.begin(), from);
  }
  while (path.size() >= 3 && f.walls.segment_clear(path[0], path[2], clearance) && clear_of_slots(f, path[0], path[2], slots))
    path.erase(path.begin() + 1);
  return right_lane(path, f.walls, f.params.lanes, slots, 2.0 * f.effective_radius());
}

bool passes_slots_well(const Floor& f, const std::vector<Eigen::Vector2d>& path, const std::vector<Eigen::Vector2d>& slots) {
  const double beside = f.params.slots.min_clearance_m;
  for (std::size_t k = 0; k + 1 < path.size() && !slots.empty(); ++k) {
    const Eigen::Vector2d ab = path[k + 1] - path[k];
    const double len = ab.norm();
    if (len < 1e-9) continue;
    if (!clear_of_slots(f, path[k], path[k + 1], slots)) return false;
    const Eigen::Vector2d d = ab / len;
    for (const Eigen::Vector2d& s : slots) {
      if (segment_distance(s, path[k], path[k + 1]) >= beside) continue;
      for (double t = 0.0; t <= len; t += 0.25) {
        const Eigen::Vector2d q = path[k] + t * d;
        if ((q - s).norm() < beside && orca::det(d, s - q) < 0.0) return false;  // the slot on its right
      }
    }
  }
  return true;
}

std::vector<Eigen::Vector2d> route(const Floor& f, const Robot& r, const Eigen::Vector2d& goal,
                                   std::vector<Eigen::Vector2d> given) {
  const Eigen::Vector2d p = r.body.position();
  const auto [out_dock, out_slot] = slot_at(f, p, f.params.follower.arrival_tolerance_m);
  const auto [in_dock, in_slot] = slot_at(f, goal, 1e-9);
  const bool same = out_slot >= 0 && out_dock == in_dock && out_slot == in_slot;
  const std::vector<Eigen::Vector2d> slots = slots_in_the_way(f, r, goal);
  if (same) return drivable(f, {p, goal}, p, slots);
  std::vector<Eigen::Vector2d> plain;
  if (out_slot < 0 && in_slot < 0) {
    // The given path, or a plan, when it keeps clear of the taken slots with them on its left.
    // A robot parked off since its agent last heard of it (out of sight of the path's start)
    // goes from where it is: back to the start first would cost a battery it may not have.
    const double clearance = f.effective_radius() + 0.05;
    if (given.empty() || !f.walls.segment_clear(p, given.front(), clearance))
      given = f.map.plan(p, goal).value_or(std::vector<Eigen::Vector2d>{p, goal});
    plain = drivable(f, std::move(given), p, slots);
    if (passes_slots_well(f, plain, slots)) return plain;
  }
  // Out of a slot sideways, onto the lane on the right of the way out; into one from the lane on
  // the right of the way in.
  std::vector<Eigen::Vector2d> head{p}, tail;
  Eigen::Vector2d from = p, to = goal;
  if (out_slot >= 0) {
    const Dock& d = f.docks().at(out_dock);
    const std::size_t k = static_cast<std::size_t>(out_slot);
    if (!d.sides[k].empty()) {
      from = right_side(d.slots[k], d.sides[k], heading_at(f, d.slots[k], goal, true));
      head.push_back(from);
    }
  }
  if (in_slot >= 0) {
    const Dock& d = f.docks().at(in_dock);
    const std::size_t k = static_cast<std::size_t>(in_slot);
    if (!d.sides[k].empty()) {
      to = side_into(f, d, k, from);
      tail.push_back(to);
    }
    tail.push_back(goal);
  }
  std::vector<Eigen::Vector2d> path = head;
  append(path, way_between(f, from, to, slots));
  append(path, tail);
  if (!plain.empty() && round_way_unaffordable(f, r, path, plain)) return plain;
  return path;
}

std::optional<std::vector<Eigen::Vector2d>> plan_around_jam(const Floor& f, const Robot& r) {
  OccupancyGrid grid = f.map.grid();
  const Eigen::Vector2d p = r.body.position();
  const Eigen::Vector2d target = r.follower.goal();
  const GridCell goal = grid.cell_of(target);
  // Closed: the cells of the stopped robots nearby, and of the taken slots.
  const std::vector<Eigen::Vector2d> slots = slots_in_the_way(f, r, target);
  std::vector<Eigen::Vector2d> closed = slots;
  for (const Robot& o : f.robots()) {
    if (&o == &r || (o.body.speed() > f.params.follower.arrival_speed_mps && !o.stuck)) continue;
    if ((o.body.position() - p).norm() <= f.params.detour_range_m) closed.push_back(o.body.position());
  }
  for (const Eigen::Vector2d& q : closed) {
    const GridCell c = grid.cell_of(q);
    if (grid.contains(c) && !(c == goal)) grid.set_free(c, false);
  }
  const GridCell own = start_cell(f, grid, p, slots);
  const std::optional<GridPath> cells = jump_point_search(grid, own, goal);
  if (!cells || cells->cost_cells * grid.resolution() > r.guidance.remaining_m + f.params.detour_extra_m) return std::nullopt;
  std::vector<Eigen::Vector2d> path{p};
  for (GridCell c : cells->waypoints) append(path, {grid.center_of(c)});
  append(path, {target});
  return path;
}

}  // namespace hmr::world
