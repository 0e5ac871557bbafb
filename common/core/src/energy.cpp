#include "hmr/energy.hpp"

namespace hmr {

double EnergyModel::energy_per_kg(const RobotClass& cls, double meters) const {
  if (meters <= 0.0) return 0.0;  // staying put needs no acceleration either
  const double kinetic = params_.kinetic_term ? 0.5 * cls.speed_mps * cls.speed_mps : 0.0;
  return kinetic + params_.friction_coefficient * params_.gravity_mps2 * meters;
}

double EnergyModel::cruise_power(const RobotClass& cls, double load_kg) const {
  return params_.friction_coefficient * params_.gravity_mps2 * (cls.weight_kg + load_kg) * cls.speed_mps;
}

double EnergyModel::endurance_s(const RobotClass& cls) const {
  return cls.initial_energy_j / cruise_power(cls, 0.0);
}

double EnergyModel::minimum_energy(const RobotClass& cls, const DistanceTable& map, LocationId at,
                                   double load_kg) const {
  return travel_energy(cls, map.meters_to_nearest_dock(at), load_kg);
}

}  // namespace hmr
