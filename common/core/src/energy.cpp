#include "hmr/energy.hpp"

#include <algorithm>
#include <stdexcept>

namespace hmr {

double EnergyModel::energy_per_kg(const RobotClass& cls, double meters) const {
  if (meters <= 0.0) return 0.0;  // staying put needs no acceleration either
  const double kinetic = params_.kinetic_term ? 0.5 * cls.speed_mps * cls.speed_mps : 0.0;
  return floor_factor_ * (kinetic + params_.friction_coefficient * params_.gravity_mps2 * meters);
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

FloorEnergyEstimator::FloorEnergyEstimator(double cold_start, Options options)
    : options_(options), factor_(std::max(1.0, cold_start)) {
  if (options_.window == 0 || options_.min_legs == 0 || options_.min_legs > options_.window)
    throw std::invalid_argument("floor energy estimator: need 0 < min_legs <= window");
}

bool FloorEnergyEstimator::add(double model_j, double used_j) {
  if (!(model_j >= 50.0) || !(used_j > 0.0) || used_j > 10.0 * model_j) return false;
  legs_.emplace_back(model_j, used_j);
  if (legs_.size() > options_.window) legs_.pop_front();
  if (legs_.size() < options_.min_legs) return true;
  double model = 0.0, used = 0.0;
  for (const auto& [m, u] : legs_) {
    model += m;
    used += u;
  }
  factor_ = std::max(1.0, used / model);
  return true;
}

}  // namespace hmr
