// A robot as the World keeps it: its body and battery, its command, and what each part of a step
// keeps of it (docks, guidance, deadlocks, traffic rules, collision avoidance). The World and its
// parts use it; what the world reports of a robot is RobotState (world.hpp).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/time.hpp"
#include "hmr/world/body.hpp"
#include "hmr/world/energy_meter.hpp"
#include "hmr/world/path_follower.hpp"

namespace hmr::world {

enum class CommandKind { hold, follow, charge };

struct Robot {
  RobotId id;
  double class_speed = 0.0;
  Body body;
  EnergyMeter meter;
  std::vector<Eigen::Vector2d> trackable;  // trackable_polygon() for the class, robot frame

  // Its command.
  CommandKind kind = CommandKind::hold;
  std::uint64_t command_id = 0;
  bool done = true;

  // Guidance (guidance.cpp).
  bool driving = false;  // on a path: a follow command, a charge command on its way to the slot,
                         // or back to its station
  bool returning = false;  // driving back to its station
  PathFollower follower;
  PathFollower::Guidance guidance;
  Eigen::Vector2d station = Eigen::Vector2d::Zero();  // where it stays when not driving
  Millis leg_start = 0;  // when its path was given: the priority in jams
  bool urgent = false;   // its follow command is urgent (a hard deadline at risk): right of way
  std::uint64_t route_version = 0;  // Docks::slots_version() when its way was last checked
  Millis last_replan = 0;
  bool replanned = false;
  Millis last_detour = -1000000;

  // Docks (docking.cpp): going to a dock (a charge, or a follow ending at a dock point), charging,
  // and parking.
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
  bool parked = false;    // sent to a parking place (update_docks()), until its next path
  bool idle_hold = false; // holding with nothing to do: may be moved off the ways

  // Deadlocks (deadlocks.cpp).
  double best_remaining = 0.0;
  Millis last_progress = 0;
  bool stuck = false;
  int yield_to = -1;  // index of the robot it gives way to
  Millis yield_until = 0;
  Millis leading_since = -1;  // leading its jam, stuck, since
  Millis humble_until = 0;    // standing back from leading until then

  // Traffic rules (traffic.cpp).
  int passing = -1;  // index of the robot it is overtaking

  // Collision avoidance (World::avoid()).
  bool anchored = false;  // at rest on a slot: an obstacle to the others (mark_still())
  bool still = false;     // leaves the avoiding to the others: anchored, parked or waiting

  // This step.
  Eigen::Vector2d preferred = Eigen::Vector2d::Zero();
  Eigen::Vector2d chosen = Eigen::Vector2d::Zero();
  Pose next;
  double next_v = 0.0;
  double next_omega = 0.0;

  Robot(RobotId id_, double speed, const Body& b, const EnergyMeter& m) : id(id_), class_speed(speed), body(b), meter(m) {}
};

}  // namespace hmr::world
