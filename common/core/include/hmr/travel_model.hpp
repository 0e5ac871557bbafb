// How long a robot takes to drive a leg, as the planner assumes it, and how that assumption is
// learned from the legs robots drove. Pure: no clock, no I/O (docs/model.md, "Travel times").
#pragma once

#include <cstddef>
#include <deque>

#include "hmr/time.hpp"

namespace hmr {

// The time to drive a leg of `meters` at class speed v: a fixed part per leg (setting off,
// turning onto the way, the final approach) plus the distance at a share of v.
struct LegTime {
  double fixed_s = 0.0;
  double pace = 1.0;  // share of the class speed over the distance, in (0, 1]
  Millis at(double meters, double speed_mps) const {  // no time for a leg of no length
    return meters <= 0.0 ? 0 : seconds_to_millis(fixed_s + meters / (speed_mps * pace));
  }
  bool valid() const { return fixed_s >= 0.0 && pace > 0.0 && pace <= 1.0; }
  bool operator==(const LegTime&) const = default;
};

// What a planner assumes of travel: the expected time of a leg (every planned start and
// completion, hence soft penalties) and a bound a leg rarely exceeds (what a hard deadline must
// be met by). The paper's robots drive at their speed: both are {0 s, 1}.
struct TravelModel {
  LegTime expected{}, bound{};
  bool valid() const { return expected.valid() && bound.valid(); }
  bool operator==(const TravelModel&) const = default;
};

// One leg a robot drove: its length over the class speed (d / v), and how long it took.
struct LegObservation {
  double nominal_s = 0.0;
  double actual_s = 0.0;
};

// Learns one class's travel model from its recent legs (docs/model.md, "Travel times learned on
// the floor"). The expected time is the least-squares line actual = fixed + nominal / pace over
// the typical legs of the window (those not slower than its `typical_quantile`), with pace at
// most 1 (no leg beats the class speed on the distance) and a fixed part of at least 0; the
// bound scales it by the `bound_quantile` of actual / expected over every leg of the window.
// Below `min_legs` legs, the cold start (the fleet file's) stands.
class TravelEstimator {
 public:
  struct Options {
    std::size_t window = 400;
    std::size_t min_legs = 30;
    double typical_quantile = 0.9;
    double bound_quantile = 0.95;
  };
  explicit TravelEstimator(TravelModel cold_start) : TravelEstimator(cold_start, Options{}) {}
  TravelEstimator(TravelModel cold_start, Options options);

  // Legs of no length or no time say nothing of travel and are ignored; false then.
  bool add(LegObservation leg);
  std::size_t legs() const { return legs_.size(); }
  const TravelModel& model() const { return model_; }
  const TravelModel& cold_start() const { return cold_start_; }

 private:
  void refit();

  TravelModel cold_start_;
  Options options_;
  std::deque<LegObservation> legs_;
  TravelModel model_;
};

}  // namespace hmr
