// Plans one robot's schedule: given where it starts and an ordering of pickups and drop-offs,
// decides charging detours (energy), checks capacity and hard deadlines, and derives start and
// completion times. Two equivalent ways: a forward pass (fast) and the paper's STN solved with
// Floyd-Warshall (reference). Pure: no clock, threads or I/O. A planner refers to the class,
// map and energy model it was made with: they must outlive it.
#pragma once

#include <vector>

#include "hmr/distance_table.hpp"
#include "hmr/energy.hpp"
#include "hmr/fleet.hpp"
#include "hmr/schedule.hpp"
#include "hmr/stn.hpp"

namespace hmr {

// How one leg between consecutive stops is driven: straight, or via a dock to charge when
// arriving straight would leave less than the minimum energy ME (eq. 4) at the stop.
struct LegPlan {
  bool feasible = false;
  LocationId charge_dock = kNoLocation;
  Millis to_dock = 0, charging = 0, to_target = 0;  // to_target: from the dock, or the whole leg
  Millis bound = 0;  // the whole leg with its travel at the travel model's bound
  double used_energy_j = 0;
  double energy_on_arrival_j = 0;
  Millis duration() const { return to_dock + charging + to_target; }
};

class RobotPlanner {
 public:
  RobotPlanner(const RobotClass& robot_class, double efficiency, const DistanceTable& map, const EnergyModel& energy,
               PlanningOptions options = {});

  // The state of a pass over a schedule after some of its stops.
  struct Cursor {
    LocationId location = kNoLocation;
    Millis time = 0;  // when the robot can leave `location`
    Millis bound_time = 0;  // the same, the legs at their bounds added as PlanningOptions::bound_sum
                            // says: hard deadlines hold it
    double energy_j = 0;
    double load_kg = 0;
    double used_energy_j = 0;
    Millis penalty = 0;
    Infeasibility failure = Infeasibility::none;  // first capacity or energy failure
    bool deadline_missed = false;                 // some hard drop-off is late
    Infeasibility status() const {
      return failure != Infeasibility::none ? failure : deadline_missed ? Infeasibility::deadline : Infeasibility::none;
    }
  };

  Cursor start(const RobotPlanState& state, const std::vector<ScheduledRequest>& srl) const;
  // Serves `stop` of `entry` next. Records the stop when `record` is given. Once a capacity or
  // energy failure is met the cursor stays put.
  void advance(Cursor& cursor, const ScheduledRequest& entry, StopKind kind, PlannedStop* record = nullptr) const;
  LegPlan plan_leg(LocationId from, LocationId to, double energy_j, double load_kg, double load_after_kg) const;

  // Forward pass: earliest start of each stop = max(arrival, earliest pickup time).
  // `hard_deadlines` false re-times a plan that runs late rather than refusing it: a robot
  // delayed on the way keeps its commitments and reports the lateness.
  Timeline evaluate(const RobotPlanState& state, const std::vector<ScheduledRequest>& srl,
                    const std::vector<Stop>& sequence, bool hard_deadlines = true) const;
  // Reference: legs from the same energy rule, times from an STN solved by Floyd-Warshall.
  Timeline evaluate_stn(const RobotPlanState& state, const std::vector<ScheduledRequest>& srl,
                        const std::vector<Stop>& sequence) const;

  const RobotClass& robot_class() const { return cls_; }
  double efficiency() const { return efficiency_; }
  const DistanceTable& map() const { return map_; }
  const EnergyModel& energy() const { return energy_; }
  const PlanningOptions& options() const { return options_; }

  // Per class, every leg's energy is (W + load) × a factor of the leg alone (eq. 3), so the
  // factors and travel times are tabulated once: a planning step is then a few look-ups.
  double leg_energy(LocationId from, LocationId to, double load_kg) const {
    return (cls_.weight_kg + load_kg) * energy_per_kg_[from * map_.size() + to];
  }
  double reserve_energy(LocationId at, double load_kg) const {  // ME (eq. 4), plus the reserve kept
    return (cls_.weight_kg + load_kg) * reserve_per_kg_[at] + reserve_j_;
  }
  Millis leg_time(LocationId from, LocationId to) const { return travel_ms_[from * map_.size() + to]; }
  Millis leg_bound(LocationId from, LocationId to) const { return bound_ms_[from * map_.size() + to]; }
  Millis charging_time() const { return charging_ms_; }

 private:
  // The STN of `sequence` over `legs` (evaluate_stn): its legs at their bound, with the hard
  // deadlines, when `bounded`; else at their expected times, without.
  SimpleTemporalNetwork temporal_network(const RobotPlanState& state, const std::vector<ScheduledRequest>& srl,
                                         const std::vector<Stop>& sequence, const std::vector<LegPlan>& legs,
                                         bool bounded) const;

  // The hard deadlines of `sequence` over `legs`, the excess over the expected network's earliest
  // times carried stop by stop as PlanningOptions::bound_sum adds it (evaluate_stn, quadrature).
  bool hard_deadlines_hold(const RobotPlanState& state, const std::vector<ScheduledRequest>& srl,
                           const std::vector<Stop>& sequence, const std::vector<LegPlan>& legs,
                           const SimpleTemporalNetwork& expected) const;

  const RobotClass& cls_;
  double efficiency_;
  const DistanceTable& map_;
  const EnergyModel& energy_;
  PlanningOptions options_;
  std::vector<double> energy_per_kg_;  // J per kg of total mass, row-major over locations
  std::vector<double> reserve_per_kg_;  // ME (eq. 4) per kg at each location
  std::vector<Millis> travel_ms_;  // expected leg times
  std::vector<Millis> bound_ms_;   // their bounds
  std::vector<LocationId> detour_docks_;  // per leg, every dock, quickest detour first
  Millis charging_ms_;
  double reserve_j_;  // PlanningOptions::energy_reserve in joules
};

}  // namespace hmr
