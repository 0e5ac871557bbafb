// Lower bounds that let the fast bid search (bid.hpp) drop insertions that cannot win without
// finishing their schedules. Exactness rests on these being true lower bounds, which
// tests/bid_bounds_test.cpp checks against the Floyd-Warshall reference; docs/model.md gives
// the argument.
#pragma once

#include <vector>

#include "hmr/planner.hpp"
#include "hmr/schedule.hpp"

namespace hmr {

class InsertionBounds {
 public:
  // `srl` and `sequence` are the current schedule (the new request may be listed in `srl`);
  // `onboard_kg` is the load at the start of it.
  InsertionBounds(const RobotPlanner& planner, const std::vector<ScheduledRequest>& srl,
                  const std::vector<Stop>& sequence, double onboard_kg);

  // A cursor that still has to visit old stops `from`.. (and perhaps new stops between them)
  // ends with at least this total penalty: its own, plus `extra`, plus for each old drop-off j
  // the lateness (weighted by j's priority) of the pure travel chain to j, lengthened by one charge for every full battery
  // the chain's energy needs beyond what the cursor holds. Summing stops once above `enough`.
  Millis remaining_penalty(const RobotPlanner::Cursor& c, std::size_t from, Millis extra, Millis enough) const;

  // Leg times are rounded to the millisecond one by one, so a direct leg can exceed a chain of
  // legs between the same places by up to a millisecond per leg: bounds allow this much.
  Millis rounding_slack() const { return rounding_slack_; }

 private:
  struct OldStop {
    LocationId location;
    Millis chain_ms;   // pure travel time from old stop 0 to here
    double chain_j;    // and its energy with the old loads
    double load_in;    // load on the leg into this stop
    double reserve_j;  // ME here with the old load after the stop
    Millis deadline;
    int weight;  // of the priority: the bound is on the weighted penalty the search compares
    bool dropoff;
  };
  const RobotPlanner& planner_;
  std::vector<OldStop> old_;
  Millis rounding_slack_;
};

}  // namespace hmr
