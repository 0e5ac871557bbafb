// How long a robot takes to drive a leg, as the planner assumes it, and how that assumption is
// learned from the legs robots drove. Pure: no clock, no I/O (docs/model.md, "Travel times").
#pragma once

#include <cstddef>
#include <deque>

#include "hmr/time.hpp"

namespace hmr {

// The time to drive a leg of `meters` at class speed v: a fixed part per leg (setting off,
// turning onto the way, the final approach) plus the distance at a share of v, and more for a
// leg that leaves a dock (robots charge and wait on slots and parking places away from the
// dock's point, in its connector's traffic).
struct LegTime {
  double fixed_s = 0.0;
  double pace = 1.0;  // share of the class speed over the distance, in (0, 1]
  double dock_exit_s = 0.0;
  Millis at(double meters, double speed_mps, bool from_dock = false) const {  // no time for no length
    return meters <= 0.0 ? 0
                         : seconds_to_millis(fixed_s + (from_dock ? dock_exit_s : 0.0) + meters / (speed_mps * pace));
  }
  bool valid() const { return fixed_s >= 0.0 && dock_exit_s >= 0.0 && pace > 0.0 && pace <= 1.0; }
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

// Two travel models plan alike when a 10 m leg's expected time and bound, from a dock or not,
// differ by under 2 %: a learner re-plans only when its model no longer does.
bool plans_alike(const TravelModel& a, const TravelModel& b, double speed_mps);

// One leg a robot drove: its length over the class speed (d / v), how long it took, and
// whether it left a dock.
struct LegObservation {
  double nominal_s = 0.0;
  double actual_s = 0.0;
  bool from_dock = false;
};

// Learns one class's travel model from its recent legs (docs/model.md, "Travel times learned on
// the floor"). The expected time is the least-squares fit actual = fixed + [from a dock] dock_exit
// + nominal / pace over the typical legs of the window (those not slower than its
// `typical_quantile`), with pace at most 1 (no leg beats the class speed on the distance) and the
// fixed parts at least 0 (the dock exit keeps the cold start's until a third of `min_legs` legs
// left a dock, and as many did not); the typical legs are those not slower than the
// `typical_quantile` of actual / a first fit in their group (from a dock or not). The bound
// scales the expected time by the `bound_quantile` of actual / expected over the legs not from a
// dock, and its dock exit makes a leg of the mean length from a dock take its group's quantile.
// Below `min_legs` legs, the cold start (the fleet file's) stands; below `confident_legs`, the
// bound is at least the cold start's.
class TravelEstimator {
 public:
  struct Options {
    std::size_t window = 400;
    std::size_t min_legs = 30;
    double typical_quantile = 0.9;
    double bound_quantile = 0.95;
    // Below this many legs the learned bound is only ever more pessimistic than the cold start's
    // (each of its parts): the 95th percentile of a few dozen legs is itself a guess.
    std::size_t confident_legs = 100;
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
