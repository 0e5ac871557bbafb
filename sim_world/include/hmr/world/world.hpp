// The simulated world: one hospital floor and the bodies of every robot on it, stepped together at
// a fixed step. Pure and deterministic (no clock, threads or I/O): the same robots, commands and
// steps give the same states, bit for bit.
//
// Each step (step() orchestrates the parts, each in its own file): the docks serve their queues
// and move idle robots out of the way (docking.cpp); every robot's command gives a preferred
// velocity, following its path in the right lane or staying at its station (guidance.cpp,
// routes.cpp); the traffic rules adjust it (traffic.hpp: no overtaking, give way, keep right),
// with the deadlock rules deciding who gives way to whom in jams (deadlocks.hpp); ORCA turns it
// into a collision-free holonomic velocity from every robot's shared position and velocity and the
// walls near it; the unicycle tracks that velocity within its limits and moves along the exact
// arc. A final check keeps the guarantees whatever the controllers did: a body that would come
// closer than two radii to another, or touch a wall, stays where it was this step (held back;
// counted in stats()). docs/world.md has the details.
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
#include "hmr/world/deadlocks.hpp"
#include "hmr/world/docks.hpp"
#include "hmr/world/orca.hpp"
#include "hmr/world/robot.hpp"
#include "hmr/world/walls.hpp"
#include "hmr/world/world_params.hpp"

namespace hmr::world {

class Floor;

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
  // An `urgent` path (its agent's hard deadline at risk) has the right of way over robots whose
  // paths are not: they leave it the avoidance and the lead in jams (WorldParams::
  // urgent_responsibility, outranks()).
  void follow(RobotId id, std::vector<Eigen::Vector2d> path, double max_speed_mps, std::uint64_t command_id,
              bool urgent = false);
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

  // Starts the clock at `time` instead of 0 (a world resuming from a snapshot.hpp); only before
  // the first step. Throws std::logic_error after it.
  void resume_at(Millis time);
  Millis time() const { return time_; }  // steps × step, from 0 or the resumed time
  double step_seconds() const { return dt_; }
  const RobotState& state(RobotId id) const;
  const std::vector<RobotState>& states() const { return states_; }  // in the order added
  std::size_t size() const { return robots_.size(); }
  const WorldStats& stats() const { return stats_; }
  const Map& map() const { return map_; }
  const Walls& walls() const { return walls_; }
  const WorldParams& params() const { return params_; }
  double effective_radius() const { return world::effective_radius(params_); }

  // The parking slots of a dock, nearest first (docks.hpp): where charging robots stop.
  const std::vector<Eigen::Vector2d>& parking_slots(LocationId dock) const;
  // Up to `count` places to add robots near `point` (a dock a fleet starts at, say): clear of the
  // walls and of the robots already added, spaced like slots; places off the lanes first, then
  // the others, each nearest first along the floor.
  std::vector<Eigen::Vector2d> start_positions(const Eigen::Vector2d& point, std::size_t count) const;


 private:
  Robot& robot(RobotId id);
  // The view of the floor the parts of a step take (floor.hpp), at this time.
  Floor floor();
  // Collision avoidance: robot i's velocity for this step, by ORCA.
  Eigen::Vector2d avoid(std::size_t i);
  // The final check: holds back the bodies whose next position would touch a wall or come too
  // close to another (`moved`: the bodies that move this step).
  void final_check(std::vector<char>& moved);
  void commit(Robot& r, const Pose& pose, double v, double omega);
  void report(const Robot& r, RobotState& s) const;

  // The floor.
  Map map_;
  Walls walls_;
  EnergyModel energy_;
  WorldParams params_;
  double dt_;
  // The robots, in the order added.
  Millis time_ = 0;
  std::vector<Robot> robots_;
  std::vector<RobotState> states_;
  std::map<RobotId, std::size_t> index_;
  std::map<double, std::vector<Eigen::Vector2d>> trackable_;  // polygon by max speed
  // What the parts of a step keep between steps.
  Docks docks_;                   // slots, who holds them, who waits (docking.cpp)
  DeadlockResolver deadlocks_;    // the priority order
  WorldStats stats_;
  // Scratch of avoid(), kept to reuse its memory.
  std::vector<orca::Line> lines_;
  std::vector<Eigen::Vector2d> wall_points_;
  std::vector<std::pair<double, std::size_t>> neighbours_;
};

// Adds a body for `id` at the nearest free start position around its class's start dock.
// Throws std::runtime_error when no room is left.
void add_on_start_dock(World& world, RobotId id, const RobotClass& cls);

// Adds a body for every robot of `fleet` (only the first `robots_per_class` of each class; 0: all)
// around its class's start dock (start_positions(): up to 40 robots start at one dock in the
// paper's fleets, more than its slots hold). Throws std::runtime_error when no room is left.
void add_fleet(World& world, const Fleet& fleet, std::uint64_t robots_per_class = 0);

}  // namespace hmr::world
