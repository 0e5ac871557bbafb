#include "docking.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "guidance.hpp"
#include "routes.hpp"

namespace hmr::world {

namespace {

// Reserved, or a robot at rest on it: a way must keep off it.
bool slot_taken(const Floor& f, const Dock& d, std::size_t slot) {
  if (d.owner[slot] >= 0) return true;
  for (const Robot& o : f.robots())
    if (!o.driving && (o.body.position() - d.slots[slot]).norm() < 2.0 * f.effective_radius()) return true;
  return false;
}

// Free for robot `except`: held by nobody else, and nobody else standing on it.
bool slot_free(const Floor& f, const Dock& d, std::size_t slot, std::size_t except) {
  if (d.owner[slot] >= 0 && static_cast<std::size_t>(d.owner[slot]) != except) return false;
  // Whoever stands there (parked without a slot, or leaving it) takes it too.
  const double taken = 2.0 * f.effective_radius();
  for (std::size_t j = 0; j < f.robots().size(); ++j)
    if (j != except && (f.robots()[j].body.position() - d.slots[slot]).norm() < taken) return false;
  return true;
}

// No path between named points runs near q.
bool off_the_ways(const Floor& f, const Eigen::Vector2d& q) {
  // A raster of where traffic goes, built on first use: near the paths between the named points,
  // in their right lanes (up to the lane offset to their right) and a robot's width beside.
  constexpr double kCell = 0.25;
  const OccupancyGrid& grid = f.map.grid();
  const Eigen::Vector2d origin = grid.origin();
  const int w = static_cast<int>(std::ceil(grid.width() * grid.resolution() / kCell));
  const int h = static_cast<int>(std::ceil(grid.height() * grid.resolution() / kCell));
  std::vector<char>& ways = f.docks().ways();
  if (ways.empty()) {
    // The sampled paths, then a two-pass chamfer distance transform over the raster.
    const double reach = f.params.lanes.offset_m + 2.0 * f.effective_radius();
    const std::size_t cells = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<double> dist(cells, inf);
    const auto at = [&](int i, int j) -> double& { return dist[static_cast<std::size_t>(j) * static_cast<std::size_t>(w) + static_cast<std::size_t>(i)]; };
    const std::size_t count = f.map.locations().size();
    for (LocationId a = 0; a < count; ++a)
      for (LocationId b = static_cast<LocationId>(a + 1); b < count; ++b) {
        const std::vector<Eigen::Vector2d> path = f.map.path(a, b);
        for (std::size_t k = 0; k + 1 < path.size(); ++k) {
          const double len = (path[k + 1] - path[k]).norm();
          for (double t = 0.0; t <= len; t += 0.5 * kCell) {
            const Eigen::Vector2d p = path[k] + (len > 0.0 ? t / len : 0.0) * (path[k + 1] - path[k]) - origin;
            const int i = static_cast<int>(p.x() / kCell), j = static_cast<int>(p.y() / kCell);
            if (i >= 0 && j >= 0 && i < w && j < h) at(i, j) = 0.0;
          }
        }
      }
    const double diag = std::sqrt(2.0) * kCell;
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        double& d = at(i, j);
        if (i > 0) d = std::min(d, at(i - 1, j) + kCell);
        if (j > 0) d = std::min(d, at(i, j - 1) + kCell);
        if (i > 0 && j > 0) d = std::min(d, at(i - 1, j - 1) + diag);
        if (i + 1 < w && j > 0) d = std::min(d, at(i + 1, j - 1) + diag);
      }
    for (int j = h - 1; j >= 0; --j)
      for (int i = w - 1; i >= 0; --i) {
        double& d = at(i, j);
        if (i + 1 < w) d = std::min(d, at(i + 1, j) + kCell);
        if (j + 1 < h) d = std::min(d, at(i, j + 1) + kCell);
        if (i + 1 < w && j + 1 < h) d = std::min(d, at(i + 1, j + 1) + diag);
        if (i > 0 && j + 1 < h) d = std::min(d, at(i - 1, j + 1) + diag);
      }
    ways.resize(cells);
    for (std::size_t c = 0; c < cells; ++c) ways[c] = dist[c] <= reach;
  }
  const Eigen::Vector2d p = q - origin;
  const int i = static_cast<int>(std::floor(p.x() / kCell)), j = static_cast<int>(std::floor(p.y() / kCell));
  if (i < 0 || j < 0 || i >= w || j >= h) return false;
  return ways[static_cast<std::size_t>(j) * static_cast<std::size_t>(w) + static_cast<std::size_t>(i)] == 0;
}

// On a way between named points, or by a named point: where an idle robot must not stay.
bool in_the_way(const Floor& f, const Eigen::Vector2d& p) {
  if (!off_the_ways(f, p)) return true;
  for (const NamedLocation& l : f.map.locations())
    if ((l.position - p).norm() < f.params.parking_spacing_m) return true;
  return false;
}

bool parking_place_at(const Floor& f, const Eigen::Vector2d& q, const Robot& r, bool packed) {
  // Off the lanes like slots and off the ways between named points (not in a crossing, a door or
  // a room's way in), clear of the slots and of the named points (robots parked there leave them
  // usable) and of the other robots. Packed: off the ways only, beside walls and closer to each
  // other (a room's floor away from its way in carries no traffic, so lanes do not matter there).
  const double spacing = packed ? 2.0 * f.effective_radius() + 0.2 : f.params.parking_spacing_m;
  const double clearance = packed ? f.effective_radius() + 0.1 : f.params.slots.min_clearance_m;
  if (f.walls.clearance(q, clearance) < clearance || !off_the_ways(f, q)) return false;
  for (const auto& [id, d] : f.docks())
    for (const Eigen::Vector2d& s : d.slots)
      if ((s - q).norm() < spacing) return false;
  for (const NamedLocation& l : f.map.locations())
    if ((l.position - q).norm() < spacing) return false;
  for (const Robot& o : f.robots()) {
    if (&o == &r) continue;
    if ((o.body.position() - q).norm() < spacing || ((!o.driving || o.returning) && (o.station - q).norm() < spacing))
      return false;
  }
  return true;
}

// How far robot r may drive to park: there and back (a start each way, friction both ways) for at
// most `park_energy_share` of what its battery holds. A CL0 with 355 J, waiting for a slot at
// Dock3, was parked 10 m away and ran flat driving back, and the robots coming to charge there
// jammed behind it.
double affordable_park_range(const Floor& f, const Robot& r) {
  const double spend = f.params.park_energy_share * r.meter.energy() - 2.0 * r.meter.start_j(r.class_speed);
  return std::max(0.0, spend / (2.0 * r.meter.rolling_j_per_m()));
}

// The nearest free parking place to `near` for robot r (see WorldParams), within the range it can
// afford. Packed: more places, as close as rooms allow (parking_place_at()), when the others are full.
std::optional<Eigen::Vector2d> parking_place(const Floor& f, const Eigen::Vector2d& near, const Robot& r, double range,
                                             bool packed = false) {
  range = std::min(range, affordable_park_range(f, r));
  if (range < f.effective_radius()) return std::nullopt;
  SlotParams around = f.params.slots;
  around.max_distance_m = range;
  if (packed) around.min_clearance_m = f.effective_radius() + 0.1;
  for (const Eigen::Vector2d& q : world::parking_slots(f.walls, near, around))
    if (parking_place_at(f, q, r, packed)) return q;
  return std::nullopt;
}

}  // namespace

LocationId dock_near(const Floor& f, const Eigen::Vector2d& p) {
  LocationId dock = kNoLocation;
  double best = f.map.grid().resolution();
  for (const auto& [id, d] : f.docks()) {
    const double dist = (d.point - p).norm();
    if (dist <= best) {
      best = dist;
      dock = id;
    }
  }
  return dock;
}

std::pair<LocationId, int> slot_at(const Floor& f, const Eigen::Vector2d& p, double tolerance) {
  for (const auto& [id, d] : f.docks())
    for (std::size_t k = 0; k < d.slots.size(); ++k)
      if ((d.slots[k] - p).norm() <= tolerance) return {id, static_cast<int>(k)};
  return {kNoLocation, -1};
}

std::vector<Eigen::Vector2d> slots_in_the_way(const Floor& f, const Robot& r, const Eigen::Vector2d& goal) {
  // Taken slots (reserved, or with a body on them), but not the robot's own nor its goal.
  std::vector<Eigen::Vector2d> slots;
  const int self = static_cast<int>(f.index_of(r));
  const double taken = 2.0 * f.effective_radius();
  for (const auto& [id, d] : f.docks())
    for (std::size_t k = 0; k < d.slots.size(); ++k) {
      const Eigen::Vector2d& q = d.slots[k];
      if (d.owner[k] == self || (q - goal).norm() < 1e-9 || (q - r.body.position()).norm() < taken) continue;
      if (slot_taken(f, d, k)) slots.push_back(q);
    }
  return slots;
}

void leave_dock(Floor& f, Robot& r) {
  // The slot's owner stays until its body is off the slot (update_docks()): a robot told to hold
  // there after charging still stands on it.
  if (r.waiting) {
    std::vector<std::size_t>& q = f.docks().at(r.dock).queue;
    q.erase(std::remove(q.begin(), q.end(), f.index_of(r)), q.end());
  }
  r.waiting = false;
  r.slot = -1;
  r.dock = kNoLocation;
  r.charging = false;
  r.dock_path.clear();
}

void ask_slot(Floor& f, std::size_t i, LocationId dock) {
  Robot& r = f.robots()[i];
  Dock& d = f.docks().at(dock);
  r.dock = dock;
  r.slot = -1;
  if (!d.slots.empty()) {
    // Its own slot if it still holds one there (a charge after the follow that brought it), else
    // the first free one, unless others wait already: first come first served.
    for (std::size_t k = 0; k < d.slots.size() && r.slot < 0; ++k)
      if (d.owner[k] == static_cast<int>(i)) r.slot = static_cast<int>(k);
    for (std::size_t k = 0; k < d.slots.size() && r.slot < 0 && d.queue.empty(); ++k)
      if (slot_free(f, d, k, i)) r.slot = static_cast<int>(k);
    if (r.slot < 0) {
      r.waiting = true;
      r.pull_over_at = 0;
      d.queue.push_back(i);
      r.driving = false;
      r.done = false;
      r.station = r.body.position();
      ++f.stats().slot_waits;
      return;
    }
    d.owner[static_cast<std::size_t>(r.slot)] = static_cast<int>(i);
  }
  go_to_dock(f, r);
}

void go_to_dock(Floor& f, Robot& r) {
  const Dock& d = f.docks().at(r.dock);
  const double taken = 2.0 * f.effective_radius();
  if (r.slot < 0) {  // a dock without slots: as near its point as the others let it
    start_path(f, r, route(f, r, d.point, f.map.plan(r.body.position(), d.point).value_or(std::vector<Eigen::Vector2d>{})),
               r.dock_cruise);
    return;
  }
  const Eigen::Vector2d slot = d.slots[static_cast<std::size_t>(r.slot)];
  if (r.kind == CommandKind::follow && !r.dock_path.empty()) {
    // Sent to the dock point itself: there, as commanded, while nobody else is at the dock (it
    // moves on to its slot if it stays; update_docks()): the point is on a way past the slots.
    const Eigen::Vector2d end = r.dock_path.back();
    const std::size_t i = f.index_of(r);
    bool taken_point = !d.queue.empty();
    for (const int o : d.owner) taken_point = taken_point || (o >= 0 && static_cast<std::size_t>(o) != i);
    for (const Robot& o : f.robots())
      taken_point = taken_point || (&o != &r && ((o.body.position() - end).norm() < taken ||
                                                 (o.driving && (o.follower.goal() - end).norm() < taken)));
    if (!taken_point) {
      start_path(f, r, route(f, r, end, r.dock_path), r.dock_cruise);
      return;
    }
  }
  start_path(f, r, route(f, r, slot, {}), r.dock_cruise);
}

namespace {

// A slot given up is free once its robot has left it; robots waiting for a slot get the free ones,
// first come first served.
void serve_queues(Floor& f) {
  const double taken = 2.0 * f.effective_radius();
  for (auto& [id, d] : f.docks()) {
    for (std::size_t k = 0; k < d.slots.size(); ++k) {
      const int o = d.owner[k];
      if (o < 0) continue;
      const Robot& r = f.robots()[static_cast<std::size_t>(o)];
      if ((r.dock != id || r.slot != static_cast<int>(k)) && (r.body.position() - d.slots[k]).norm() >= taken)
        d.owner[k] = -1;
    }
    while (!d.queue.empty()) {
      const std::size_t i = d.queue.front();
      std::size_t k = 0;
      while (k < d.slots.size() && !slot_free(f, d, k, i)) ++k;
      if (k == d.slots.size()) break;
      d.queue.erase(d.queue.begin());
      Robot& r = f.robots()[i];
      r.waiting = false;
      r.slot = static_cast<int>(k);
      d.owner[k] = static_cast<int>(i);
      go_to_dock(f, r);
    }
  }
}

// Which slots are taken: when that changes, the driving robots check their ways past them.
void note_taken_slots(Floor& f) {
  std::vector<char> taken_now;
  for (const auto& [id, d] : f.docks())
    for (std::size_t k = 0; k < d.slots.size(); ++k) taken_now.push_back(slot_taken(f, d, k));
  f.docks().note_taken_slots(std::move(taken_now));
}

void park(Floor& f, Robot& r, const Eigen::Vector2d& place) {
  move_station(f, r, place);
  r.parked = true;
  ++f.stats().parked_off;
}

// Robot i, idle or `waiting` for a slot, stands at dock `id` (on a slot if `on_slot`, else on its
// point): it moves on if it is in the way there.
void clear_dock(Floor& f, std::size_t i, LocationId id, Dock& d, bool on_slot, bool waiting) {
  Robot& r = f.robots()[i];
  const Eigen::Vector2d p = r.body.position();
  if (on_slot && !waiting && d.queue.empty()) return;  // nobody wants it
  if (!on_slot && !waiting) {
    if (r.dock == kNoLocation) {  // not sent to this dock: a free slot, if nobody waits
      for (std::size_t k = 0; k < d.slots.size() && r.dock != id && d.queue.empty(); ++k)
        if (slot_free(f, d, k, i)) {
          r.dock = id;
          r.slot = static_cast<int>(k);
          d.owner[k] = static_cast<int>(i);
        }
    }
    if (r.dock == id && r.slot >= 0) {
      move_station(f, r, d.slots[static_cast<std::size_t>(r.slot)]);
      ++f.stats().parked_off;
      return;
    }
  }
  // On a slot others wait for with no parking place near: anywhere on the floor, rather than
  // keep the slot from them for good (seen live: three idle robots, batteries full, held
  // three of Dock2's five slots while five robots waited, one of them for over an hour with a
  // request on board). Looking that far is costly: one that found nothing looks again later.
  if (!waiting && f.time < r.pull_over_at) return;
  std::optional<Eigen::Vector2d> place = parking_place(f, p, r, f.params.parking_range_m);
  if (!place && on_slot && !waiting) place = parking_place(f, p, r, f.params.parking_range_m, true);
  if (!place && on_slot && !waiting) place = parking_place(f, p, r, 4.0 * f.params.parking_range_m, true);
  if (!place && !waiting) r.pull_over_at = f.time + seconds_to_millis(5.0);
  if (place) {
    if (!waiting) leave_dock(f, r);  // its slot is free once it has left it
    park(f, r, *place);
  }
}

// Whether robot i stands at a dock with slots (on its point or a slot); clear_dock() there.
bool at_a_dock(Floor& f, std::size_t i, bool waiting) {
  const double taken = 2.0 * f.effective_radius();
  const Eigen::Vector2d p = f.robots()[i].body.position();
  for (auto& [id, d] : f.docks()) {
    if (d.slots.empty()) continue;
    const bool on_point = (p - d.point).norm() < taken;
    bool on_slot = false;
    for (const Eigen::Vector2d& q : d.slots) on_slot = on_slot || (p - q).norm() < taken;
    if (!on_point && !on_slot) continue;
    clear_dock(f, i, id, d, on_slot, waiting);
    return true;
  }
  return false;
}

// Idle robots in the way at a dock: on its point (a lane) they move to a slot; on a slot that
// others wait for, to a parking place. So does a robot waiting for a slot there, or on a way
// between named points (a robot left waiting for many minutes in a corridor by a full room was
// nudged about by all the traffic until its battery was flat, and then blocked the corridor).
void move_out_of_the_way(Floor& f, std::size_t i) {
  Robot& r = f.robots()[i];
  const Millis grace = seconds_to_millis(f.params.dock_idle_s);
  const bool idle = !r.driving && r.done && !r.charging && r.yield_to < 0;
  if (!idle) r.idle_since = -1;
  else if (r.idle_since < 0) r.idle_since = f.time;
  const bool waiting = r.waiting && !r.driving && r.yield_to < 0;
  if (!waiting && !(idle && f.time - r.idle_since >= grace)) return;
  const Eigen::Vector2d p = r.body.position();
  if (waiting && f.time >= r.pull_over_at && !off_the_ways(f, p)) {
    r.pull_over_at = f.time + seconds_to_millis(30.0);  // with no place free near, it looks again later
    // With the parking places near taken, packed into a room's floor off its way in: a robot
    // left waiting in a corridor is a stop for all the traffic past it (in a two-hour soak of the
    // 80-robot fleet, one waited 11 minutes in the corridor by Dock3, was pushed about by the
    // traffic until its battery was flat, and 50 robots jammed around it).
    std::optional<Eigen::Vector2d> place = parking_place(f, p, r, f.params.pull_over_range_m);
    if (!place) place = parking_place(f, p, r, f.params.pull_over_range_m, true);
    if (place) {
      park(f, r, *place);
      return;
    }
  }
  const bool at_dock = at_a_dock(f, i, waiting);
  // Holding with nothing to do elsewhere, on a way between named points or by one: off to a
  // parking place. Robots left standing in a ward's door or on its service point (where their
  // last drop-off was) boxed in the next robots serving it for minutes.
  if (at_dock || waiting || r.parked || r.kind != CommandKind::hold || !r.idle_hold || f.time < r.pull_over_at ||
      !in_the_way(f, p))
    return;
  r.pull_over_at = f.time + seconds_to_millis(30.0);  // with no place free, it looks again later
  std::optional<Eigen::Vector2d> place = parking_place(f, p, r, f.params.parking_range_m);
  if (!place) place = parking_place(f, p, r, f.params.parking_range_m, true);
  if (place) park(f, r, *place);
}

}  // namespace

void update_docks(Floor& f) {
  serve_queues(f);
  note_taken_slots(f);
  for (std::size_t i = 0; i < f.robots().size(); ++i) move_out_of_the_way(f, i);
}

void mark_still(Floor& f) {
  for (Robot& r : f.robots()) {
    const bool at_rest = !r.driving && r.yield_to < 0 && (r.body.position() - r.station).norm() < f.params.station_return_m;
    r.anchored = at_rest && slot_at(f, r.station, 1e-9).second >= 0;
    r.still = r.anchored || (at_rest && (r.parked || r.waiting));
  }
}

}  // namespace hmr::world
