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
    slots_[id] = world::parking_slots(walls_, map_.location(id).position, params_.slots);
    slot_owner_[id].assign(slots_[id].size(), -1);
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
  const auto it = slots_.find(dock);
  if (it == slots_.end()) throw std::out_of_range("world: location " + std::to_string(dock) + " is not a dock");
  return it->second;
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

void World::release_slot(Robot& r) {
  if (r.slot >= 0) slot_owner_[r.dock][static_cast<std::size_t>(r.slot)] = -1;
  r.slot = -1;
  r.dock = kNoLocation;
  r.charging = false;
}

std::vector<Eigen::Vector2d> World::drivable(std::vector<Eigen::Vector2d> path, const Eigen::Vector2d& from) const {
  // Plans start at the robot's cell centre, which may lie behind it: go straight to the first
  // waypoint in clear sight instead.
  if (!path.empty() && (path.front() - from).norm() > 1e-9) path.insert(path.begin(), from);
  const double clearance = effective_radius() + 0.05;
  while (path.size() >= 3 && walls_.segment_clear(path[0], path[2], clearance)) path.erase(path.begin() + 1);
  return right_lane(path, walls_, params_.lanes);
}

bool World::outranks(const Robot& a, const Robot& b) {
  if (a.driving != b.driving) return a.driving;
  return a.leg_start != b.leg_start ? a.leg_start < b.leg_start : a.id < b.id;
}

void World::start_path(Robot& r, std::vector<Eigen::Vector2d> path, double cruise) {
  r.leg_start = time_;
  r.follower = PathFollower(drivable(std::move(path), r.body.position()), std::min(cruise, r.class_speed), params_.follower);
  r.driving = true;
  r.done = false;
  r.best_remaining = std::numeric_limits<double>::infinity();
  r.last_progress = time_;
  r.stuck = false;
  r.yield_to = -1;
  r.replanned = false;
  r.returning = false;
}

void World::hold(RobotId id, std::uint64_t command_id) {
  Robot& r = robot(id);
  release_slot(r);
  r.kind = CommandKind::hold;
  r.command_id = command_id;
  r.driving = false;
  r.done = true;
  r.station = r.body.position();
  report(r, states_[index_[id]]);
}

void World::follow(RobotId id, std::vector<Eigen::Vector2d> path, double max_speed_mps, std::uint64_t command_id) {
  Robot& r = robot(id);
  release_slot(r);
  r.kind = CommandKind::follow;
  r.command_id = command_id;
  if (path.empty()) {
    r.driving = false;
    r.done = true;
    r.station = r.body.position();
  } else {
    start_path(r, std::move(path), max_speed_mps);
  }
  report(r, states_[index_[id]]);
}

void World::charge(RobotId id, const std::vector<Eigen::Vector2d>& path, std::uint64_t command_id,
                   std::optional<Millis> duration) {
  Robot& r = robot(id);
  const Eigen::Vector2d end = path.empty() ? r.body.position() : path.back();
  LocationId dock = kNoLocation;
  double best = map_.grid().resolution();
  for (LocationId d : map_.distances().docks()) {
    const double dist = (map_.location(d).position - end).norm();
    if (dist <= best) {
      best = dist;
      dock = d;
    }
  }
  if (dock == kNoLocation) throw std::invalid_argument("world: the charge path of " + id.str() + " ends at no dock");
  release_slot(r);
  std::vector<int>& owners = slot_owner_[dock];
  const auto free_slot = std::find(owners.begin(), owners.end(), -1);
  Eigen::Vector2d goal = map_.location(dock).position;
  if (free_slot != owners.end()) {
    r.slot = static_cast<int>(free_slot - owners.begin());
    *free_slot = static_cast<int>(index_[id]);
    goal = slots_[dock][static_cast<std::size_t>(r.slot)];
  }
  r.dock = dock;
  r.kind = CommandKind::charge;
  r.command_id = command_id;
  r.charge_duration = duration.value_or(energy_.charging_time());
  r.charged = 0;
  // The slot is the goal; the planner's path to the dock point would end among parked robots.
  std::optional<std::vector<Eigen::Vector2d>> plan = map_.plan(r.body.position(), goal);
  if (!plan) {
    plan = path.empty() ? std::vector<Eigen::Vector2d>{} : path;
    plan->push_back(goal);
  }
  start_path(r, std::move(*plan), r.class_speed);
  report(r, states_[index_[id]]);
}

void World::set_load(RobotId id, double kg) {
  Robot& r = robot(id);
  r.meter.set_load(std::max(0.0, kg));
  report(r, states_[index_[id]]);
}

std::optional<std::vector<Eigen::Vector2d>> World::plan_around_jam(const Robot& r) const {
  OccupancyGrid grid = map_.grid();
  const Eigen::Vector2d p = r.body.position();
  const GridCell own = grid.cell_of(p), goal = grid.cell_of(r.follower.goal());
  for (const Robot& o : robots_) {
    if (&o == &r || (o.body.speed() > params_.follower.arrival_speed_mps && !o.stuck)) continue;
    if ((o.body.position() - p).norm() > params_.detour_range_m) continue;
    const GridCell c = grid.cell_of(o.body.position());
    if (grid.contains(c) && !(c == own) && !(c == goal)) grid.set_free(c, false);
  }
  const std::optional<GridPath> cells = jump_point_search(grid, own, goal);
  if (!cells || cells->cost_cells * grid.resolution() > r.guidance.remaining_m + params_.detour_extra_m) return std::nullopt;
  std::vector<Eigen::Vector2d> path{p};
  for (GridCell c : cells->waypoints) path.push_back(grid.center_of(c));
  path.push_back(r.follower.goal());
  return path;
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
      std::optional<std::vector<Eigen::Vector2d>> back = map_.plan(r.body.position(), r.station);
      if (!back) back = std::vector<Eigen::Vector2d>{r.body.position(), r.station};
      const bool done = r.done;
      const Millis leg_start = r.leg_start;
      start_path(r, std::move(*back), params_.station_speed_mps);
      r.done = done;
      r.leg_start = leg_start;
      r.returning = true;
    } else {
      r.preferred = station_velocity(r);
      return;
    }
  }
  const Eigen::Vector2d p = r.body.position();
  const double speed = r.body.speed();
  PathFollower::Guidance g = r.follower.guide(p, speed);
  const bool lost = g.off_path_m > params_.replan_off_path_m ||
                    (!g.at_goal && !walls_.segment_clear(p, g.target, params_.body_radius_m));
  if (lost && (!r.replanned || time_ - r.last_replan >= seconds_to_millis(params_.replan_interval_s))) {
    r.last_replan = time_;
    r.replanned = true;
    if (auto path = map_.plan(p, r.follower.goal())) {
      r.follower = PathFollower(drivable(std::move(*path), p), r.follower.cruise(), params_.follower);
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
    if (std::optional<std::vector<Eigen::Vector2d>> detour = plan_around_jam(r)) {
      r.follower = PathFollower(drivable(std::move(*detour), p), r.follower.cruise(), params_.follower);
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
  // (A robot going to charge has a slot of its own: it goes all the way.)
  if (!arrived && (r.kind != CommandKind::charge || r.slot < 0) && speed <= slow &&
      to_goal <= params_.crowded_goal_radius_m && time_ - r.last_progress >= seconds_to_millis(params_.crowded_wait_s)) {
    // Someone else stays on the goal: this is as near as the place allows.
    const double taken = 2.0 * effective_radius();
    for (const Robot& o : robots_)
      if (&o != &r && !o.driving && (o.body.position() - r.follower.goal()).norm() < taken) {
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
    r.station = r.kind == CommandKind::charge && r.slot >= 0 ? r.follower.goal() : p;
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
    if (!r.stuck || r.yield_to >= 0) continue;
    if (jammed[i]) {
      demoted[i] = 1;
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
      if (j == i || (o.driving && !outranks(r, o))) return;
      // Already making way for a robot of higher priority (or for this one): leave it be.
      if (o.yield_to >= 0 && !outranks(r, robots_[static_cast<std::size_t>(o.yield_to)])) return;
      const Eigen::Vector2d rel = o.body.position() - from;
      if (rel.norm() >= contact || rel.dot(towards) <= 0.0) return;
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
  for (std::size_t n = 0; n < k; ++n) {
    const std::size_t j = neighbours_[n].second;
    const Robot& o = robots_[j];
    double share = 0.5;
    if (r.yield_to == static_cast<int>(j)) share = params_.yield_responsibility;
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
  for (Robot& r : robots_) guide(r);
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
  s.giving_way = r.yield_to >= 0;
  s.giving_way_to = r.yield_to >= 0 ? robots_[static_cast<std::size_t>(r.yield_to)].id : RobotId{};
  s.preferred_velocity = r.preferred;
  s.avoiding_velocity = r.chosen;
  s.driven_m = r.meter.distance_total();
  s.energy_used_j = r.meter.used_total();
}

}  // namespace hmr::world
