// The lifecycle of a request as the server records it, and the rules that move it from what the
// fleet reports. Pure functions of (state, event): no database, clock or threads, so every rule
// is tested on its own and the store applies them inside one transaction.
//
//   pending --awarded--> in_progress --delivered--> completed
//      |  ^                  |  |
//      |  +-----dropped------+  +--picked_up (stays in_progress)
//      +--rejected--> rejected
//   pending / in_progress not yet picked up --user cancel--> cancelled
//
// Every rule answers "nothing changes" (std::nullopt) to a repeated, late or contradicting
// event, so replaying the fleet's messages after a restart is harmless. The store also refuses
// a trace record it already holds (same event, request, robot and time), which covers the one
// case state alone cannot: an award replayed after the request was dropped and is pending again.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "hmr/execution.hpp"
#include "hmr/fleet.hpp"
#include "hmr/request.hpp"
#include "hmr/time.hpp"
#include "hmr/trace.hpp"

namespace hmr::server {

enum class RequestStatus : std::uint8_t { pending, in_progress, completed, rejected, cancelled };
inline constexpr std::array<RequestStatus, 5> kStatuses = {RequestStatus::pending, RequestStatus::in_progress,
                                                           RequestStatus::completed, RequestStatus::rejected,
                                                           RequestStatus::cancelled};
const char* to_string(RequestStatus status);
std::optional<RequestStatus> parse_status(std::string_view text);
// Pending or in progress: the fleet must still be offered it (re-published after a restart).
inline bool unresolved(RequestStatus s) { return s == RequestStatus::pending || s == RequestStatus::in_progress; }

// The mutable part of a request's record.
struct RequestState {
  RequestStatus status = RequestStatus::pending;
  std::optional<RobotId> robot;  // the robot holding it (kept after a cancel: it may still deliver)
  std::optional<Millis> awarded, picked_up, delivered, cancelled;
  std::optional<Millis> penalty;      // delivered: eq. 1
  std::optional<std::string> reason;  // rejected: why no robot could take it
  // Time of the latest fleet-side change (award, rejection, drop): an award, rejection or drop
  // stamped earlier is stale, e.g. an award of a round that a drop has since superseded.
  Millis fleet_time = 0;
  // Auction round of the outcome applied: an award or rejection of an earlier round is stale (a
  // winner that accepted an offer after its auctioneer had moved on), whatever its time.
  unsigned round = 0;
  // Place of the auctioneer of the award applied in algorithm 2's succession for the request:
  // two auctioneers that raced in one round (views of liveness differing for a moment) both
  // award it, and the one earlier in the succession wins, as the robots themselves decide
  // (AgentCore). Unknown for awards recorded before it was kept.
  std::optional<std::int64_t> award_rank;
  bool operator==(const RequestState&) const = default;
};

// What a robot reports; mirrors hmr_msg::TaskEvent of idl/hmr_fleet.idl.
struct TaskEvent {
  using Kind = TaskEventKind;  // its names are the trace's events (to_string)
  Kind kind = Kind::picked_up;
  RobotId robot;
  RequestId request = -1;  // -1 for charging and failure events
  Millis t = 0;
  std::string location;  // named map location, empty when not known
  std::optional<double> energy_j, load_kg;
  Millis penalty = 0;  // delivered: eq. 1
};
// picked_up, delivered and dropped change a request; the others are traced only.
bool about_request(TaskEvent::Kind kind);

// A change to record: the request's new state and its trace line.
struct Transition {
  RequestState next;
  TraceRecord record;
};

namespace lifecycle {

// The fleet assigned the request to `robot` in auction round `round` (hmr_msg::Award, ASSIGNED),
// by the auctioneer at `rank` in the request's succession when known.
std::optional<Transition> award(const RequestState& s, RequestId id, RobotId robot, Millis t, unsigned round = 0,
                                std::optional<std::int64_t> rank = std::nullopt);
// No robot can take it (hmr_msg::Award, REJECTED), decided in round `round`.
std::optional<Transition> reject(const RequestState& s, RequestId id, const std::string& reason, Millis t,
                                 unsigned round = 0);
// picked_up, delivered or dropped; std::nullopt for the robot-only kinds.
std::optional<Transition> task_event(const RequestState& s, const TaskEvent& e);
// `robot` failed (its process gone) at `t` with the request on board: nobody can deliver it.
// What it held and had not picked up the fleet auctions again (traced `reassigned`). Should the
// robot deliver it after all (it was cut off by a network partition, not gone), task_event
// makes the request completed.
std::optional<Transition> lost_with(const RequestState& s, RequestId id, RobotId robot, Millis t);

// A user's cancel: allowed while pending, or in progress and not yet picked up.
struct CancelDecision {
  std::optional<Transition> transition;  // set when allowed
  std::string refusal;                   // otherwise why not, e.g. "already picked up by R1_0"
};
CancelDecision cancel(const RequestState& s, RequestId id, Millis t);

}  // namespace lifecycle
}  // namespace hmr::server
