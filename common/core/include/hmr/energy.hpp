// Energy model (paper eqs. 2-4), in joules. Every leg of travel costs
//   E_leg = ½·M·v² + μ·g·M·d,   M = W_RC + load on board,
// i.e. the kinetic energy to reach cruise speed from standstill plus rolling friction over the
// geodesic distance d. docs/model.md explains why this reading of eqs. 3-4 was chosen.
#pragma once

#include "hmr/distance_table.hpp"
#include "hmr/fleet.hpp"
#include "hmr/time.hpp"

namespace hmr {

class EnergyModel {
 public:
  explicit EnergyModel(const EnergyParams& params) : params_(params) {}

  // Energy to drive `meters` at the class speed carrying `load_kg` (eqs. 3 and the E1 of eq. 3).
  double travel_energy(const RobotClass& cls, double meters, double load_kg) const {
    return (cls.weight_kg + load_kg) * energy_per_kg(cls, meters);
  }
  // The same per kilogram of moving mass: ½·v² + μ·g·d (zero when not moving at all).
  double energy_per_kg(const RobotClass& cls, double meters) const;
  // P(v): power to hold cruise speed with `load_kg` on board, in watts.
  double cruise_power(const RobotClass& cls, double load_kg) const;
  // TT (eq. 2): how long a full battery lasts driving empty at cruise speed.
  double endurance_s(const RobotClass& cls) const;
  // ME (eq. 4): energy needed to reach the nearest dock from `at` with `load_kg` on board.
  double minimum_energy(const RobotClass& cls, const DistanceTable& map, LocationId at, double load_kg) const;

  Millis travel_time(const RobotClass& cls, double meters) const { return seconds_to_millis(meters / cls.speed_mps); }
  Millis charging_time() const { return seconds_to_millis(params_.charging_time_s); }
  const EnergyParams& params() const { return params_; }

 private:
  EnergyParams params_;
};

}  // namespace hmr
