// Bid computation (algorithm 3): the best insertion of a new request's pickup and drop-off
// into a robot's current schedule, keeping the order of the stops already there.
#pragma once

#include <cstddef>
#include <vector>

#include "hmr/fleet.hpp"
#include "hmr/planner.hpp"

namespace hmr {

struct Bid {
  RobotId robot;
  Infeasibility status = Infeasibility::type;  // none: the robot can take the request
  Millis penalty = kNever;           // total penalty of the schedule with the request (algorithm 3)
  Millis marginal_penalty = kNever;  // what the request adds to the current schedule's penalty
  Millis completion = kNever;        // CT of the new request
  double efficiency = 0;             // η of the robot's class (eq. 5)
  double used_energy_j = 0;          // energy the whole new schedule uses
  double remaining_energy_j = 0;     // energy at the end of the new schedule
  std::size_t pickup_position = 0, dropoff_position = 0;  // in the new sequence

  bool feasible() const { return status == Infeasibility::none; }  // otherwise an "infinite" bid
  bool operator==(const Bid&) const = default;
};

enum class BidMethod { fast, stn_reference };

// Where the new request's stops may go. `anywhere` is algorithm 3. `append` puts its pickup and
// drop-off at the end, one after the other: the baselines that never reorder a robot's schedule
// and serve one request after another (docs/baselines.md).
enum class InsertionRule { anywhere, append };

// Tries every pickup position p and drop-off position d > p (only p = n, d = n + 1 for `append`,
// n stops already planned). The robot's best local bid is the
// lowest total penalty, then the earliest completion of the new request, then the least used
// energy, then the earliest positions. `fast` reuses the pass over the unchanged prefix and
// prunes candidates that cannot win; `stn_reference` solves a full STN per candidate. Both
// return identical bids (tests/bid_test.cpp proves it on random cases).
Bid compute_bid(const RobotPlanner& planner, const RobotPlanState& state, const std::vector<ScheduledRequest>& srl,
                const std::vector<Stop>& sequence, const ServiceRequest& request, RobotId robot = {},
                BidMethod method = BidMethod::fast, InsertionRule insertion = InsertionRule::anywhere);

// The SRL and sequence a robot adopts when it wins `bid` for `request`.
void apply_bid(std::vector<ScheduledRequest>& srl, std::vector<Stop>& sequence, const ServiceRequest& request,
               const Bid& bid);

}  // namespace hmr
