// Energy model (paper eqs. 2-4), in joules. Every leg of travel costs
//   E_leg = ½·M·v² + μ·g·M·d,   M = W_RC + load on board,
// i.e. the kinetic energy to reach cruise speed from standstill plus rolling friction over the
// geodesic distance d. docs/model.md explains why this reading of eqs. 3-4 was chosen.
#pragma once

#include <cstddef>
#include <deque>

#include "hmr/distance_table.hpp"
#include "hmr/fleet.hpp"
#include "hmr/time.hpp"

namespace hmr {

class EnergyModel {
 public:
  // `floor_factor` scales every leg's energy: what driving on a busy floor costs beyond eq. 3
  // (stop-and-go in traffic, dodging), learned by the agents (FloorEnergyEstimator); 1 in the
  // paper and in the in-process simulator, whose bodies drive as eq. 3 says.
  explicit EnergyModel(const EnergyParams& params, double floor_factor = 1.0)
      : params_(params), floor_factor_(floor_factor) {}

  // Energy to drive `meters` at the class speed carrying `load_kg` (eqs. 3 and the E1 of eq. 3).
  double travel_energy(const RobotClass& cls, double meters, double load_kg) const {
    return (cls.weight_kg + load_kg) * energy_per_kg(cls, meters);
  }
  // The same per kilogram of moving mass: ½·v² + μ·g·d (zero when not moving at all), times the
  // floor factor.
  double energy_per_kg(const RobotClass& cls, double meters) const;
  double floor_factor() const { return floor_factor_; }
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
  double floor_factor_;
};

// The floor factor of a class, from its legs: what the bodies' batteries lost on them over what
// eq. 3 gives for their distance and load (ratio of the sums over the last `window` legs, the
// mean the battery sees; the planner's energy reserve covers the spread). The fleet file's
// `energy_factor` until `min_legs` are in; never below 1 (a floor does not make driving cheaper
// than rolling friction and one start).
class FloorEnergyEstimator {
 public:
  struct Options {
    std::size_t window = 200;
    std::size_t min_legs = 10;
  };
  explicit FloorEnergyEstimator(double cold_start) : FloorEnergyEstimator(cold_start, Options{}) {}
  FloorEnergyEstimator(double cold_start, Options options);

  // A leg of `model_j` by eq. 3 that took `used_j` from the battery. Legs under 50 J (a few
  // metres) and impossible ones are ignored: false.
  bool add(double model_j, double used_j);
  double factor() const { return factor_; }
  std::size_t legs() const { return legs_.size(); }

 private:
  Options options_;
  double factor_;
  std::deque<std::pair<double, double>> legs_;  // model, used
};

}  // namespace hmr
