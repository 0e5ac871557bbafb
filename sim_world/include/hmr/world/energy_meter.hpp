// The battery of one robot, metered along the motion actually driven. The planner's model
// (hmr::EnergyModel) charges ½·M·v² per leg (one start from standstill) plus μ·g·M·d; the world
// meters the same physics as it happens:
//   - rolling friction μ·g·M over every metre driven;
//   - the kinetic energy to reach speed, ½·M·v², paid once per start from standstill up to the
//     highest speed reached since: slowing down for corners or traffic and speeding up again
//     costs friction only (drives recover most of that energy), so the jitter of collision
//     avoidance does not drain the battery twice as fast as the plan (it did, measured on the
//     live fleet, when every re-acceleration was charged).
// Turning on the spot costs nothing, as in the planner. A straight leg from standstill to
// standstill costs exactly the planner's figure for the distance driven; detours and dodging
// cost their extra distance.
// M is the robot's weight plus the load on board.
#pragma once

#include "hmr/fleet.hpp"

namespace hmr::world {

class EnergyMeter {
 public:
  EnergyMeter(const EnergyParams& params, double weight_kg, double capacity_j, double energy_j);

  // One step that took the speed from v0 to v1 and drove `meters`. Returns the joules used;
  // the battery never goes below empty.
  double drive(double v0, double v1, double meters);
  void set_load(double kg) { load_kg_ = kg; }
  void set_energy(double joules);

  double energy() const { return energy_j_; }
  double capacity() const { return capacity_j_; }
  double load() const { return load_kg_; }
  double mass() const { return weight_kg_ + load_kg_; }
  double rolling_j_per_m() const;        // μ·g·M: what each metre costs now
  double start_j(double speed) const;    // ½·M·v² to reach `speed` from standstill (0 without the kinetic term)
  bool empty() const { return energy_j_ <= 0.0; }
  double used_total() const { return used_j_; }     // everything metered so far
  double distance_total() const { return meters_; }  // metres driven so far

 private:
  EnergyParams params_;
  double weight_kg_;
  double capacity_j_;
  double energy_j_;
  double load_kg_ = 0.0;
  double paid_speed_ = 0.0;  // kinetic energy is paid up to this speed since the last standstill
  static constexpr double kStandstill_mps = 0.02;
  double used_j_ = 0.0;
  double meters_ = 0.0;
};

}  // namespace hmr::world
