// An allocation policy: who, if anyone, gets a request when it arrives, and with which schedule.
// The fleet simulator drives every policy the same way (every robot advanced to the arrival,
// then one call to allocate), and the chosen robot adopts the bid through RobotExecution, so
// execution, energy, charging and timing are the same for all of them: only the choice and the
// insertion rule differ. Pure: no transport, clock or threads; deterministic.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include "hmr/bid.hpp"
#include "hmr/execution.hpp"
#include "hmr/request.hpp"

namespace hmr {

// A request already awarded and not yet picked up that moves from one robot to another before
// the new request is awarded (hmr-odta+'s re-auction; docs/baselines.md). `bid` is `to`'s, from
// its planning_view(now) after the transfers before it.
struct Transfer {
  RequestId request = 0;
  std::size_t from = 0, to = 0;  // indices into the robots given
  Bid bid;
};

struct Allocation {
  std::optional<std::size_t> robot;            // index into the robots given; none: rejected
  Bid bid;                                     // the winner's, computed from its planning_view(now)
                                               // once the transfers are made
  Infeasibility reason = Infeasibility::type;  // rejected: why
  // Made first, in order: `from` cancels the request (RobotExecution::cancel), `to` adopts it
  // with `bid`. Empty for every policy of the paper.
  std::vector<Transfer> transfers;

  static Allocation rejected(Infeasibility why) { return {std::nullopt, {}, why, {}}; }
  static Allocation to(std::size_t robot, const Bid& bid) { return {robot, bid, Infeasibility::none, {}}; }
};

class AllocationPolicy {
 public:
  virtual ~AllocationPolicy() = default;
  // `robots` have all been advanced to `now`, the request's arrival. Stateless between calls,
  // so a run depends on the requests only.
  virtual Allocation allocate(Millis now, const ServiceRequest& request,
                              std::span<const RobotExecution> robots) const = 0;
};

}  // namespace hmr
