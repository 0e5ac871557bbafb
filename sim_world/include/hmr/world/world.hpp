// The simulated world: one hospital floor and the bodies of every robot on it, stepped together at
// a fixed step. Pure and deterministic (no clock, threads or I/O): the same robots, commands and
// steps give the same states, bit for bit.
//
// Each step, for every robot: its command gives a preferred velocity (following its path in the
// right lane, or staying at its station); traffic rules adjust it (no overtaking, keep right,
// give way in jams); ORCA turns it into a collision-free holonomic velocity from every robot's
// shared position and velocity and the walls near it; the unicycle tracks that velocity within
// its limits and moves along the exact arc. A final check keeps the guarantees whatever the
// controllers did: a body that would come closer than two radii to another, or touch a wall,
// stays where it was this step (held back; counted in stats()). docs/world.md has the details.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "hmr/energy.hpp"
#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/time.hpp"
#include "hmr/world/body.hpp"
#include "hmr/world/docks.hpp"
#include "hmr/world/energy_meter.hpp"
#include "hmr/world/lanes.hpp"
#include "hmr/world/nonholonomic.hpp"
#include "hmr/world/orca.hpp"
#include "hmr/world/path_follower.hpp"
#include "hmr/world/walls.hpp"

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

  // No overtaking in a lane: behind a robot going the same way (ahead within `follow_range_m`,
  // less than two effective radii aside), the preferred speed is its speed, adjusted at
  // `follow_gain_per_s` towards a gap of `follow_gap_m` between the enlarged bodies. Overtaking
  // in 2 m corridors would put robots into the oncoming lane.
  double follow_range_m = 3.0;
  double follow_gap_m = 0.3;
  double follow_gain_per_s = 1.0;
  double follow_min_speed_mps = 0.2;  // only behind a robot moving at least this fast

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
};

enum class CommandKind { hold, follow, charge };

// What the world reports of one robot after a step.
struct RobotState {
  RobotId id;
  Pose pose;
  double speed_mps = 0.0;
  double yaw_rate_rps = 0.0;
  double energy_j = 0.0;
  double load_kg = 0.0;
  bool charging = false;
  CommandKind command = CommandKind::hold;
  std::uint64_t command_id = 0;
  bool done = true;  // the path is driven (within the tolerance, or beside a crowded goal), and
                     // for a charge command the charge is over; a hold is done at once
  double remaining_m = 0.0;   // path length left, while driving
  bool stuck = false;         // no progress for stuck_after_s
  bool waiting_for_slot = false;  // sent to a dock whose slots are all taken: it waits for one
  bool giving_way = false;    // yielding to a stuck robot...
  RobotId giving_way_to;      // ...this one
  Eigen::Vector2d preferred_velocity = Eigen::Vector2d::Zero();  // what it wanted this step
  Eigen::Vector2d avoiding_velocity = Eigen::Vector2d::Zero();   // what ORCA chose instead
  double driven_m = 0.0;      // odometer
  double energy_used_j = 0.0; // everything the meter charged to the battery
};

struct WorldStats {
  std::uint64_t steps = 0;
  std::uint64_t emergency_stops = 0;  // bodies held back by the final check (stopped at once)
  std::uint64_t lp_fallbacks = 0;     // ORCA programs that were infeasible (3-D fallback)
  std::uint64_t replans = 0;
  std::uint64_t detours = 0;          // plans round a jam
  std::uint64_t give_ways = 0;        // times a robot was told to give way
  std::uint64_t crowded_arrivals = 0;
  std::uint64_t slot_waits = 0;       // commands that had to wait for a parking slot
  std::uint64_t parked_off = 0;       // idle robots moved off a dock point or a wanted slot
};

class World {
 public:
  World(Map map, const EnergyParams& energy, WorldParams params = {});

  // Adds a robot standing still at `start` with `energy_j` (default: a full battery), holding.
  // Throws std::invalid_argument for a known id, or a body that would touch a wall or come
  // closer than two radii to another robot.
  void add_robot(RobotId id, const RobotClass& cls, const Pose& start, std::optional<double> energy_j = std::nullopt);

  // Commands replace the robot's current one. Throw std::out_of_range for an unknown robot.
  // Stay where it is. A robot with nothing to do (`idle`) may be moved off to a parking place
  // when it stands in the way (update_docks()); one waiting to serve stays.
  void hold(RobotId id, std::uint64_t command_id, bool idle = false);
  // Drive `path` (world metres, from near the robot to the goal) at up to `max_speed_mps` (capped
  // at the class speed), then stay at the goal. An empty path is done at once. A path ending at a
  // dock (within one cell of its point) takes a parking slot there as charge() does, or waits for
  // one; it ends on the dock point while nobody else is at the dock, else on the slot.
  void follow(RobotId id, std::vector<Eigen::Vector2d> path, double max_speed_mps, std::uint64_t command_id);
  // Drive to the dock that `path` ends at (the nearest dock to its last point, or to the robot
  // when it is empty) and charge there for `duration` (default: the charging time). The world
  // parks the robot on the dock's first free slot (its own, if it holds one there already), on
  // its own plan: along the lane beside the slots, then sideways in. With every slot taken the
  // robot waits where it is until one is free, first come first served (RobotState::
  // waiting_for_slot); a dock without slots is charged at as near its point as the others let
  // it. The battery fills linearly from where it is to full over the charging time (the fleet
  // model's fixed charging time, whatever the level), from arrival on the slot. Throws
  // std::invalid_argument if no dock is within one cell of that point.
  void charge(RobotId id, const std::vector<Eigen::Vector2d>& path, std::uint64_t command_id,
              std::optional<Millis> duration = std::nullopt);
  // The load on board (the agent reports pickups and drop-offs): it adds to the metered mass.
  void set_load(RobotId id, double kg);

  // Advances every robot by one step.
  void step();

  Millis time() const { return time_; }  // steps × step, from 0
  double step_seconds() const { return dt_; }
  const RobotState& state(RobotId id) const;
  const std::vector<RobotState>& states() const { return states_; }  // in the order added
  std::size_t size() const { return robots_.size(); }
  const WorldStats& stats() const { return stats_; }
  const Map& map() const { return map_; }
  const Walls& walls() const { return walls_; }
  const WorldParams& params() const { return params_; }
  double effective_radius() const { return params_.body_radius_m + params_.tracking.error_bound_m; }

  // The parking slots of a dock, nearest first (docks.hpp): where charging robots stop.
  const std::vector<Eigen::Vector2d>& parking_slots(LocationId dock) const;
  // Up to `count` places to add robots near `point` (a dock a fleet starts at, say): clear of the
  // walls and of the robots already added, spaced like slots; places off the lanes first, then
  // the others, each nearest first along the floor.
  std::vector<Eigen::Vector2d> start_positions(const Eigen::Vector2d& point, std::size_t count) const;

 private:
  // A dock's charging area: its slots, who holds them, who waits for one.
  struct Dock {
    Eigen::Vector2d point = Eigen::Vector2d::Zero();
    std::vector<Eigen::Vector2d> slots;               // nearest first
    std::vector<std::vector<Eigen::Vector2d>> sides;  // per slot: where it is entered and left
    std::vector<std::vector<Eigen::Vector2d>> lanes;  // the sides across the line of slots
    std::vector<int> owner;                           // robot index per slot, -1 when free
    std::vector<std::size_t> queue;                   // robots waiting for a slot, in order of asking
  };

  struct Robot {
    RobotId id;
    double class_speed = 0.0;
    Body body;
    EnergyMeter meter;
    std::vector<Eigen::Vector2d> trackable;  // trackable_polygon() for the class, robot frame
    CommandKind kind = CommandKind::hold;
    std::uint64_t command_id = 0;
    bool done = true;
    bool driving = false;  // on a path: a follow command, a charge command on its way to the slot,
                           // or back to its station
    bool returning = false;  // driving back to its station
    PathFollower follower;
    PathFollower::Guidance guidance;
    Eigen::Vector2d station = Eigen::Vector2d::Zero();  // where it stays when not driving
    // Charging, and going to a dock (a charge, or a follow ending at a dock point).
    LocationId dock = kNoLocation;  // the dock of its command, kNoLocation when none
    int slot = -1;                  // its slot there, -1 while it has none (waiting, or no slots)
    bool waiting = false;           // in the dock's queue
    Millis pull_over_at = 0;        // and looks for a parking place off the ways from then on
    std::vector<Eigen::Vector2d> dock_path;  // the command's path to the dock
    double dock_cruise = 0.0;                // and its speed
    Millis idle_since = -1;         // done and at rest since (-1: busy)
    bool charging = false;
    Millis charge_duration = 0;
    Millis charged = 0;
    double charge_from_j = 0.0;
    // Deadlock.
    double best_remaining = 0.0;
    Millis last_progress = 0;
    bool stuck = false;
    int yield_to = -1;  // index of the robot it gives way to
    Millis yield_until = 0;
    Millis last_replan = 0;
    Millis leg_start = 0;  // when its path was given: the priority in jams
    Millis last_detour = -1000000;
    bool replanned = false;
    Millis leading_since = -1;  // leading its jam, stuck, since
    Millis humble_until = 0;    // standing back from leading until then
    bool parked = false;    // sent to a parking place (update_docks()), until its next path
    bool idle_hold = false; // holding with nothing to do: may be moved off the ways
    bool anchored = false;  // at rest on a slot: an obstacle to the others (step())
    bool still = false;     // leaves the avoiding to the others: anchored, parked or waiting
    std::uint64_t route_version = 0;  // slots_version_ when its way was last checked
    // This step.
    Eigen::Vector2d preferred = Eigen::Vector2d::Zero();
    Eigen::Vector2d chosen = Eigen::Vector2d::Zero();
    Pose next;
    double next_v = 0.0;
    double next_omega = 0.0;

    Robot(RobotId id_, double speed, const Body& b, const EnergyMeter& m) : id(id_), class_speed(speed), body(b), meter(m) {}
  };

  Robot& robot(RobotId id);
  std::size_t index_of(const Robot& r) const { return static_cast<std::size_t>(&r - robots_.data()); }
  // The path the robot drives for a given one: joined to where it is, shortcut at the start,
  // moved into its right lane.
  std::vector<Eigen::Vector2d> drivable(std::vector<Eigen::Vector2d> path, const Eigen::Vector2d& from,
                                        const std::vector<Eigen::Vector2d>& slots) const;
  // The slots a way of robot r to `goal` must keep off: taken ones, not its own nor its goal.
  std::vector<Eigen::Vector2d> slots_in_the_way(const Robot& r, const Eigen::Vector2d& goal) const;
  // Starts driving `path`, drivable as it is (route()).
  void start_path(Robot& r, std::vector<Eigen::Vector2d> path, double cruise);
  std::optional<std::vector<Eigen::Vector2d>> plan_around_jam(const Robot& r) const;
  GridCell start_cell(OccupancyGrid& grid, const Eigen::Vector2d& from, const std::vector<Eigen::Vector2d>& slots) const;
  // Priority in jams: driving robots before the others, then first come first served (the
  // earliest path given), then RobotId. Old paths outrank new ones, so nobody waits forever.
  static bool outranks(const Robot& a, const Robot& b);
  // Docks: the dock within one cell of p; which slot p is on; whether a slot is free for robot i.
  LocationId dock_near(const Eigen::Vector2d& p) const;
  std::pair<LocationId, int> slot_at(const Eigen::Vector2d& p, double tolerance) const;
  bool slot_free(const Dock& d, std::size_t slot, std::size_t except) const;
  // Reserved, or a robot at rest on it: a way must keep off it.
  bool slot_taken(const Dock& d, std::size_t slot) const;
  // Gives up its dock (the slot stays taken until its body has left it).
  void leave_dock(Robot& r);
  // The robot asks for a slot at `dock`: keeps its own there, takes a free one, or waits.
  void ask_slot(std::size_t i, LocationId dock);
  // The robot holds a slot: drives to it (or, on a follow, to the dock point while that is free).
  void go_to_dock(Robot& r);
  // Moves a robot to `target` without changing its command (like a return to its station).
  void move_station(Robot& r, const Eigen::Vector2d& target);
  // The nearest free parking place to `near` for robot r (see WorldParams).
  // Packed: more places, as close as rooms allow (parking_place_at()), when the others are full.
  std::optional<Eigen::Vector2d> parking_place(const Eigen::Vector2d& near, const Robot& r, double range,
                                               bool packed = false) const;
  bool parking_place_at(const Eigen::Vector2d& q, const Robot& r, bool packed = false) const;
  // On a way between named points, or by a named point: where an idle robot must not stay.
  bool in_the_way(const Eigen::Vector2d& p) const;
  bool off_the_ways(const Eigen::Vector2d& q) const;  // no path between named points runs near q
  void update_docks();
  // A path to `goal` that keeps off the slot lines: out of a slot sideways onto the lane on the
  // right of the way out, into one from the lane on the right of the way in; `given` (or a plan)
  // otherwise, made drivable.
  std::vector<Eigen::Vector2d> route(const Robot& r, const Eigen::Vector2d& goal,
                                     std::vector<Eigen::Vector2d> given) const;
  bool clear_of_slots(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const std::vector<Eigen::Vector2d>& slots) const;
  // Ways past taken slots keep two effective radii from them and have them on the left (the
  // robots on the two sides of a line of slots go opposite ways, like the lanes of a corridor).
  bool passes_slots_well(const std::vector<Eigen::Vector2d>& path, const std::vector<Eigen::Vector2d>& slots) const;
  std::vector<Eigen::Vector2d> plan_beside_slots(const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                                                 const std::vector<Eigen::Vector2d>& slots) const;
  Eigen::Vector2d station_velocity(const Robot& r) const;
  void guide(Robot& r);
  void resolve_deadlocks();
  void keep_right(Robot& r);
  void follow_traffic(Robot& r);
  Eigen::Vector2d avoid(std::size_t i);
  void commit(Robot& r, const Pose& pose, double v, double omega);
  void report(const Robot& r, RobotState& s) const;

  Map map_;
  Walls walls_;
  EnergyModel energy_;
  WorldParams params_;
  double dt_;
  Millis time_ = 0;
  std::vector<Robot> robots_;
  std::vector<RobotState> states_;
  std::map<RobotId, std::size_t> index_;
  std::vector<std::size_t> priority_order_;  // robot indices by outranks(), re-sorted every step
  std::map<double, std::vector<Eigen::Vector2d>> trackable_;  // polygon by max speed
  std::map<LocationId, Dock> docks_;
  std::vector<char> slots_taken_;    // per slot of every dock, in order: taken (update_docks())
  mutable std::vector<char> ways_;   // off_the_ways(): 25 cm cells near the ways, built on first use
  std::uint64_t slots_version_ = 0;  // changes with slots_taken_: driving robots check their way
  WorldStats stats_;
  // Scratch of step(), kept to reuse its memory.
  std::vector<orca::Line> lines_;
  std::vector<Eigen::Vector2d> wall_points_;
  std::vector<std::pair<double, std::size_t>> neighbours_;
};

// Adds a body for every robot of `fleet` (only the first `robots_per_class` of each class; 0: all)
// around its class's start dock (start_positions(): up to 40 robots start at one dock in the
// paper's fleets, more than its slots hold). Throws std::runtime_error when no room is left.
void add_fleet(World& world, const Fleet& fleet, std::uint64_t robots_per_class = 0);

}  // namespace hmr::world
