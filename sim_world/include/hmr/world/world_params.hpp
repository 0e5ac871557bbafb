// What a World is configured with (WorldParams: the bodies, collision avoidance, traffic rules,
// deadlocks, lanes, docks and parking) and what it counts (WorldStats). docs/world.md has the
// figures' reasons.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hmr/time.hpp"
#include "hmr/world/docks.hpp"
#include "hmr/world/lanes.hpp"
#include "hmr/world/nonholonomic.hpp"
#include "hmr/world/path_follower.hpp"

namespace hmr::world {

struct WorldParams {
  Millis step_ms = 50;
  double body_radius_m = 0.3;
  double max_accel_mps2 = 1.0;
  double max_decel_mps2 = 2.0;
  double max_yaw_rate_rps = 2.0;
  TrackingParams tracking;  // ε: effective radius = body radius + tracking.error_bound_m
  FollowerParams follower;
  SlotParams slots;

  // ORCA.
  double agent_time_horizon_s = 1.0;
  double wall_time_horizon_s = 0.8;
  double neighbour_range_m = 4.0;
  std::size_t max_neighbours = 10;

  // Keep right: facing an oncoming robot, the preferred velocity turns right by up to this.
  double keep_right_rad = 0.35;
  double keep_right_range_m = 3.0;

  // Following in a lane: behind a robot going the same way (ahead within `follow_range_m`, less
  // than two effective radii aside), the preferred speed is its speed, adjusted at
  // `follow_gain_per_s` towards a gap of `follow_gap_m` between the enlarged bodies.
  double follow_range_m = 3.0;
  double follow_gap_m = 0.3;
  double follow_gain_per_s = 1.0;
  double follow_min_speed_mps = 0.2;  // only behind a robot moving at least this fast

  // Overtaking (traffic.hpp, `overtaking`): behind a robot at least `pass_min_gain_mps` slower, a
  // robot passes it `pass_offset_m` to its left when the floor there is clear of walls (by
  // `pass_wall_clearance_m`) and of robots over the whole pass and the way an oncoming robot at
  // the fleet's top speed covers meanwhile, plus `pass_margin_m`; it merges back once
  // `pass_merge_gap_m` ahead. Not within `pass_min_left_m` of its goal. 0 offset: no overtaking.
  double pass_offset_m = 0.9;
  double pass_min_gain_mps = 0.3;
  double pass_wall_clearance_m = 0.5;
  double pass_margin_m = 2.0;
  double pass_merge_gap_m = 0.4;
  double pass_min_left_m = 3.0;
  double pass_lateral_gain_per_s = 1.5;

  // Deadlock. A driving robot whose path length left has not shrunk by `stuck_progress_m` for
  // `stuck_after_s` is stuck. In each jam (robots closer than two effective radii plus
  // `blocking_gap_m`, transitively, within `jam_radius_m`) the stuck robot first in priority
  // leads: the robots in its way (ahead of it, on its path within `yield_horizon_m`, and those
  // they press on) give way for up to `yield_s` at `yield_speed_mps`, taking
  // `yield_responsibility` of the avoidance, while the leader presses on through them.
  double stuck_after_s = 3.0;
  double stuck_progress_m = 0.2;
  double blocking_gap_m = 0.5;
  double jam_radius_m = 8.0;
  double yield_horizon_m = 4.0;
  double yield_s = 4.0;
  double yield_speed_mps = 0.5;
  double yield_responsibility = 1.0;
  // An urgent robot (World::follow's `urgent`: its agent's hard deadline is at risk) has the
  // right of way over robots that are not: it leads their jams, and takes only this share of
  // the avoidance between them (they take the rest), as an ambulance does in traffic.
  double urgent_responsibility = 0.1;
  // A leader still stuck after leading for `lead_timeout_s` stands back for `stand_back_s`: it
  // leads nobody, and any leader may make it give way.
  double lead_timeout_s = 20.0;
  double stand_back_s = 10.0;

  // Paths are driven in their right lane (lanes.hpp); an offset of 0 drives them as given.
  LaneParams lanes;

  // A robot stuck for `detour_after_s` plans round the jam (the cells of the stopped robots
  // within `detour_range_m` closed), at most every `detour_interval_s`, and takes the detour if it
  // is at most `detour_extra_m` longer than the way left.
  double detour_after_s = 6.0;
  double detour_interval_s = 10.0;
  double detour_range_m = 8.0;
  double detour_extra_m = 30.0;

  // A robot pushed this far off its path, or without a clear view of its pursuit point, plans a
  // new path to its goal on the map (at most once per `replan_interval_s`).
  double replan_off_path_m = 1.0;
  double replan_interval_s = 1.0;

  // A robot nearly stopped for `crowded_wait_s` without progress within this of its goal, while
  // another robot stays on the goal (not driving, within two effective radii of it), has arrived:
  // it is as close as the place allows.
  double crowded_goal_radius_m = 2.0;
  double crowded_wait_s = 1.0;
  // Several robots sent to one point of a small room all drive, so none stays on it and each
  // presses on the others: one within the radius, hemmed in by another robot (closer than two
  // effective radii plus `blocking_gap_m`) without progress for this long, has arrived too.
  double crowded_hemmed_s = 5.0;

  // A way past taken slots with them on its left may be a long way round: it is taken only while
  // its extra distance costs at most this share of what the battery keeps after the plain way.
  double round_way_energy_share = 0.25;

  // Staying put (hold, charging, or a finished path): drawn back to the station at this gain,
  // at most `station_speed_mps`, so a robot nudged aside by traffic returns.
  double station_gain_per_s = 1.0;
  double station_speed_mps = 0.3;
  double station_deadband_m = 0.05;
  double station_return_m = 0.3;  // further off, it drives back on a path

  // Docks (docks.hpp). A robot sent to a dock whose slots are all taken waits for one where it is
  // (first come first served), or, standing on a way between named points, at the nearest
  // parking place within `pull_over_range_m`. A robot standing idle for `dock_idle_s` on a dock
  // point moves to a slot, and on a slot while others wait for one to a parking place within
  // `parking_range_m`. Parking places: off the lanes and off the ways between named points,
  // `parking_spacing_m` from robots, slots and named points, the nearest along the floor.
  double dock_idle_s = 10.0;
  double parking_spacing_m = 1.7;
  double parking_range_m = 25.0;
  double pull_over_range_m = 12.0;
  // ... and no further than there and back costs this share of what its battery holds: a robot
  // low on energy waits where it stands rather than run flat on the way back.
  double park_energy_share = 0.5;
};

// The radius ORCA keeps bodies apart by: the body's, plus the bound on how far the unicycle strays
// from the holonomic velocity ORCA chose.
inline double effective_radius(const WorldParams& params) {
  return params.body_radius_m + params.tracking.error_bound_m;
}

struct WorldStats {
  std::uint64_t steps = 0;
  std::uint64_t emergency_stops = 0;  // bodies held back by the final check (stopped at once)
  std::uint64_t lp_fallbacks = 0;     // ORCA programs that were infeasible (3-D fallback)
  std::uint64_t replans = 0;
  std::uint64_t detours = 0;          // plans round a jam
  std::uint64_t passes = 0;           // overtakings begun
  std::uint64_t give_ways = 0;        // times a robot was told to give way
  std::uint64_t crowded_arrivals = 0;
  std::uint64_t slot_waits = 0;       // commands that had to wait for a parking slot
  std::uint64_t parked_off = 0;       // idle robots moved off a dock point or a wanted slot
};

}  // namespace hmr::world
