#include "hmr/world/world.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>

#include "docking.hpp"
#include "floor.hpp"
#include "geometry.hpp"
#include "guidance.hpp"
#include "hmr/world/traffic.hpp"
#include "routes.hpp"

namespace hmr::world {
namespace {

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
      dt_(millis_to_seconds(params.step_ms)),
      docks_(map_, walls_, params_.slots, params_.lanes.clearance_m, world::effective_radius(params_)) {
  if (params_.step_ms <= 0) throw std::invalid_argument("world: the step must be positive");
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
  deadlocks_.add_robot(robots_.size() - 1);
}

Robot& World::robot(RobotId id) {
  const auto it = index_.find(id);
  if (it == index_.end()) throw std::out_of_range("world: unknown robot " + id.str());
  return robots_[it->second];
}

const RobotState& World::state(RobotId id) const {
  const auto it = index_.find(id);
  if (it == index_.end()) throw std::out_of_range("world: unknown robot " + id.str());
  return states_[it->second];
}

const std::vector<Eigen::Vector2d>& World::parking_slots(LocationId dock) const { return docks_.slots_of(dock); }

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

void add_on_start_dock(World& world, RobotId id, const RobotClass& cls) {
  const auto place = world.start_positions(world.map().location(world.map().find(cls.start_dock)).position, 1);
  if (place.empty()) throw std::runtime_error("no room left near " + cls.start_dock + " for " + id.str());
  world.add_robot(id, cls, {place.front(), 0.0});
}

void add_fleet(World& world, const Fleet& fleet, std::uint64_t robots_per_class) {
  for (const RobotId& id : fleet.robots()) {
    if (robots_per_class > 0 && static_cast<std::uint64_t>(id.index) >= robots_per_class) continue;
    add_on_start_dock(world, id, fleet.robot_class(id.cls));
  }
}

Floor World::floor() { return Floor(map_, walls_, energy_, params_, time_, robots_, docks_, stats_); }

void World::hold(RobotId id, std::uint64_t command_id, bool idle) {
  Robot& r = robot(id);
  Floor f = floor();
  leave_dock(f, r);
  r.kind = CommandKind::hold;
  r.urgent = false;
  r.command_id = command_id;
  r.driving = false;
  r.done = true;
  r.station = r.body.position();
  r.parked = false;  // stays here, unless idle and here is in the way (update_docks())
  r.idle_hold = idle;
  report(r, states_[index_[id]]);
}

void World::follow(RobotId id, std::vector<Eigen::Vector2d> path, double max_speed_mps, std::uint64_t command_id,
                   bool urgent) {
  Robot& r = robot(id);
  Floor f = floor();
  leave_dock(f, r);
  r.kind = CommandKind::follow;
  r.urgent = urgent;
  r.command_id = command_id;
  const LocationId dock = path.empty() ? kNoLocation : dock_near(f, path.back());
  if (path.empty()) {
    r.driving = false;
    r.done = true;
    r.station = r.body.position();
  } else if (dock != kNoLocation && !docks_.at(dock).slots.empty()) {
    // To a dock: a slot is kept for it (for the charge that follows), or it waits for one.
    r.dock_path = std::move(path);
    r.dock_cruise = max_speed_mps;
    ask_slot(f, index_[id], dock);
  } else {
    const Eigen::Vector2d goal = path.back();
    start_path(f, r, route(f, r, goal, std::move(path)), max_speed_mps);
  }
  report(r, states_[index_[id]]);
}

void World::charge(RobotId id, const std::vector<Eigen::Vector2d>& path, std::uint64_t command_id,
                   std::optional<Millis> duration) {
  Robot& r = robot(id);
  Floor f = floor();
  const LocationId dock = dock_near(f, path.empty() ? r.body.position() : path.back());
  if (dock == kNoLocation) throw std::invalid_argument("world: the charge path of " + id.str() + " ends at no dock");
  leave_dock(f, r);
  r.kind = CommandKind::charge;
  r.urgent = false;
  r.command_id = command_id;
  r.charge_duration = duration.value_or(energy_.charging_time());
  r.charged = 0;
  r.dock_path = path;
  r.dock_cruise = r.class_speed;
  ask_slot(f, index_[id], dock);
  report(r, states_[index_[id]]);
}

void World::resume_at(Millis time) {
  if (stats_.steps > 0) throw std::logic_error("world: resume_at after the first step");
  time_ = time;
}

void World::set_load(RobotId id, double kg) {
  Robot& r = robot(id);
  r.meter.set_load(std::max(0.0, kg));
  report(r, states_[index_[id]]);
}

void World::step() {
  Floor f = floor();
  update_docks(f);
  for (Robot& r : robots_) guide(f, r);
  // Robots at rest on a slot stay put (anchored): the others avoid them entirely and never make
  // them give way. Slots lie off the lanes, and the robots on neighbouring slots are barely more
  // than two effective radii apart: nudged by traffic, or made to give way, they pushed each other
  // about and drove back in turns, round and round, for minutes. Robots waiting for a slot, or
  // parked by the world on a parking place, leave the avoiding to the others too (still), but give
  // way when they are in a stuck robot's way: nudged by all the traffic past them for half an
  // hour, waiting robots used up to half a battery.
  mark_still(f);
  // The traffic rules, in their order (traffic.hpp); the deadlock rules decide who gives way.
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    Robot& r = robots_[i];
    const int was_passing = r.passing;
    r.passing = overtaking(i, robots_, walls_, params_);
    if (r.passing >= 0 && r.passing != was_passing) ++stats_.passes;
    if (r.passing >= 0) r.preferred = passing_velocity(r, robots_[static_cast<std::size_t>(r.passing)], params_);
    if (r.driving && !r.stuck) r.preferred = follow_traffic(r, robots_, params_);
  }
  deadlocks_.resolve(robots_, time_, walls_, params_, stats_);
  for (Robot& o : robots_)
    if (o.yield_to >= 0) o.preferred = give_way(o, robots_[static_cast<std::size_t>(o.yield_to)], walls_, params_);
  for (Robot& r : robots_)
    if (r.driving && r.yield_to < 0) r.preferred = keep_right(r, robots_, params_);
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
  final_check(moved);

  for (std::size_t i = 0; i < n; ++i) commit(robots_[i], robots_[i].next, robots_[i].next_v, robots_[i].next_omega);
  time_ += params_.step_ms;
  ++stats_.steps;
  for (std::size_t i = 0; i < n; ++i) report(robots_[i], states_[i]);
}

void World::final_check(std::vector<char>& moved) {
  // A body held back stays where it was (turning on the spot is still allowed: it sweeps nothing),
  // so every state it falls back to satisfied the invariants at the last step; each pass holds
  // back at least one more body, so this ends.
  const std::size_t n = robots_.size();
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
    if (r.driving && o.driving && r.urgent != o.urgent)
      share = r.urgent ? params_.urgent_responsibility : 1.0 - params_.urgent_responsibility;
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
