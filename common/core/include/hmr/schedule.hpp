// A robot's service request list (SRL) and the timeline of its schedule: what the STN of
// section 4.2 decides for one ordering of pickups and drop-offs.
#pragma once

#include <cstdint>
#include <vector>

#include "hmr/distance_table.hpp"
#include "hmr/request.hpp"
#include "hmr/time.hpp"
#include "hmr/travel_model.hpp"

namespace hmr {

// One entry of the SRL: a request won and not yet delivered.
struct ScheduledRequest {
  ServiceRequest request;
  bool picked_up = false;  // its payload is on board
  bool operator==(const ScheduledRequest&) const = default;
};

enum class StopKind : std::uint8_t { pickup, dropoff };

// A visit in the schedule; `request` indexes the SRL the schedule belongs to.
struct Stop {
  std::uint16_t request = 0;
  StopKind kind = StopKind::pickup;
  bool operator==(const Stop&) const = default;
};

// Where planning starts: the place the robot is at, or the end of the leg it is committed to,
// when it will be there, and with how much energy. The load is that of the picked-up requests.
struct RobotPlanState {
  LocationId location = kNoLocation;
  Millis time = 0;
  double energy_j = 0;
};

// Eq. 7 as written bounds the demand of the whole SRL; the on-board reading bounds only what
// is carried at any moment (docs/model.md).
enum class CapacityRule : std::uint8_t { whole_list, on_board };

// How the spreads of consecutive legs add up for a hard deadline (docs/model.md, "How leg bounds
// add up"). A leg's excess is its bound over its expected time. `linear`: every leg at its bound
// at once (the excesses summed); `quadrature`: the root of the sum of their squares, the bound of
// the sum of independent legs when each leg's bound is the same quantile of a normal spread. One
// leg alone is bounded alike; a wait for an earliest pickup time absorbs the excess so far.
enum class BoundSum : std::uint8_t { linear, quadrature };
// The excess carried past a leg: `carried` before it, combined with the leg's own.
Millis combined_excess(BoundSum rule, Millis carried, Millis leg_excess);

struct PlanningOptions {
  CapacityRule capacity = CapacityRule::whole_list;
  // Energy kept in hand beyond ME at every stop, as a share of a full battery. The paper plans
  // to ME exactly (0); a real robot, whose motion costs more than any estimate, keeps a reserve.
  double energy_reserve = 0.0;
  // Leg times: the expected one times the plan, the bound is what hard deadlines are checked
  // against. The paper's robots drive at their speed (both {0 s, 1}); a body that turns, brakes
  // at corners and gives way arrives later (hmr/travel_model.hpp).
  TravelModel travel{};
  BoundSum bound_sum = BoundSum::linear;
  // A charge may wait this long for a free slot at its dock: a hard deadline after a charging
  // detour holds with that wait (the bound only; planned times charge on arrival). The paper's
  // docks charge any number at once (0); the world's have five slots each (docs/world.md).
  Millis charge_wait_bound = 0;
  // A hard drop-off must be planned to arrive this long before its deadline at the latest, so
  // that a robot held up more than planned still delivers in time; penalties still count from the
  // deadline itself. The paper plans to the deadline (0).
  Millis hard_deadline_margin = 0;
};

// Why a schedule or a bid is infeasible; `none` when it is feasible. Ordered: when every
// insertion fails, a bid reports the largest reason any of them met. Travels as
// hmr_msg::Infeasibility: its enumerators, in this order.
enum class Infeasibility : std::uint8_t { none, type, capacity, energy, deadline };
const char* to_string(Infeasibility reason);

struct PlannedStop {
  Stop stop;
  LocationId location = kNoLocation;
  LocationId charge_dock = kNoLocation;  // the leg to this stop detours to charge here
  Millis departure = 0;                  // leaves the previous stop (or the start state)
  Millis charge_start = 0, charge_end = 0;  // only with a charge_dock
  Millis arrival = 0;
  Millis start = 0;  // service: pickups wait for earliest time; a drop-off completes on arrival
  double energy_j = 0;  // on arrival
  double load_kg = 0;   // after the stop is served
  bool operator==(const PlannedStop&) const = default;
};

struct Timeline {
  Infeasibility status = Infeasibility::none;
  std::vector<PlannedStop> stops;  // up to the first failing stop when infeasible
  Millis total_penalty = 0;        // eq. 1 weighted by priority, summed over the drop-offs (eq. 10 for one robot)
  double used_energy_j = 0;
  double final_energy_j = 0;
  bool feasible() const { return status == Infeasibility::none; }
  bool operator==(const Timeline&) const = default;
};

// The stops an SRL still needs, request by request in list order: its pickup unless already
// picked up, then its drop-off.
std::vector<Stop> stops_in_list_order(const std::vector<ScheduledRequest>& srl);

// Inserts the pickup and drop-off of SRL entry `request` so they land at `pickup_position` and
// `dropoff_position` (pickup_position < dropoff_position ≤ sequence.size() + 1).
std::vector<Stop> with_insertion(const std::vector<Stop>& sequence, std::uint16_t request, std::size_t pickup_position,
                                 std::size_t dropoff_position);

}  // namespace hmr
