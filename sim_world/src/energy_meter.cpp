#include "hmr/world/energy_meter.hpp"

#include <algorithm>

namespace hmr::world {

EnergyMeter::EnergyMeter(const EnergyParams& params, double weight_kg, double capacity_j, double energy_j)
    : params_(params), weight_kg_(weight_kg), capacity_j_(capacity_j), energy_j_(std::clamp(energy_j, 0.0, capacity_j)) {}

double EnergyMeter::rolling_j_per_m() const { return params_.friction_coefficient * params_.gravity_mps2 * mass(); }

double EnergyMeter::start_j(double speed) const { return params_.kinetic_term ? 0.5 * mass() * speed * speed : 0.0; }

double EnergyMeter::drive(double v0, double v1, double meters) {
  const double m = mass();
  double used = rolling_j_per_m() * meters;
  // Kinetic energy is paid once per start, up to the top speed reached since the robot last
  // stood still: slowing for a corner or for another robot and speeding up again costs only
  // friction, as the planner counts it (motor drives recover most of it). A robot that has
  // stopped pays again to get going.
  (void)v0;
  if (v1 < kStandstill_mps) {
    paid_speed_ = 0.0;
  } else if (params_.kinetic_term && v1 > paid_speed_) {
    used += 0.5 * m * (v1 * v1 - paid_speed_ * paid_speed_);
    paid_speed_ = v1;
  }
  used_j_ += used;
  meters_ += meters;
  energy_j_ = std::max(0.0, energy_j_ - used);
  return used;
}

void EnergyMeter::set_energy(double joules) { energy_j_ = std::clamp(joules, 0.0, capacity_j_); }

}  // namespace hmr::world
