// Algorithm 5: a robot driving out its schedule. Advances the robot's state (place, energy,
// load, SRL) to a given time and reports what happened on the way; re-plans when it wins,
// loses or is told to drop a request. The robot agent, the tests and the in-process fleet
// simulator all move robots through this one model.
#pragma once

#include <optional>
#include <set>
#include <vector>

#include "hmr/bid.hpp"
#include "hmr/planner.hpp"

namespace hmr {

// The paper's free / busy / in charging mode, and failed: what the fleet says of a robot whose
// process is gone (never RobotExecution). Travels as hmr_msg::RobotStatus, in this order.
enum class RobotStatus { free, busy, charging, failed };
const char* to_string(RobotStatus status);  // "free", "busy", "charging", "failed"

// What happened to a request or a robot. RobotExecution reports the first five; robot_failed is
// the fleet's word for a robot whose process is gone. Travels as hmr_msg::TaskEventKind, in
// this order.
enum class TaskEventKind { picked_up, delivered, charge_start, charge_end, dropped, robot_failed };
const char* to_string(TaskEventKind kind);  // the trace's event names: "picked_up", ...

struct ExecutionEvent {
  using Kind = TaskEventKind;
  Kind kind;
  Millis time = 0;
  RequestId request = -1;  // -1 for charging events
  LocationId location = kNoLocation;
  double energy_j = 0;
  double load_kg = 0;      // after the event
  Millis penalty = 0;      // delivered: eq. 1
  bool operator==(const ExecutionEvent&) const = default;
};

// What the robot is doing at one instant; a travel segment runs between two named points.
struct Segment {
  enum class Kind { travel, charge, wait };
  Kind kind = Kind::wait;
  LocationId from = kNoLocation, to = kNoLocation;  // equal unless travelling
  Millis begin = 0, end = 0;
  double energy_begin_j = 0, energy_end_j = 0;
  double load_kg = 0;
  std::optional<StopKind> serves;  // a stop of `serves_request` is served when the segment ends
  RequestId serves_request = -1;
};

struct ExecutionOptions {
  // A free robot whose energy falls below this fraction of a full battery goes to the nearest
  // dock to charge (a busy one charges through the detours its plan contains).
  double idle_charge_below = 0.3;
  // Where a free robot waits for its next request: it drives there once free, if it arrives
  // above the charging threshold (hmr/waiting_places.hpp gives each robot one). kNoLocation:
  // where it is, as the paper's robots do.
  LocationId waiting_place = kNoLocation;
  // When the body has used more than planned, a plan may spend the planner's energy reserve down
  // to this share of a full battery beyond ME, never below: the leg to the dock costs more than
  // its estimate too (a plan that spent it all ran flat 0.9 m short of Dock3). 0: down to ME.
  double energy_floor = 0.0;
};


// Execution monitoring lets go of a late hard request only while a robot standing at its pickup
// now could still deliver it in time: this long, from pickup to drop-off at the fleet's top speed.
Millis quickest_delivery(const Fleet& fleet, const DistanceTable& map, const ServiceRequest& request);

class RobotExecution {
 public:
  RobotExecution(RobotId id, const RobotPlanner& planner, LocationId location, Millis now, double energy_j,
                 ExecutionOptions options = {});

  RobotId id() const { return id_; }
  const RobotPlanner& planner() const { return *planner_; }
  // Plans with `planner` from now on (its travel model learned anew; same class, map and
  // energy): what is left after the segment under way is re-timed, keeping every commitment.
  // `planner` must outlive this execution, or the next call.
  void use_planner(Millis now, const RobotPlanner& planner);

  // The inputs of a bid made at `now`: the plan may change only after the segment under way.
  struct PlanningView {
    RobotPlanState state;
    std::vector<ScheduledRequest> srl;
    std::vector<Stop> sequence;  // stops not yet served, in plan order, indexing `srl`
  };
  PlanningView planning_view(Millis now) const;
  // `view` without SRL entry `index`: what cancel() plans.
  static PlanningView without_entry(const PlanningView& view, std::size_t index);
  Bid bid(Millis now, const ServiceRequest& request, BidMethod method = BidMethod::fast,
          InsertionRule insertion = InsertionRule::anywhere) const;

  // Adopts a request it won with `bid` (computed from planning_view(now)). Throws when the bid
  // no longer fits, e.g. because the robot moved on since it was computed.
  void assign(Millis now, const ServiceRequest& request, const Bid& bid);
  // Drops a request not yet picked up; false if unknown or already on board.
  bool cancel(Millis now, RequestId request);

  // hmr-odta+'s move (docs/baselines.md): the bid for `request` once this robot gives up
  // `give_up`, an SRL entry not picked up, planned as cancel() plans without it; and what the
  // rest of its requests gain from losing it. None when it holds no such entry, or cancel()
  // could not re-plan without it.
  struct SwapBid {
    RequestId give_up = -1;
    Bid bid;                 // on the plan without give_up
    Millis saving = 0;       // total penalty of the plan now, less the plan without give_up
    // What the move adds to the fleet's penalty before give_up's new robot: at least this.
    Millis floor() const { return bid.marginal_penalty - saving; }
  };
  std::optional<SwapBid> bid_without(Millis now, const ServiceRequest& request, RequestId give_up,
                                     BidMethod method = BidMethod::fast) const;
  // Of the entries not picked up (less `keep`, which it may not give up), the feasible swap of
  // least floor, then the earlier in the SRL.
  std::optional<SwapBid> best_swap(Millis now, const ServiceRequest& request, BidMethod method = BidMethod::fast,
                                   const std::vector<RequestId>& keep = {}) const;
  // Takes `request` in place of `swap.give_up` (cancel, then assign with `swap.bid`).
  void swap(Millis now, const ServiceRequest& request, const SwapBid& swap);
  // A request held for a hand-over is planned but not picked up until it is handed over: a
  // wait serving its pickup does not end (advance_to, finish_waits), nor, in plan time, a leg.
  // (A body's arrival there is its agent's to hold back: see complete_front.) cancel() ends it.
  void hold_pickup(RequestId request, bool held);
  bool pickup_held(RequestId request) const { return held_pickups_.contains(request); }

  // Simulated time: moves time forward to `t`, returning every event up to and including `t`,
  // in order, each segment ending when its plan says.
  std::vector<ExecutionEvent> advance_to(Millis t);

  // Driven by a real (or simulated) body instead: the travel or charge segment at the front has
  // ended at `t` with `energy_j` in the battery, as the robot reports. Serves its stop, then
  // re-times the rest of the plan from that true state (delays may make a hard request late;
  // it is still delivered, with its penalty). Waits end by time: see finish_waits.
  std::vector<ExecutionEvent> complete_front(Millis t, double energy_j);
  // Ends the wait segments at the front whose end is ≤ `now` (serving their stops).
  std::vector<ExecutionEvent> finish_waits(Millis now);
  // Execution monitoring: the body says the travel or charge under way will end at `end` (> now),
  // later than planned (a jam, a slow leg, a queue for a slot). Re-times the rest of the plan
  // from there, keeping every commitment, so that bids and the times reported are true. False
  // when the front is not under way or `end` is no later than planned.
  bool delay_front(Millis now, Millis end);
  // The hard requests not yet picked up that the plan, as it now stands, delivers later than
  // their deadline (less the planner's hard margin) at the expected travel times, or `at_bound`
  // at the bound hard deadlines are accepted at: the ones to release while another robot may
  // still make them.
  std::vector<RequestId> late_hard_requests(Millis now, bool at_bound = false) const;
  // A hard request in the plan, on board or not, is delivered later than its deadline (less the
  // hard margin) at the bound: the promise it was accepted on no longer holds. Its legs are then
  // driven urgent, with the right of way (docs/model.md, "Urgent legs").
  bool hard_deadline_at_risk(Millis now) const;
  // Free and at rest, the body's battery is the truth: parked off a way or nudged aside by
  // traffic, a body spends energy no plan counted. Adopts it (and goes charging below the idle
  // threshold); ignored while anything is planned. True when the plan changed.
  bool observe_idle_battery(Millis now, double energy_j);
  // Free and at rest, the body's place is the truth too: an idle robot the world parked off a
  // way (docs/world.md, "Idle robots and the ways") may stand 20 m by the floor from the place
  // it last reached, nearer another. Plans and bids start from `nearest`, the named place
  // nearest the body along the floor, once the body has driven the `meters` back to it (at the
  // expected pace); ignored while anything is planned. True when the plans' start changed.
  bool observe_idle_place(Millis now, LocationId nearest, double meters);
  // The time a free robot needs to get back onto its place (0 unless parked off it).
  Millis off_place() const { return off_place_; }
  LocationId waiting_place() const { return options_.waiting_place; }

  Millis time() const { return time_; }
  RobotStatus status() const;
  // Where the robot is at the current time: a travel segment and how far along, or a place.
  const Segment* current_segment() const;
  LocationId location() const { return location_; }  // last place reached
  double energy_j() const { return energy_j_; }  // at the last place reached
  double energy_at(Millis t) const;             // interpolated along the segment under way
  double load_kg() const;
  const std::vector<ScheduledRequest>& srl() const { return srl_; }
  const std::vector<Segment>& plan() const { return plan_; }
  // Changes whenever the plan or its front segment changes: when to send the body a new command.
  std::uint64_t plan_version() const { return plan_version_; }
  // Time when everything planned is done (now when free).
  Millis plan_end() const { return plan_.empty() ? time_ : plan_.back().end; }

 private:
  void plan_without_reserve();  // without_reserve_ from planner_
  std::vector<RequestId> late_hard(const PlanningView& view, bool at_bound, bool on_board_too) const;
  // The plan from the place last reached, at `now` at the soonest, the segment under way included.
  PlanningView view_from_place(Millis now) const;
  // The plan for `view` with the energy reserve kept or spent, whichever is less late; none
  // when neither fits. Hard deadlines may be missed: a robot keeps its commitments.
  std::optional<Timeline> retimed(const PlanningView& view) const;
  std::size_t committed_segments(Millis now) const;
  void rebuild_or_throw(Millis now, PlanningView view);
  // Replaces the plan after the first `keep` segments with one for `view`.
  void rebuild(std::size_t keep, PlanningView view, bool hard_deadlines);
  void install(std::size_t keep, const PlanningView& view, const Timeline& timeline);
  std::vector<Stop> remaining_sequence() const;
  bool maybe_go_charging();
  bool maybe_go_waiting();  // to options_.waiting_place
  bool settle_when_free();  // charge, else go to wait: true when the plan changed
  bool held_back(const Segment& s) const {  // it serves a pickup held by hold_pickup
    return s.serves == StopKind::pickup && held_pickups_.contains(s.serves_request);
  }
  void charge_first(PlanningView view, std::vector<ExecutionEvent>& events);
  void deliver_here(std::vector<ExecutionEvent>& events);  // the requests on board for location_
  void announce_front(std::vector<ExecutionEvent>& events);
  void finish_segment(const Segment& s, std::vector<ExecutionEvent>& events);

  RobotId id_;
  const RobotPlanner* planner_;
  // planner_ without its energy reserve: the reserve is a margin on what a robot promises (its
  // bids); on the way, when the body's true battery makes the plan that keeps the reserve later
  // (a charge with requests on board), the plan spends it, down to ME.
  std::optional<RobotPlanner> without_reserve_;
  ExecutionOptions options_;
  LocationId location_;
  Millis time_;
  Millis off_place_ = 0;  // observe_idle_place: from where the body stands back to location_
  double energy_j_;
  std::vector<ScheduledRequest> srl_;  // not yet delivered
  std::set<RequestId> held_pickups_;
  std::vector<Segment> plan_;          // from the current time on; front() may be under way
  bool front_announced_ = false;       // charge_start of a charge segment at the front was reported
  std::uint64_t plan_version_ = 0;     // changes whenever the plan does
};

}  // namespace hmr
