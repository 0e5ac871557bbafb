#include "hmr/world/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>

#include "hmr/jump_point_search.hpp"

namespace hmr::world {
namespace {

Eigen::Vector2d normalized_or_zero(const Eigen::Vector2d& v) {
  const double n = v.norm();
  return n > 1e-9 ? Eigen::Vector2d(v / n) : Eigen::Vector2d::Zero();
}

Eigen::Vector2d rotate(const Eigen::Vector2d& v, double angle) { return Eigen::Rotation2Dd(angle) * v; }

double path_length(const std::vector<Eigen::Vector2d>& path) {
  double length = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) length += (path[k] - path[k - 1]).norm();
  return length;
}

// Distance from p to the segment ab.
double segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len_sq = ab.squaredNorm();
  const double t = len_sq > 1e-18 ? std::clamp((p - a).dot(ab) / len_sq, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Appends `more` to `path`, skipping a repeated joint.
void append(std::vector<Eigen::Vector2d>& path, const std::vector<Eigen::Vector2d>& more) {
  for (const Eigen::Vector2d& q : more)
    if (path.empty() || (q - path.back()).norm() > 1e-9) path.push_back(q);
}

// Smallest distance between two points moving linearly from a0 to a1 and from b0 to b1.
double closest_approach(const Eigen::Vector2d& a0, const Eigen::Vector2d& a1, const Eigen::Vector2d& b0,
                        const Eigen::Vector2d& b1) {
  const Eigen::Vector2d d0 = a0 - b0;
  const Eigen::Vector2d dd = (a1 - b1) - d0;
  const double len_sq = dd.squaredNorm();
  const double t = len_sq > 1e-18 ? std::clamp(-d0.dot(dd) / len_sq, 0.0, 1.0) : 0.0;
  return (d0 + t * dd).norm();
}

}  // namespace

World::World(Map map, const EnergyParams& energy, WorldParams params)
    : map_(std::move(map)), walls_(map_.grid()), energy_(energy), params_(params),
      dt_(millis_to_seconds(params.step_ms)) {
  if (params_.step_ms <= 0) throw std::invalid_argument("world: the step must be positive");
  for (LocationId id : map_.distances().docks()) {
    Dock& d = docks_[id];
    d.point = map_.location(id).position;
    d.slots = world::parking_slots(walls_, d.point, params_.slots);
    d.owner.assign(d.slots.size(), -1);
  }
  const double r_eff = effective_radius();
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
          const Eigen::Vector2d q = s + (params_.slots.spacing_m + 0.05 * k) * axis;
          if (walls_.clearance(q, params_.lanes.clearance_m) >= params_.lanes.clearance_m &&
              walls_.segment_clear(s, q, r_eff) && !near_slot(q, 2.0 * r_eff + 0.05))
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
        for (const Eigen::Vector2d& o : d.slots) slot = slot || (o - opposite).norm() < 0.5 * params_.slots.spacing_m;
        if (!slot) lateral.push_back(q);
      }
      d.lanes.push_back(std::move(lateral));
    }
  }
}

void World::add_robot(RobotId id, const RobotClass& cls, const Pose& start, std::optional<double> energy_j) {
  if (index_.contains(id)) throw std::invalid_argument("world: robot " + id.str() + " added twice");
  const double r = params_.body_radius_m;
  if (!walls_.disc_clear(start.position, r))
    throw std::invalid_argument("world: robot " + id.str() + " would start touching a wall");
  for (const Robot& o : robots_)
    if ((o.body.position() - start.position).norm() < 2.0 * r)
      throw std::invalid_argument("world: robot " + id.str() + " would start overlapping " + o.id.str());
  BodyLimits limits;
  limits.max_speed_mps = cls.speed_mps;
  limits.max_accel_mps2 = params_.max_accel_mps2;
  limits.max_decel_mps2 = params_.max_decel_mps2;
  limits.max_yaw_rate_rps = params_.max_yaw_rate_rps;
  limits.radius_m = r;
  Pose pose = start;
  pose.yaw = wrap_angle(pose.yaw);
  Robot robot(id, cls.speed_mps, Body(pose, limits),
              EnergyMeter(energy_.params(), cls.weight_kg, cls.initial_energy_j, energy_j.value_or(cls.initial_energy_j)));
  // The polygon depends on the speed only (among what differs between classes).
  auto cached = trackable_.find(limits.max_speed_mps);
  if (cached == trackable_.end())
    cached = trackable_.emplace(limits.max_speed_mps, trackable_polygon(limits, params_.tracking, dt_)).first;
  robot.trackable = cached->second;
  robot.station = start.position;
  if (robot.meter.empty()) robot.body.set_max_speed(0.0);
  index_[id] = robots_.size();
  robots_.push_back(std::move(robot));
  states_.emplace_back();
  report(robots_.back(), states_.back());
  priority_order_.push_back(robots_.size() - 1);
}

World::Robot& World::robot(RobotId id) {
  const auto it = index_.find(id);
  if (it == index_.end()) throw std::out_of_range("world: unknown robot " + id.str());
  return robots_[it->second];
}

const RobotState& World::state(RobotId id) const {
  const auto it = index_.find(id);
  if (it == index_.end()) throw std::out_of_range("world: unknown robot " + id.str());
  return states_[it->second];
}

const std::vector<Eigen::Vector2d>& World::parking_slots(LocationId dock) const {
  const auto it = docks_.find(dock);
  if (it == docks_.end()) throw std::out_of_range("world: location " + std::to_string(dock) + " is not a dock");
  return it->second.slots;
}

std::vector<Eigen::Vector2d> World::start_positions(const Eigen::Vector2d& point, std::size_t count) const {
  SlotParams anywhere = params_.slots;
  anywhere.min_clearance_m = effective_radius() + 0.05;
  anywhere.max_distance_m = 30.0;
  std::vector<Eigen::Vector2d> off_lanes, on_lanes;
  for (const Eigen::Vector2d& p : world::parking_slots(walls_, point, anywhere)) {
    bool taken = false;
    for (const Robot& o : robots_) taken = taken || (o.body.position() - p).norm() < 2.0 * effective_radius() + 0.05;
    if (taken) continue;
    (walls_.clearance(p, params_.slots.min_clearance_m) >= params_.slots.min_clearance_m ? off_lanes : on_lanes).push_back(p);
  }
  off_lanes.insert(off_lanes.end(), on_lanes.begin(), on_lanes.end());
  if (off_lanes.size() > count) off_lanes.resize(count);
  return off_lanes;
}

void add_fleet(World& world, const Fleet& fleet, std::uint64_t robots_per_class) {
  for (const RobotId& id : fleet.robots()) {
    if (robots_per_class > 0 && static_cast<std::uint64_t>(id.index) >= robots_per_class) continue;
    const RobotClass& cls = fleet.robot_class(id.cls);
    const auto place = world.start_positions(world.map().location(world.map().find(cls.start_dock)).position, 1);
    if (place.empty()) throw std::runtime_error("no room left near " + cls.start_dock + " for " + id.str());
    world.add_robot(id, cls, {place.front(), 0.0});
  }
}

LocationId World::dock_near(const Eigen::Vector2d& p) const {
  LocationId dock = kNoLocation;
  double best = map_.grid().resolution();
  for (const auto& [id, d] : docks_) {
    const double dist = (d.point - p).norm();
    if (dist <= best) {
      best = dist;
      dock = id;
    }
  }
  return dock;
}

std::pair<LocationId, int> World::slot_at(const Eigen::Vector2d& p, double tolerance) const {
  for (const auto& [id, d] : docks_)
    for (std::size_t k = 0; k < d.slots.size(); ++k)
      if ((d.slots[k] - p).norm() <= tolerance) return {id, static_cast<int>(k)};
  return {kNoLocation, -1};
}

bool World::slot_taken(const Dock& d, std::size_t slot) const {
  if (d.owner[slot] >= 0) return true;
  for (const Robot& o : robots_)
    if (!o.driving && (o.body.position() - d.slots[slot]).norm() < 2.0 * effective_radius()) return true;
  return false;
}

bool World::slot_free(const Dock& d, std::size_t slot, std::size_t except) const {
  if (d.owner[slot] >= 0 && static_cast<std::size_t>(d.owner[slot]) != except) return false;
  // Whoever stands there (parked without a slot, or leaving it) takes it too.
  const double taken = 2.0 * effective_radius();
  for (std::size_t j = 0; j < robots_.size(); ++j)
    if (j != except && (robots_[j].body.position() - d.slots[slot]).norm() < taken) return false;
  return true;
}

void World::leave_dock(Robot& r) {
  // The slot's owner stays until its body is off the slot (update_docks()): a robot told to hold
  // there after charging still stands on it.
  if (r.waiting) {
    std::vector<std::size_t>& q = docks_.at(r.dock).queue;
    q.erase(std::remove(q.begin(), q.end(), index_of(r)), q.end());
  }
  r.waiting = false;
  r.slot = -1;
  r.dock = kNoLocation;
  r.charging = false;
  r.dock_path.clear();
}

std::vector<Eigen::Vector2d> World::drivable(std::vector<Eigen::Vector2d> path, const Eigen::Vector2d& from,
                                             const std::vector<Eigen::Vector2d>& slots) const {
  // Plans start at the robot's cell centre, which may lie behind it: go straight to the first
  // waypoint in clear sight instead. A robot moved off to park since its agent last heard of it
  // may be out of sight of the path's start: it drives there on the map first.
  const double clearance = effective_radius() + 0.05;
  if (!path.empty() && (path.front() - from).norm() > 1e-9) {
    std::optional<std::vector<Eigen::Vector2d>> lead;
    if (!walls_.segment_clear(from, path.front(), clearance)) lead = map_.plan(from, path.front());
    if (lead && lead->size() >= 2) path.insert(path.begin(), lead->begin(), lead->end() - 1);
    else path.insert(path.begin(), from);
  }
  while (path.size() >= 3 && walls_.segment_clear(path[0], path[2], clearance) && clear_of_slots(path[0], path[2], slots))
    path.erase(path.begin() + 1);
  return right_lane(path, walls_, params_.lanes, slots, 2.0 * effective_radius());
}

std::vector<Eigen::Vector2d> World::slots_in_the_way(const Robot& r, const Eigen::Vector2d& goal) const {
  // Taken slots (reserved, or with a body on them), but not the robot's own nor its goal.
  std::vector<Eigen::Vector2d> slots;
  const int self = static_cast<int>(index_of(r));
  const double taken = 2.0 * effective_radius();
  for (const auto& [id, d] : docks_)
    for (std::size_t k = 0; k < d.slots.size(); ++k) {
      const Eigen::Vector2d& q = d.slots[k];
      if (d.owner[k] == self || (q - goal).norm() < 1e-9 || (q - r.body.position()).norm() < taken) continue;
      if (slot_taken(d, k)) slots.push_back(q);
    }
  return slots;
}

bool World::outranks(const Robot& a, const Robot& b) {
  if (a.driving != b.driving) return a.driving;
  return a.leg_start != b.leg_start ? a.leg_start < b.leg_start : a.id < b.id;
}

void World::start_path(Robot& r, std::vector<Eigen::Vector2d> path, double cruise) {
  r.leg_start = time_;
  r.parked = false;
  r.route_version = slots_version_;
  r.follower = PathFollower(std::move(path), std::min(cruise, r.class_speed), params_.follower);
  r.driving = true;
  r.done = false;
  r.best_remaining = std::numeric_limits<double>::infinity();
  r.last_progress = time_;
  r.stuck = false;
  r.yield_to = -1;
  r.replanned = false;
  r.returning = false;
}

void World::hold(RobotId id, std::uint64_t command_id, bool idle) {
  Robot& r = robot(id);
  leave_dock(r);
  r.kind = CommandKind::hold;
  r.command_id = command_id;
  r.driving = false;
  r.done = true;
  r.station = r.body.position();
  r.parked = false;  // stays here, unless idle and here is in the way (update_docks())
  r.idle_hold = idle;
  report(r, states_[index_[id]]);
}

void World::follow(RobotId id, std::vector<Eigen::Vector2d> path, double max_speed_mps, std::uint64_t command_id) {
  Robot& r = robot(id);
  leave_dock(r);
  r.kind = CommandKind::follow;
  r.command_id = command_id;
  const LocationId dock = path.empty() ? kNoLocation : dock_near(path.back());
  if (path.empty()) {
    r.driving = false;
    r.done = true;
    r.station = r.body.position();
  } else if (dock != kNoLocation && !docks_.at(dock).slots.empty()) {
    // To a dock: a slot is kept for it (for the charge that follows), or it waits for one.
    r.dock_path = std::move(path);
    r.dock_cruise = max_speed_mps;
    ask_slot(index_[id], dock);
  } else {
    const Eigen::Vector2d goal = path.back();
    start_path(r, route(r, goal, std::move(path)), max_speed_mps);
  }
  report(r, states_[index_[id]]);
}

void World::charge(RobotId id, const std::vector<Eigen::Vector2d>& path, std::uint64_t command_id,
                   std::optional<Millis> duration) {
  Robot& r = robot(id);
  const LocationId dock = dock_near(path.empty() ? r.body.position() : path.back());
  if (dock == kNoLocation) throw std::invalid_argument("world: the charge path of " + id.str() + " ends at no dock");
  leave_dock(r);
  r.kind = CommandKind::charge;
  r.command_id = command_id;
  r.charge_duration = duration.value_or(energy_.charging_time());
  r.charged = 0;
  r.dock_path = path;
  r.dock_cruise = r.class_speed;
  ask_slot(index_[id], dock);
  report(r, states_[index_[id]]);
}

void World::ask_slot(std::size_t i, LocationId dock) {
  Robot& r = robots_[i];
  Dock& d = docks_.at(dock);
  r.dock = dock;
  r.slot = -1;
  if (!d.slots.empty()) {
    // Its own slot if it still holds one there (a charge after the follow that brought it), else
    // the first free one, unless others wait already: first come first served.
    for (std::size_t k = 0; k < d.slots.size() && r.slot < 0; ++k)
      if (d.owner[k] == static_cast<int>(i)) r.slot = static_cast<int>(k);
    for (std::size_t k = 0; k < d.slots.size() && r.slot < 0 && d.queue.empty(); ++k)
      if (slot_free(d, k, i)) r.slot = static_cast<int>(k);
    if (r.slot < 0) {
      r.waiting = true;
      r.pull_over_at = 0;
      d.queue.push_back(i);
      r.driving = false;
      r.done = false;
      r.station = r.body.position();
      ++stats_.slot_waits;
      return;
    }
    d.owner[static_cast<std::size_t>(r.slot)] = static_cast<int>(i);
  }
  go_to_dock(r);
}

void World::go_to_dock(Robot& r) {
  const Dock& d = docks_.at(r.dock);
  const double taken = 2.0 * effective_radius();
  if (r.slot < 0) {  // a dock without slots: as near its point as the others let it
    start_path(r, route(r, d.point, map_.plan(r.body.position(), d.point).value_or(std::vector<Eigen::Vector2d>{})),
               r.dock_cruise);
    return;
  }
  const Eigen::Vector2d slot = d.slots[static_cast<std::size_t>(r.slot)];
  if (r.kind == CommandKind::follow && !r.dock_path.empty()) {
    // Sent to the dock point itself: there, as commanded, while nobody else is at the dock (it
    // moves on to its slot if it stays; update_docks()): the point is on a way past the slots.
    const Eigen::Vector2d end = r.dock_path.back();
    const std::size_t i = index_of(r);
    bool taken_point = !d.queue.empty();
    for (const int o : d.owner) taken_point = taken_point || (o >= 0 && static_cast<std::size_t>(o) != i);
    for (const Robot& o : robots_)
      taken_point = taken_point || (&o != &r && ((o.body.position() - end).norm() < taken ||
                                                 (o.driving && (o.follower.goal() - end).norm() < taken)));
    if (!taken_point) {
      start_path(r, route(r, end, r.dock_path), r.dock_cruise);
      return;
    }
  }
  start_path(r, route(r, slot, {}), r.dock_cruise);
}

void World::move_station(Robot& r, const Eigen::Vector2d& target) {
  const bool done = r.done;
  const Millis leg_start = r.leg_start;
  start_path(r, route(r, target, {}), r.class_speed);
  r.done = done;
  r.leg_start = leg_start;
  r.returning = true;
  r.station = target;
}

bool World::off_the_ways(const Eigen::Vector2d& q) const {
  // A raster of where traffic goes, built on first use: near the paths between the named points,
  // in their right lanes (up to the lane offset to their right) and a robot's width beside.
  constexpr double kCell = 0.25;
  const OccupancyGrid& grid = map_.grid();
  const Eigen::Vector2d origin = grid.origin();
  const int w = static_cast<int>(std::ceil(grid.width() * grid.resolution() / kCell));
  const int h = static_cast<int>(std::ceil(grid.height() * grid.resolution() / kCell));
  if (ways_.empty()) {
    // The sampled paths, then a two-pass chamfer distance transform over the raster.
    const double reach = params_.lanes.offset_m + 2.0 * effective_radius();
    const std::size_t cells = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<double> dist(cells, inf);
    const auto at = [&](int i, int j) -> double& { return dist[static_cast<std::size_t>(j) * static_cast<std::size_t>(w) + static_cast<std::size_t>(i)]; };
    const std::size_t count = map_.locations().size();
    for (LocationId a = 0; a < count; ++a)
      for (LocationId b = static_cast<LocationId>(a + 1); b < count; ++b) {
        const std::vector<Eigen::Vector2d> path = map_.path(a, b);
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
    ways_.resize(cells);
    for (std::size_t c = 0; c < cells; ++c) ways_[c] = dist[c] <= reach;
  }
  const Eigen::Vector2d p = q - origin;
  const int i = static_cast<int>(std::floor(p.x() / kCell)), j = static_cast<int>(std::floor(p.y() / kCell));
  if (i < 0 || j < 0 || i >= w || j >= h) return false;
  return ways_[static_cast<std::size_t>(j) * static_cast<std::size_t>(w) + static_cast<std::size_t>(i)] == 0;
}

bool World::parking_place_at(const Eigen::Vector2d& q, const Robot& r, bool packed) const {
  // Off the lanes like slots and off the ways between named points (not in a crossing, a door or
  // a room's way in), clear of the slots and of the named points (robots parked there leave them
  // usable) and of the other robots. Packed: off the ways only, beside walls and closer to each
  // other (a room's floor away from its way in carries no traffic, so lanes do not matter there).
  const double spacing = packed ? 2.0 * effective_radius() + 0.2 : params_.parking_spacing_m;
  const double clearance = packed ? effective_radius() + 0.1 : params_.slots.min_clearance_m;
  if (walls_.clearance(q, clearance) < clearance || !off_the_ways(q)) return false;
  for (const auto& [id, d] : docks_)
    for (const Eigen::Vector2d& s : d.slots)
      if ((s - q).norm() < spacing) return false;
  for (const NamedLocation& l : map_.locations())
    if ((l.position - q).norm() < spacing) return false;
  for (const Robot& o : robots_) {
    if (&o == &r) continue;
    if ((o.body.position() - q).norm() < spacing || ((!o.driving || o.returning) && (o.station - q).norm() < spacing))
      return false;
  }
  return true;
}

std::optional<Eigen::Vector2d> World::parking_place(const Eigen::Vector2d& near, const Robot& r, double range,
                                                    bool packed) const {
  SlotParams around = params_.slots;
  around.max_distance_m = range;
  if (packed) around.min_clearance_m = effective_radius() + 0.1;
  for (const Eigen::Vector2d& q : world::parking_slots(walls_, near, around))
    if (parking_place_at(q, r, packed)) return q;
  return std::nullopt;
}

void World::update_docks() {
  const double taken = 2.0 * effective_radius();
  for (auto& [id, d] : docks_) {
    // A slot given up is free once its robot has left it.
    for (std::size_t k = 0; k < d.slots.size(); ++k) {
      const int o = d.owner[k];
      if (o < 0) continue;
      const Robot& r = robots_[static_cast<std::size_t>(o)];
      if ((r.dock != id || r.slot != static_cast<int>(k)) && (r.body.position() - d.slots[k]).norm() >= taken)
        d.owner[k] = -1;
    }
    // First come first served.
    while (!d.queue.empty()) {
      const std::size_t i = d.queue.front();
      std::size_t k = 0;
      while (k < d.slots.size() && !slot_free(d, k, i)) ++k;
      if (k == d.slots.size()) break;
      d.queue.erase(d.queue.begin());
      Robot& r = robots_[i];
      r.waiting = false;
      r.slot = static_cast<int>(k);
      d.owner[k] = static_cast<int>(i);
      go_to_dock(r);
    }
  }
  // Which slots are taken: when that changes, the driving robots check their ways past them.
  std::vector<char> taken_now;
  for (const auto& [id, d] : docks_)
    for (std::size_t k = 0; k < d.slots.size(); ++k) taken_now.push_back(slot_taken(d, k));
  if (taken_now != slots_taken_) {
    slots_taken_ = std::move(taken_now);
    ++slots_version_;
  }
  // Idle robots in the way at a dock: on its point (a lane) they move to a slot; on a slot that
  // others wait for, to a parking place. So does a robot waiting for a slot there, or on a way
  // between named points (a robot left waiting for many minutes in a corridor by a full room was
  // nudged about by all the traffic until its battery was flat, and then blocked the corridor).
  const Millis grace = seconds_to_millis(params_.dock_idle_s);
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    Robot& r = robots_[i];
    const bool idle = !r.driving && r.done && !r.charging && r.yield_to < 0;
    if (!idle) r.idle_since = -1;
    else if (r.idle_since < 0) r.idle_since = time_;
    const bool waiting = r.waiting && !r.driving && r.yield_to < 0;
    if (!waiting && !(idle && time_ - r.idle_since >= grace)) continue;
    const Eigen::Vector2d p = r.body.position();
    if (waiting && time_ >= r.pull_over_at && !off_the_ways(p)) {
      r.pull_over_at = time_ + seconds_to_millis(30.0);  // with no place free near, it looks again later
      if (const std::optional<Eigen::Vector2d> place = parking_place(p, r, params_.pull_over_range_m)) {
        move_station(r, *place);
        r.parked = true;
        ++stats_.parked_off;
        continue;
      }
    }
    bool at_a_dock = false;
    for (auto& [id, d] : docks_) {
      if (d.slots.empty()) continue;
      const bool on_point = (p - d.point).norm() < taken;
      bool on_slot = false;
      for (const Eigen::Vector2d& q : d.slots) on_slot = on_slot || (p - q).norm() < taken;
      if (!on_point && !on_slot) continue;
      at_a_dock = true;
      if (on_slot && !waiting && d.queue.empty()) break;  // nobody wants it
      if (!on_slot && !waiting) {
        if (r.dock == kNoLocation) {  // not sent to this dock: a free slot, if nobody waits
          for (std::size_t k = 0; k < d.slots.size() && r.dock != id && d.queue.empty(); ++k)
            if (slot_free(d, k, i)) {
              r.dock = id;
              r.slot = static_cast<int>(k);
              d.owner[k] = static_cast<int>(i);
            }
        }
        if (r.dock == id && r.slot >= 0) {
          move_station(r, d.slots[static_cast<std::size_t>(r.slot)]);
          ++stats_.parked_off;
          break;
        }
      }
      // On a slot others wait for with no parking place near: anywhere on the floor, rather than
      // keep the slot from them for good (seen live: three idle robots, batteries full, held
      // three of Dock2's five slots while five robots waited, one of them for over an hour with a
      // request on board). Looking that far is costly: one that found nothing looks again later.
      if (!waiting && time_ < r.pull_over_at) break;
      std::optional<Eigen::Vector2d> place = parking_place(p, r, params_.parking_range_m);
      if (!place && on_slot && !waiting) place = parking_place(p, r, params_.parking_range_m, true);
      if (!place && on_slot && !waiting) place = parking_place(p, r, 4.0 * params_.parking_range_m, true);
      if (!place && !waiting) r.pull_over_at = time_ + seconds_to_millis(5.0);
      if (place) {
        if (!waiting) leave_dock(r);  // its slot is free once it has left it
        move_station(r, *place);
        r.parked = true;
        ++stats_.parked_off;
      }
      break;
    }
    // Holding with nothing to do elsewhere, on a way between named points or by one: off to a
    // parking place. Robots left standing in a ward's door or on its service point (where their
    // last drop-off was) boxed in the next robots serving it for minutes.
    if (at_a_dock || waiting || r.parked || r.kind != CommandKind::hold || !r.idle_hold || time_ < r.pull_over_at ||
        !in_the_way(p))
      continue;
    r.pull_over_at = time_ + seconds_to_millis(30.0);  // with no place free, it looks again later
    std::optional<Eigen::Vector2d> place = parking_place(p, r, params_.parking_range_m);
    if (!place) place = parking_place(p, r, params_.parking_range_m, true);
    if (place) {
      move_station(r, *place);
      r.parked = true;
      ++stats_.parked_off;
    }
  }
}

bool World::in_the_way(const Eigen::Vector2d& p) const {
  if (!off_the_ways(p)) return true;
  for (const NamedLocation& l : map_.locations())
    if ((l.position - p).norm() < params_.parking_spacing_m) return true;
  return false;
}

bool World::clear_of_slots(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const std::vector<Eigen::Vector2d>& slots) const {
  const double apart = 2.0 * effective_radius() - 1e-9;
  for (const Eigen::Vector2d& s : slots)
    if (segment_distance(s, a, b) < apart) return false;
  return true;
}

bool World::passes_slots_well(const std::vector<Eigen::Vector2d>& path, const std::vector<Eigen::Vector2d>& slots) const {
  const double beside = params_.slots.min_clearance_m;
  for (std::size_t k = 0; k + 1 < path.size() && !slots.empty(); ++k) {
    const Eigen::Vector2d ab = path[k + 1] - path[k];
    const double len = ab.norm();
    if (len < 1e-9) continue;
    if (!clear_of_slots(path[k], path[k + 1], slots)) return false;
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

std::vector<Eigen::Vector2d> World::plan_beside_slots(const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                                                      const std::vector<Eigen::Vector2d>& slots) const {
  // On the grid with the slots' cells closed; where the plan passes slots with them on its right
  // (the wrong way), those cells are closed too and it plans again.
  OccupancyGrid grid = map_.grid();
  GridCell a = grid.cell_of(from);
  const GridCell b = grid.cell_of(to);
  for (const Eigen::Vector2d& q : slots)
    if (!(grid.cell_of(q) == b)) grid.set_free(grid.cell_of(q), false);
  a = start_cell(grid, from, slots);
  const double beside = params_.slots.min_clearance_m;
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
  if (best.empty()) best = map_.plan(from, to).value_or(std::vector<Eigen::Vector2d>{from, to});
  return best;
}

std::vector<Eigen::Vector2d> World::route(const Robot& r, const Eigen::Vector2d& goal, std::vector<Eigen::Vector2d> given) const {
  const Eigen::Vector2d p = r.body.position();
  const auto [out_dock, out_slot] = slot_at(p, params_.follower.arrival_tolerance_m);
  const auto [in_dock, in_slot] = slot_at(goal, 1e-9);
  const bool same = out_slot >= 0 && out_dock == in_dock && out_slot == in_slot;
  const std::vector<Eigen::Vector2d> slots = slots_in_the_way(r, goal);
  if (same) return drivable({p, goal}, p, slots);
  std::vector<Eigen::Vector2d> plain;
  if (out_slot < 0 && in_slot < 0) {
    // The given path, or a plan, when it keeps clear of the taken slots with them on its left.
    // A robot parked off since its agent last heard of it (out of sight of the path's start)
    // goes from where it is: back to the start first would cost a battery it may not have.
    const double clearance = effective_radius() + 0.05;
    if (given.empty() || !walls_.segment_clear(p, given.front(), clearance))
      given = map_.plan(p, goal).value_or(std::vector<Eigen::Vector2d>{p, goal});
    plain = drivable(std::move(given), p, slots);
    if (passes_slots_well(plain, slots)) return plain;
  }
  // The direction of travel at a slot, from the plain plan: towards its first point 2 m away.
  const auto heading = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b, bool at_start) {
    std::vector<Eigen::Vector2d> plain = map_.plan(a, b).value_or(std::vector<Eigen::Vector2d>{a, b});
    if (!at_start) std::reverse(plain.begin(), plain.end());
    const Eigen::Vector2d& from = plain.front();
    Eigen::Vector2d to = plain.back();
    for (const Eigen::Vector2d& q : plain)
      if ((q - from).norm() >= 2.0) {
        to = q;
        break;
      }
    return normalized_or_zero(at_start ? Eigen::Vector2d(to - from) : Eigen::Vector2d(from - to));
  };
  // Of the points beside a slot, the one most to the right of the direction of travel: the line
  // of slots is then on the robot's left, as on every way past them.
  const auto right_side = [](const Eigen::Vector2d& slot, const std::vector<Eigen::Vector2d>& sides,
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
  };
  std::vector<Eigen::Vector2d> head{p}, tail;
  Eigen::Vector2d from = p, to = goal;
  if (out_slot >= 0) {
    const Dock& d = docks_.at(out_dock);
    const std::size_t k = static_cast<std::size_t>(out_slot);
    if (!d.sides[k].empty()) {
      from = right_side(d.slots[k], d.sides[k], heading(d.slots[k], goal, true));
      head.push_back(from);
    }
  }
  if (in_slot >= 0) {
    const Dock& d = docks_.at(in_dock);
    const std::size_t k = static_cast<std::size_t>(in_slot);
    if (!d.sides[k].empty()) {
      // Already in a lane beside the slots: from that side; else from the right of the way in.
      bool beside = false;
      for (const std::vector<Eigen::Vector2d>& lanes : d.lanes)
        for (const Eigen::Vector2d& q : lanes) beside = beside || (q - from).norm() <= effective_radius();
      Eigen::Vector2d side = right_side(d.slots[k], d.sides[k], heading(from, d.slots[k], false));
      if (beside)
        for (const Eigen::Vector2d& q : d.sides[k])
          if ((q - from).norm() < (side - from).norm()) side = q;
      to = side;
      tail.push_back(side);
    }
    tail.push_back(goal);
  }
  // Between: past the slots the right way, shortcut while clear of walls and slots, in its lane.
  std::vector<Eigen::Vector2d> mid = plan_beside_slots(from, to, slots);
  const double clearance = effective_radius() + 0.05;
  const auto clear = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return walls_.segment_clear(a, b, clearance) && clear_of_slots(a, b, slots);
  };
  while (mid.size() >= 3 && clear(mid[0], mid[2])) mid.erase(mid.begin() + 1);
  while (mid.size() >= 3 && clear(mid[mid.size() - 3], mid.back())) mid.erase(mid.end() - 2);
  std::vector<Eigen::Vector2d> path = head;
  append(path, right_lane(mid, walls_, params_.lanes, slots, 2.0 * effective_radius()));
  append(path, tail);
  // The way past the slots may be a long way round (a lane closed by a slot's line in a
  // connector). Its agent planned the plain way: a round way the battery cannot afford with a
  // margin would leave the robot flat on the floor (a CL0 ran out 1.5 m from Washroom1, blocking
  // its door), so then it passes the slots the wrong way, as its agent planned.
  if (!plain.empty()) {
    const double extra_m = path_length(path) - path_length(plain);
    const double per_m = energy_.params().friction_coefficient * energy_.params().gravity_mps2 * r.meter.mass();
    const double left_after_plain = r.meter.energy() - per_m * path_length(plain);
    if (extra_m > 0.0 && per_m * extra_m > params_.round_way_energy_share * left_after_plain) return plain;
  }
  return path;
}

void World::set_load(RobotId id, double kg) {
  Robot& r = robot(id);
  r.meter.set_load(std::max(0.0, kg));
  report(r, states_[index_[id]]);
}

std::optional<std::vector<Eigen::Vector2d>> World::plan_around_jam(const Robot& r) const {
  OccupancyGrid grid = map_.grid();
  const Eigen::Vector2d p = r.body.position();
  const Eigen::Vector2d target = r.follower.goal();
  const GridCell goal = grid.cell_of(target);
  // Closed: the cells of the stopped robots nearby, and of the taken slots.
  const std::vector<Eigen::Vector2d> slots = slots_in_the_way(r, target);
  std::vector<Eigen::Vector2d> closed = slots;
  for (const Robot& o : robots_) {
    if (&o == &r || (o.body.speed() > params_.follower.arrival_speed_mps && !o.stuck)) continue;
    if ((o.body.position() - p).norm() <= params_.detour_range_m) closed.push_back(o.body.position());
  }
  for (const Eigen::Vector2d& q : closed) {
    const GridCell c = grid.cell_of(q);
    if (grid.contains(c) && !(c == goal)) grid.set_free(c, false);
  }
  const GridCell own = start_cell(grid, p, slots);
  const std::optional<GridPath> cells = jump_point_search(grid, own, goal);
  if (!cells || cells->cost_cells * grid.resolution() > r.guidance.remaining_m + params_.detour_extra_m) return std::nullopt;
  std::vector<Eigen::Vector2d> path{p};
  for (GridCell c : cells->waypoints) append(path, {grid.center_of(c)});
  append(path, {target});
  return path;
}

GridCell World::start_cell(OccupancyGrid& grid, const Eigen::Vector2d& from, const std::vector<Eigen::Vector2d>& slots) const {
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
      if (!grid.free(c) || !walls_.segment_clear(from, q, effective_radius()) || !clear_of_slots(from, q, slots)) continue;
      if ((q - from).norm() < best_d) {
        best_d = (q - from).norm();
        best = c;
      }
    }
  if (best == own) grid.set_free(own, map_.grid().free(own));
  return best;
}

Eigen::Vector2d World::station_velocity(const Robot& r) const {
  const Eigen::Vector2d to = r.station - r.body.position();
  const double d = to.norm();
  if (d <= params_.station_deadband_m) return Eigen::Vector2d::Zero();
  return to * (std::min(params_.station_speed_mps, params_.station_gain_per_s * d) / d);
}

void World::guide(Robot& r) {
  if (!r.driving) {
    // Pushed well off its station (by traffic, or after giving way): drive back like on any path,
    // so that the deadlock rules apply on the way; its command is not affected.
    if (r.yield_to < 0 && (r.station - r.body.position()).norm() > params_.station_return_m) {
      const bool done = r.done, parked = r.parked;
      const Millis leg_start = r.leg_start;
      start_path(r, route(r, r.station, {}), params_.station_speed_mps);
      r.done = done;
      r.parked = parked;
      r.leg_start = leg_start;
      r.returning = true;
    } else {
      r.preferred = station_velocity(r);
      return;
    }
  }
  const Eigen::Vector2d p = r.body.position();
  const double speed = r.body.speed();
  if (r.route_version != slots_version_) {
    // Slots were taken or left: a way now running through one, or past it the wrong way, is
    // planned again.
    r.route_version = slots_version_;
    const std::vector<Eigen::Vector2d> ahead = r.follower.ahead();
    if (!passes_slots_well(ahead, slots_in_the_way(r, r.follower.goal()))) {
      r.follower = PathFollower(route(r, r.follower.goal(), {}), r.follower.cruise(), params_.follower);
      r.best_remaining = r.follower.guide(p, speed).remaining_m;  // a new baseline, the same stuck clock
      ++stats_.replans;
    }
  }
  PathFollower::Guidance g = r.follower.guide(p, speed);
  const bool lost = g.off_path_m > params_.replan_off_path_m ||
                    (!g.at_goal && !walls_.segment_clear(p, g.target, params_.body_radius_m));
  if (lost && (!r.replanned || time_ - r.last_replan >= seconds_to_millis(params_.replan_interval_s))) {
    r.last_replan = time_;
    r.replanned = true;
    if (auto path = map_.plan(p, r.follower.goal())) {
      r.follower = PathFollower(route(r, r.follower.goal(), std::move(*path)), r.follower.cruise(), params_.follower);
      g = r.follower.guide(p, speed);
      r.best_remaining = g.remaining_m;  // the new path's length is the new baseline
      ++stats_.replans;
    }
  }
  // Stuck for long: look for a way round the jam, with the cells of the stopped robots nearby
  // closed. The hospital's corridors form rings, so there often is one.
  if (r.stuck && time_ - r.last_progress >= seconds_to_millis(params_.detour_after_s) &&
      time_ - r.last_detour >= seconds_to_millis(params_.detour_interval_s)) {
    r.last_detour = time_;
    const std::vector<Eigen::Vector2d> slots = slots_in_the_way(r, r.follower.goal());
    std::optional<std::vector<Eigen::Vector2d>> detour = plan_around_jam(r);
    if (detour) detour = drivable(std::move(*detour), p, slots);
    if (detour && passes_slots_well(*detour, slots)) {
      r.follower = PathFollower(std::move(*detour), r.follower.cruise(), params_.follower);
      g = r.follower.guide(p, speed);
      r.best_remaining = g.remaining_m;
      r.last_progress = time_;
      ++stats_.detours;
    }
  }
  r.guidance = g;
  if (g.remaining_m < r.best_remaining - params_.stuck_progress_m || r.best_remaining == std::numeric_limits<double>::infinity()) {
    r.best_remaining = g.remaining_m;
    r.last_progress = time_;
  }
  const double slow = params_.follower.arrival_speed_mps;
  bool arrived = g.at_goal && speed <= slow;
  const double to_goal = (r.follower.goal() - p).norm();
  // (A robot going to its slot has it to itself: it goes all the way.)
  const bool to_slot =
      r.slot >= 0 && (r.follower.goal() - docks_.at(r.dock).slots[static_cast<std::size_t>(r.slot)]).norm() < 1e-9;
  if (!arrived && !to_slot && speed <= slow &&
      to_goal <= params_.crowded_goal_radius_m && time_ - r.last_progress >= seconds_to_millis(params_.crowded_wait_s)) {
    // Someone else stays on the goal, or hems this robot in for long: this is as near as the
    // place allows.
    const double taken = 2.0 * effective_radius();
    const double hemmed = taken + params_.blocking_gap_m;
    const bool long_stuck = time_ - r.last_progress >= seconds_to_millis(params_.crowded_hemmed_s);
    for (const Robot& o : robots_)
      if (&o != &r && ((!o.driving && (o.body.position() - r.follower.goal()).norm() < taken) ||
                       (long_stuck && (o.body.position() - p).norm() < hemmed))) {
        arrived = true;
        ++stats_.crowded_arrivals;
        break;
      }
  }
  if (arrived && r.returning) {
    r.driving = false;
    r.returning = false;
    r.stuck = false;
    if (!g.at_goal) r.station = p;  // someone else stays on it: this is the station now
    r.preferred = station_velocity(r);
    return;
  }
  if (arrived) {
    r.driving = false;
    r.stuck = false;
    // A slot is the station itself: slots are far enough apart that parked robots never press
    // on each other, which points within the arrival tolerance of them might.
    r.station = to_slot ? r.follower.goal() : p;
    if (r.kind == CommandKind::charge) {
      r.charging = true;
      r.charged = 0;
      r.charge_from_j = r.meter.energy();
    } else {
      r.done = true;
    }
    r.preferred = station_velocity(r);
    return;
  }
  r.preferred = g.velocity;  // zero at the goal: brake there
}

void World::follow_traffic(Robot& r) {
  const double speed = r.preferred.norm();
  if (speed <= 0.0) return;
  const Eigen::Vector2d dir = r.preferred / speed;
  const double lane = 2.0 * effective_radius();
  double cap = speed;
  for (const Robot& o : robots_) {
    if (&o == &r || !o.driving || o.yield_to >= 0) continue;  // only behind traffic on its way
    const Eigen::Vector2d rel = o.body.position() - r.body.position();
    const double ahead = rel.dot(dir);
    if (ahead <= 0.0 || ahead > params_.follow_range_m || std::abs(orca::det(dir, rel)) >= lane) continue;
    const double along = o.body.velocity().dot(dir);
    if (along < params_.follow_min_speed_mps) continue;  // queues and jams: avoidance and the deadlock rules
    const double gap = ahead - lane;
    cap = std::min(cap, std::max(0.0, along + params_.follow_gain_per_s * (gap - params_.follow_gap_m)));
  }
  r.preferred = dir * cap;
}

void World::resolve_deadlocks() {
  const double contact = 2.0 * effective_radius() + params_.blocking_gap_m;
  const double clear = 2.0 * effective_radius() + 0.1;  // this far off a path is out of its way
  const double horizon = params_.yield_horizon_m;
  const auto heading_of = [](const Robot& r) {
    Eigen::Vector2d d = normalized_or_zero(r.preferred);
    if (d.isZero()) d = normalized_or_zero(r.guidance.target - r.body.position());
    return d;
  };
  // Where a robot giving way to `leader` goes: off the leader's path ahead, to the side it is
  // already on (the right when on it), and along the path, away from the leader. Zero once out
  // of the way.
  const auto make_way = [&](const Robot& leader, const Robot& o) -> Eigen::Vector2d {
    const Eigen::Vector2d p = o.body.position();
    const PathFollower::Nearest n = leader.follower.nearest_ahead(p, horizon);
    if (n.distance >= clear) return Eigen::Vector2d::Zero();
    // To the side it is already on (the right when on the path), else the other side, else
    // straight along: the first of these with floor to go to.
    const double lateral = orca::det(n.direction, p - n.point);
    const double side = lateral > 0.05 ? 1.0 : -1.0;
    const Eigen::Vector2d aside(-side * n.direction.y(), side * n.direction.x());
    const Eigen::Vector2d options[] = {normalized_or_zero(aside + 0.7 * n.direction),
                                       normalized_or_zero(-aside + 0.7 * n.direction), n.direction};
    for (const Eigen::Vector2d& way : options)
      if (walls_.clearance(p + 0.5 * way, effective_radius()) >= effective_radius()) return way;
    return options[0];
  };
  // A give-way ends after its time, when the robot given way to no longer drives or gives way
  // itself, or once it has gone past.
  for (Robot& o : robots_) {
    if (o.yield_to < 0) continue;
    const Robot& leader = robots_[static_cast<std::size_t>(o.yield_to)];
    const Eigen::Vector2d rel = o.body.position() - leader.body.position();
    const bool over = time_ >= o.yield_until || !leader.driving || leader.yield_to >= 0 ||
                      rel.dot(heading_of(leader)) < -effective_radius() || rel.norm() > horizon + contact;
    if (!over) continue;
    o.yield_to = -1;
    if (o.driving) {
      o.best_remaining = o.guidance.remaining_m;  // a fresh start: it does not claim the way back at once
      o.last_progress = time_;
    }
    if (o.waiting && !o.parked) o.station = o.body.position();  // waiting for a slot: no place to go back to
  }
  // In priority order (outranks()), a stuck robot makes the robots in its way give way: those in
  // contact ahead of it, and, transitively, those in contact ahead of a robot making way, in the
  // direction it makes way. Only robots not driving, and driving ones of lower priority, are made
  // to, taking them over from any leader of lower priority; a robot giving way leads nobody. So
  // among robots blocking each other the first in priority goes first, and the others make room
  // in front of it.
  //
  // One leader per jam: a stuck robot in the jam of a leader of higher priority (the robots in
  // contact with that leader, transitively, within `jam_radius_m`) leads nobody, and whoever was
  // making way for it goes back to its own business. Two leaders would push the same robots in
  // different directions.
  std::stable_sort(priority_order_.begin(), priority_order_.end(),
                   [&](std::size_t a, std::size_t b) { return outranks(robots_[a], robots_[b]); });
  std::vector<std::size_t> jam, chain;
  std::vector<Eigen::Vector2d> push;
  std::vector<char> jammed(robots_.size(), 0);
  std::vector<char> demoted(robots_.size(), 0);
  for (std::size_t i : priority_order_) {
    Robot& r = robots_[i];
    r.stuck = r.driving && time_ - r.last_progress >= seconds_to_millis(params_.stuck_after_s);
    const bool leads = r.stuck && r.yield_to < 0 && !jammed[i] && time_ >= r.humble_until;
    if (!leads) r.leading_since = -1;
    if (!r.stuck || r.yield_to >= 0) continue;
    if (jammed[i]) {
      demoted[i] = 1;
      continue;
    }
    if (time_ < r.humble_until) continue;
    // A leader still stuck after leading for long cannot be helped this way (those in its way are
    // wedged in a corner, say): it stands back for a while, and may be made to give way itself,
    // so that another robot of the jam leads.
    if (r.leading_since < 0) r.leading_since = time_;
    if (time_ - r.leading_since >= seconds_to_millis(params_.lead_timeout_s)) {
      r.leading_since = -1;
      r.humble_until = time_ + seconds_to_millis(params_.stand_back_s);
      continue;
    }
    const Eigen::Vector2d dir = heading_of(r);
    if (dir.isZero()) continue;
    jam.assign(1, i);
    jammed[i] = 1;
    for (std::size_t c = 0; c < jam.size(); ++c) {
      const Eigen::Vector2d from = robots_[jam[c]].body.position();
      for (std::size_t j = 0; j < robots_.size(); ++j) {
        const Eigen::Vector2d q = robots_[j].body.position();
        if (jammed[j] || (q - from).norm() >= contact || (q - r.body.position()).norm() > params_.jam_radius_m) continue;
        jammed[j] = 1;
        jam.push_back(j);
      }
    }
    const auto claim = [&](std::size_t j, const Eigen::Vector2d& from, const Eigen::Vector2d& towards) {
      Robot& o = robots_[j];
      if (j == i || o.anchored || (o.driving && !outranks(r, o) && time_ >= o.humble_until)) return;
      // Already making way for a robot of higher priority (or for this one): leave it be.
      if (o.yield_to >= 0 && !outranks(r, robots_[static_cast<std::size_t>(o.yield_to)])) return;
      const Eigen::Vector2d rel = o.body.position() - from;
      if (rel.norm() >= contact || (!towards.isZero() && rel.dot(towards) <= 0.0)) return;
      const Eigen::Vector2d way = make_way(r, o);
      if (way.isZero()) return;  // beside the path: not in the way
      o.yield_to = static_cast<int>(i);
      o.yield_until = time_ + seconds_to_millis(params_.yield_s);
      ++stats_.give_ways;
      chain.push_back(j);
      push.push_back(way);
    };
    chain.clear();
    push.clear();
    for (std::size_t j = 0; j < robots_.size(); ++j) claim(j, r.body.position(), dir);
    // Nobody ahead, yet stuck: wedged between a wall and robots beside it (a robot parked in a
    // door, next to a door post, for minutes). Those in contact that stand still make way too.
    if (chain.empty())
      for (std::size_t j = 0; j < robots_.size(); ++j)
        if (!robots_[j].driving) claim(j, r.body.position(), Eigen::Vector2d::Zero());
    for (std::size_t c = 0; c < chain.size(); ++c)
      for (std::size_t j = 0; j < robots_.size(); ++j) claim(j, robots_[chain[c]].body.position(), push[c]);
  }
  for (Robot& o : robots_)
    if (o.yield_to >= 0 && demoted[static_cast<std::size_t>(o.yield_to)]) {
      o.yield_to = -1;
      if (o.driving) {
        o.best_remaining = o.guidance.remaining_m;
        o.last_progress = time_;
      }
      if (o.waiting && !o.parked) o.station = o.body.position();
    }
  // Giving way. Out of the leader's way, a robot goes about its business but does not step back
  // into it. The leader ignores the robots giving way to it (avoid()), so it presses on while
  // they move; the final check keeps the bodies apart.
  for (Robot& o : robots_) {
    if (o.yield_to < 0) continue;
    const Robot& leader = robots_[static_cast<std::size_t>(o.yield_to)];
    const Eigen::Vector2d way = make_way(leader, o);
    if (!way.isZero()) {
      o.preferred = way * std::min(params_.yield_speed_mps, o.class_speed);
      continue;
    }
    const PathFollower::Nearest n = leader.follower.nearest_ahead(o.body.position(), horizon);
    const Eigen::Vector2d towards = normalized_or_zero(n.point - o.body.position());
    const double into = o.preferred.dot(towards);
    if (into > 0.0) o.preferred -= into * towards;
  }
}

void World::keep_right(Robot& r) {
  const Eigen::Vector2d dir = normalized_or_zero(r.preferred);
  if (r.preferred.norm() < 0.05) return;
  const double lane = 2.0 * effective_radius() + 0.2;
  double turn = 0.0;
  for (const Robot& o : robots_) {
    if (&o == &r) continue;
    const Eigen::Vector2d rel = o.body.position() - r.body.position();
    const double dist = rel.norm();
    const double ahead = rel.dot(dir);
    const double lateral = orca::det(dir, rel);  // > 0: on the left
    if (dist >= params_.keep_right_range_m || ahead <= 0.0 || lateral > lane || lateral < -effective_radius()) continue;
    const bool oncoming = o.body.velocity().dot(dir) < -0.05 || (o.driving && o.preferred.dot(dir) < -0.05);
    if (!oncoming) continue;
    turn = std::max(turn, params_.keep_right_rad * (1.0 - dist / params_.keep_right_range_m));
  }
  if (turn > 0.0) r.preferred = rotate(r.preferred, -turn);
}

Eigen::Vector2d World::avoid(std::size_t i) {
  Robot& r = robots_[i];
  const double v_max = r.body.limits().max_speed_mps;
  if (v_max <= 0.0) return Eigen::Vector2d::Zero();
  const Eigen::Vector2d p = r.body.position();
  const Eigen::Vector2d v = r.body.velocity();
  const double yaw = r.body.pose().yaw;
  const Eigen::Vector2d heading(std::cos(yaw), std::sin(yaw));
  const double r_eff = effective_radius();
  lines_.clear();
  // Hard: the unicycle's own limits first. Speeding up lags behind the holonomic trajectory by
  // (u − v)² / 2a, so a forward speed above v + √(2a·ε_accel) is not trackable.
  {
    const double reach = r.body.speed() + std::sqrt(2.0 * params_.max_accel_mps2 * params_.tracking.accel_error_m());
    orca::Line line;
    line.point = reach * heading;
    line.direction = Eigen::Vector2d(-heading.y(), heading.x());
    lines_.push_back(line);
  }
  const Eigen::Rotation2Dd to_world(yaw);
  const std::size_t m = r.trackable.size();
  for (std::size_t k = 0; k < m; ++k) {
    orca::Line line;
    line.point = to_world * r.trackable[k];
    line.direction = (to_world * r.trackable[(k + 1) % m] - line.point).normalized();
    lines_.push_back(line);
  }
  // Hard: walls that a velocity within the disc could reach within their horizon.
  wall_points_.clear();
  walls_.closest_points(p, r_eff + v_max * params_.wall_time_horizon_s, wall_points_);
  for (const Eigen::Vector2d& c : wall_points_)
    lines_.push_back(orca::obstacle_line(p, c, r_eff, params_.wall_time_horizon_s));
  const std::size_t hard = lines_.size();
  // Soft: the nearest robots, by distance then index.
  neighbours_.clear();
  const double range_sq = params_.neighbour_range_m * params_.neighbour_range_m;
  for (std::size_t j = 0; j < robots_.size(); ++j) {
    if (j == i) continue;
    const double d_sq = (robots_[j].body.position() - p).squaredNorm();
    if (d_sq < range_sq) neighbours_.emplace_back(d_sq, j);
  }
  const std::size_t k = std::min(neighbours_.size(), params_.max_neighbours);
  std::partial_sort(neighbours_.begin(), neighbours_.begin() + static_cast<std::ptrdiff_t>(k), neighbours_.end());
  for (std::size_t n = 0; n < k && !r.still; ++n) {
    const std::size_t j = neighbours_[n].second;
    const Robot& o = robots_[j];
    double share = 0.5;
    if (r.yield_to == static_cast<int>(j) || o.still) share = params_.yield_responsibility;
    // A robot making way for this one does all the avoiding: this one presses on as if it were
    // not there, and the final check keeps their bodies apart.
    if (o.yield_to == static_cast<int>(i)) continue;
    lines_.push_back(orca::agent_line(p, v, o.body.position(), o.body.velocity(), 2.0 * r_eff,
                                      params_.agent_time_horizon_s, dt_, share));
  }
  const orca::Solution s = orca::solve(lines_, hard, v_max, r.preferred);
  if (!s.feasible) ++stats_.lp_fallbacks;
  return s.velocity;
}

void World::commit(Robot& r, const Pose& pose, double v, double omega) {
  r.meter.drive(r.body.speed(), v, v * dt_);
  r.body.set_state(pose, v, omega);
  r.body.set_max_speed(r.meter.empty() ? 0.0 : r.class_speed);
  if (r.charging) {
    r.charged += params_.step_ms;
    const Millis full_after = energy_.charging_time();
    const double f = full_after > 0 ? std::min(1.0, static_cast<double>(r.charged) / static_cast<double>(full_after)) : 1.0;
    r.meter.set_energy(r.charge_from_j + (r.meter.capacity() - r.charge_from_j) * f);
    if (r.charged >= r.charge_duration) {
      r.charging = false;
      r.done = true;
    }
  }
}

void World::step() {
  update_docks();
  for (Robot& r : robots_) guide(r);
  // Robots at rest on a slot stay put (anchored): the others avoid them entirely and never make
  // them give way. Slots lie off the lanes, and the robots on neighbouring slots are barely more
  // than two effective radii apart: nudged by traffic, or made to give way, they pushed each other
  // about and drove back in turns, round and round, for minutes. Robots waiting for a slot, or
  // parked by the world on a parking place, leave the avoiding to the others too (still), but give
  // way when they are in a stuck robot's way: nudged by all the traffic past them for half an
  // hour, waiting robots used up to half a battery.
  for (Robot& r : robots_) {
    const bool at_rest = !r.driving && r.yield_to < 0 && (r.body.position() - r.station).norm() < params_.station_return_m;
    r.anchored = at_rest && slot_at(r.station, 1e-9).second >= 0;
    r.still = r.anchored || (at_rest && (r.parked || r.waiting));
  }
  for (Robot& r : robots_)
    if (r.driving && !r.stuck) follow_traffic(r);
  resolve_deadlocks();
  for (Robot& r : robots_)
    if (r.driving && r.yield_to < 0) keep_right(r);
  for (std::size_t i = 0; i < robots_.size(); ++i) robots_[i].chosen = avoid(i);

  const std::size_t n = robots_.size();
  std::vector<char> moved(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    Robot& r = robots_[i];
    const UnicycleCommand c = track(r.body.pose().yaw, r.chosen, r.preferred, r.body.limits(), params_.tracking);
    const Eigen::Vector2d applied = r.body.limit(c.v, c.omega, dt_);
    r.next_v = applied.x();
    r.next_omega = applied.y();
    r.next = integrate_arc(r.body.pose(), r.next_v, r.next_omega, dt_);
    moved[i] = r.next_v > 0.0;
  }

  // The final check. A body held back stays where it was (turning on the spot is still allowed:
  // it sweeps nothing), so every state it falls back to satisfied the invariants at the last
  // step; each pass holds back at least one more body, so this ends.
  const double radius = params_.body_radius_m;
  const double min_gap = 2.0 * radius;
  const auto hold_back = [&](std::size_t i) {
    Robot& r = robots_[i];
    r.next.position = r.body.position();
    r.next_v = 0.0;
    moved[i] = 0;
    ++stats_.emergency_stops;
  };
  double reach = 0.0;
  for (const Robot& r : robots_) reach = std::max(reach, r.next_v * dt_);
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (!moved[i]) continue;
      const Robot& r = robots_[i];
      const Pose mid = integrate_arc(r.body.pose(), r.next_v, r.next_omega, 0.5 * dt_);
      if (!walls_.disc_clear(r.next.position, radius) || !walls_.disc_clear(mid.position, radius)) {
        hold_back(i);
        changed = true;
      }
    }
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        if (!moved[i] && !moved[j]) continue;
        const Robot& a = robots_[i];
        const Robot& b = robots_[j];
        if ((a.body.position() - b.body.position()).squaredNorm() > (min_gap + 2.0 * reach) * (min_gap + 2.0 * reach))
          continue;
        if (closest_approach(a.body.position(), a.next.position, b.body.position(), b.next.position) >= min_gap)
          continue;
        // Hold back the one that moved more towards the other (the lower-priority one on a tie):
        // the other may be getting out of the way.
        const Eigen::Vector2d towards_b = normalized_or_zero(b.body.position() - a.body.position());
        const double a_fault = moved[i] ? (a.next.position - a.body.position()).dot(towards_b) : -1e9;
        const double b_fault = moved[j] ? -(b.next.position - b.body.position()).dot(towards_b) : -1e9;
        const bool hold_a = a_fault != b_fault ? a_fault > b_fault : outranks(b, a);
        hold_back(hold_a ? i : j);
        changed = true;
      }
  }

  for (std::size_t i = 0; i < n; ++i) commit(robots_[i], robots_[i].next, robots_[i].next_v, robots_[i].next_omega);
  time_ += params_.step_ms;
  ++stats_.steps;
  for (std::size_t i = 0; i < n; ++i) report(robots_[i], states_[i]);
}

void World::report(const Robot& r, RobotState& s) const {
  s.id = r.id;
  s.pose = r.body.pose();
  s.speed_mps = r.body.speed();
  s.yaw_rate_rps = r.body.yaw_rate();
  s.energy_j = r.meter.energy();
  s.load_kg = r.meter.load();
  s.charging = r.charging;
  s.command = r.kind;
  s.command_id = r.command_id;
  s.done = r.done;
  s.remaining_m = r.driving ? r.guidance.remaining_m : 0.0;
  s.stuck = r.stuck;
  s.waiting_for_slot = r.waiting;
  s.giving_way = r.yield_to >= 0;
  s.giving_way_to = r.yield_to >= 0 ? robots_[static_cast<std::size_t>(r.yield_to)].id : RobotId{};
  s.preferred_velocity = r.preferred;
  s.avoiding_velocity = r.chosen;
  s.driven_m = r.meter.distance_total();
  s.energy_used_j = r.meter.used_total();
}

}  // namespace hmr::world
