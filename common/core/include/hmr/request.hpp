// Service requests: the eight attributes of the paper's section 3.2, their validation
// (section 3.5) and the penalty of eq. 1.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "hmr/distance_table.hpp"
#include "hmr/fleet.hpp"
#include "hmr/time.hpp"

namespace hmr {

using RequestId = std::int64_t;  // j: also drives auctioneer determination (algorithm 2)

enum class TimeConstraint : std::uint8_t { hard, soft };  // travels as hmr_msg::TimeConstraint, in this order

// Not in the paper (issue 15): how much a late delivery matters. Routine, the default, is the
// paper's request; docs/model.md, "Priorities". Travels as hmr_msg::Priority, in this order.
enum class Priority : std::uint8_t { routine, urgent, stat };

struct ServiceRequest {
  RequestId id = 0;
  LocationId pickup = kNoLocation;   // j_PL
  LocationId dropoff = kNoLocation;  // j_DL
  TypeId type = 0;                   // j_Tp
  double demand_kg = 0;              // j_dem
  Millis arrival = 0;                // j_AT
  Millis earliest = 0;               // j_ET: earliest pickup
  Millis deadline = 0;               // j_DD: delivery deadline, absolute simulation time
  TimeConstraint constraint = TimeConstraint::soft;  // j_TC
  Priority priority = Priority::routine;

  bool hard() const { return constraint == TimeConstraint::hard; }
  bool operator==(const ServiceRequest&) const = default;
};

// Eq. 1: lateness of delivery; zero when on time.
inline Millis penalty(Millis completion, Millis deadline) { return completion > deadline ? completion - deadline : 0; }

// Lateness weighs this much more in a schedule's penalty: a stat request 20 s late costs what a
// routine one 200 s late does. 1 for routine keeps the paper's eq. 1 exactly.
int priority_weight(Priority priority);

// The planner's term for one delivery: eq. 1 weighted by the request's priority. What schedules
// compare and bids carry; what is reported as a delivery's lateness stays eq. 1.
inline Millis weighted_penalty(const ServiceRequest& request, Millis completion) {
  return priority_weight(request.priority) * penalty(completion, request.deadline);
}

// Objective of eq. 10 summed over delivered requests is kept by callers; this is one term.

// Parses and validates a request body as users send it:
//   {"pickup": "Pharmacy", "dropoff": "GeneralWard1", "type": "T1", "demand_kg": 5,
//    "earliest_time": 10, "deadline": 400, "constraint": "hard", "priority": "stat"}
// Times are simulation seconds; earliest_time defaults to the arrival time, priority to routine. Throws
// ValidationError naming every failing field (section 3.5 rules; unknown fields are refused
// so a typo is not silently ignored).
ServiceRequest parse_request(const nlohmann::json& body, RequestId id, Millis arrival, const Fleet& fleet,
                             const DistanceTable& map);

// The inverse of parse_request, plus id and arrival_time.
nlohmann::json request_to_json(const ServiceRequest& request, const Fleet& fleet, const DistanceTable& map);

const char* to_string(TimeConstraint constraint);
const char* to_string(Priority priority);
std::optional<Priority> parse_priority(std::string_view text);  // "routine", "urgent", "stat"

}  // namespace hmr
