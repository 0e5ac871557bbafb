#include "guidance.hpp"

#include <algorithm>
#include <limits>
#include <optional>
#include <utility>

#include "docking.hpp"
#include "routes.hpp"

namespace hmr::world {
namespace {

Eigen::Vector2d station_velocity(const Floor& f, const Robot& r) {
  const Eigen::Vector2d to = r.station - r.body.position();
  const double d = to.norm();
  if (d <= f.params.station_deadband_m) return Eigen::Vector2d::Zero();
  return to * (std::min(f.params.station_speed_mps, f.params.station_gain_per_s * d) / d);
}

// A robot not driving stays at its station (true). Pushed well off it (by traffic, or after
// giving way), it drives back like on any path, so that the deadlock rules apply on the way; its
// command is not affected.
bool stays_at_station(Floor& f, Robot& r) {
  if (r.yield_to < 0 && (r.station - r.body.position()).norm() > f.params.station_return_m) {
    const bool done = r.done, parked = r.parked;
    const Millis leg_start = r.leg_start;
    start_path(f, r, route(f, r, r.station, {}), f.params.station_speed_mps);
    r.done = done;
    r.parked = parked;
    r.leg_start = leg_start;
    r.returning = true;
    return false;
  }
  r.preferred = station_velocity(f, r);
  return true;
}

// Slots were taken or left: a way now running through one, or past it the wrong way, is planned
// again.
void check_way_past_slots(Floor& f, Robot& r, const Eigen::Vector2d& p, double speed) {
  if (r.route_version == f.docks().slots_version()) return;
  r.route_version = f.docks().slots_version();
  const std::vector<Eigen::Vector2d> ahead = r.follower.ahead();
  if (!passes_slots_well(f, ahead, slots_in_the_way(f, r, r.follower.goal()))) {
    r.follower = PathFollower(route(f, r, r.follower.goal(), {}), r.follower.cruise(), f.params.follower);
    r.best_remaining = r.follower.guide(p, speed).remaining_m;  // a new baseline, the same stuck clock
    ++f.stats().replans;
  }
}

// Pushed off its path, or without a clear view of its pursuit point: a new plan to its goal (at
// most once per `replan_interval_s`).
void replan_if_lost(Floor& f, Robot& r, const Eigen::Vector2d& p, double speed, PathFollower::Guidance& g) {
  // Overtaking, a robot drives a lane's width off its path on purpose.
  const bool lost = (g.off_path_m > f.params.replan_off_path_m + (r.passing >= 0 ? f.params.pass_offset_m : 0.0)) ||
                    (!g.at_goal && !f.walls.segment_clear(p, g.target, f.params.body_radius_m));
  if (lost && (!r.replanned || f.time - r.last_replan >= seconds_to_millis(f.params.replan_interval_s))) {
    r.last_replan = f.time;
    r.replanned = true;
    if (auto path = f.map.plan(p, r.follower.goal())) {
      r.follower = PathFollower(route(f, r, r.follower.goal(), std::move(*path)), r.follower.cruise(), f.params.follower);
      g = r.follower.guide(p, speed);
      r.best_remaining = g.remaining_m;  // the new path's length is the new baseline
      ++f.stats().replans;
    }
  }
}

// Stuck for long: look for a way round the jam, with the cells of the stopped robots nearby
// closed. The hospital's corridors form rings, so there often is one.
void detour_if_stuck(Floor& f, Robot& r, const Eigen::Vector2d& p, double speed, PathFollower::Guidance& g) {
  if (r.stuck && f.time - r.last_progress >= seconds_to_millis(f.params.detour_after_s) &&
      f.time - r.last_detour >= seconds_to_millis(f.params.detour_interval_s)) {
    r.last_detour = f.time;
    const std::vector<Eigen::Vector2d> slots = slots_in_the_way(f, r, r.follower.goal());
    std::optional<std::vector<Eigen::Vector2d>> detour = plan_around_jam(f, r);
    if (detour) detour = drivable(f, std::move(*detour), p, slots);
    if (detour && passes_slots_well(f, *detour, slots)) {
      r.follower = PathFollower(std::move(*detour), r.follower.cruise(), f.params.follower);
      g = r.follower.guide(p, speed);
      r.best_remaining = g.remaining_m;
      r.last_progress = f.time;
      ++f.stats().detours;
    }
  }
}

// At the goal and slow; or, near it without progress, where someone else stays on the goal or
// hems this robot in for long: as near as the place allows (a crowded arrival). A robot going to
// its slot has it to itself: it goes all the way.
bool has_arrived(Floor& f, const Robot& r, const PathFollower::Guidance& g, const Eigen::Vector2d& p, double speed,
                 bool to_slot) {
  const double slow = f.params.follower.arrival_speed_mps;
  bool arrived = g.at_goal && speed <= slow;
  const double to_goal = (r.follower.goal() - p).norm();
  if (!arrived && !to_slot && speed <= slow &&
      to_goal <= f.params.crowded_goal_radius_m && f.time - r.last_progress >= seconds_to_millis(f.params.crowded_wait_s)) {
    const double taken = 2.0 * f.effective_radius();
    const double hemmed = taken + f.params.blocking_gap_m;
    const bool long_stuck = f.time - r.last_progress >= seconds_to_millis(f.params.crowded_hemmed_s);
    for (const Robot& o : f.robots())
      if (&o != &r && ((!o.driving && (o.body.position() - r.follower.goal()).norm() < taken) ||
                       (long_stuck && (o.body.position() - p).norm() < hemmed))) {
        arrived = true;
        ++f.stats().crowded_arrivals;
        break;
      }
  }
  return arrived;
}

// Stops driving where it arrived: back at its station, or at its command's goal, which is done
// then (a charge command starts charging instead).
void arrive(Floor& f, Robot& r, const PathFollower::Guidance& g, const Eigen::Vector2d& p, bool to_slot) {
  if (r.returning) {
    r.driving = false;
    r.returning = false;
    r.stuck = false;
    if (!g.at_goal) r.station = p;  // someone else stays on it: this is the station now
    r.preferred = station_velocity(f, r);
    return;
  }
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
  r.preferred = station_velocity(f, r);
}

}  // namespace

void start_path(Floor& f, Robot& r, std::vector<Eigen::Vector2d> path, double cruise) {
  r.leg_start = f.time;
  r.parked = false;
  r.route_version = f.docks().slots_version();
  r.follower = PathFollower(std::move(path), std::min(cruise, r.class_speed), f.params.follower);
  r.driving = true;
  r.done = false;
  r.best_remaining = std::numeric_limits<double>::infinity();
  r.last_progress = f.time;
  r.stuck = false;
  r.yield_to = -1;
  r.replanned = false;
  r.returning = false;
}

void move_station(Floor& f, Robot& r, const Eigen::Vector2d& target) {
  const bool done = r.done;
  const Millis leg_start = r.leg_start;
  start_path(f, r, route(f, r, target, {}), r.class_speed);
  r.done = done;
  r.leg_start = leg_start;
  r.returning = true;
  r.station = target;
}

void guide(Floor& f, Robot& r) {
  if (!r.driving && stays_at_station(f, r)) return;
  const Eigen::Vector2d p = r.body.position();
  const double speed = r.body.speed();
  check_way_past_slots(f, r, p, speed);
  PathFollower::Guidance g = r.follower.guide(p, speed);
  replan_if_lost(f, r, p, speed, g);
  detour_if_stuck(f, r, p, speed, g);
  r.guidance = g;
  if (g.remaining_m < r.best_remaining - f.params.stuck_progress_m || r.best_remaining == std::numeric_limits<double>::infinity()) {
    r.best_remaining = g.remaining_m;
    r.last_progress = f.time;
  }
  const bool to_slot =
      r.slot >= 0 && (r.follower.goal() - f.docks().at(r.dock).slots[static_cast<std::size_t>(r.slot)]).norm() < 1e-9;
  if (has_arrived(f, r, g, p, speed, to_slot)) {
    arrive(f, r, g, p, to_slot);
    return;
  }
  r.preferred = g.velocity;  // zero at the goal: brake there
}

}  // namespace hmr::world
