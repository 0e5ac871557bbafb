#include "hmr/server/lifecycle.hpp"

#include <algorithm>
#include <cstdio>

namespace hmr::server {

const char* to_string(RequestStatus status) {
  switch (status) {
    case RequestStatus::pending: return "pending";
    case RequestStatus::in_progress: return "in_progress";
    case RequestStatus::completed: return "completed";
    case RequestStatus::rejected: return "rejected";
    case RequestStatus::cancelled: return "cancelled";
  }
  return "?";
}

std::optional<RequestStatus> parse_status(std::string_view text) {
  for (const RequestStatus s : kStatuses)
    if (text == to_string(s)) return s;
  return std::nullopt;
}

bool about_request(TaskEvent::Kind kind) {
  return kind == TaskEvent::Kind::picked_up || kind == TaskEvent::Kind::delivered || kind == TaskEvent::Kind::dropped;
}

namespace lifecycle {
namespace {

TraceRecord record_of(const TaskEvent& e) {
  TraceRecord r;
  r.t = e.t;
  r.event = to_string(e.kind);
  if (e.request >= 0) r.request = e.request;
  r.robot = e.robot;
  if (!e.location.empty()) r.location = e.location;
  r.energy_j = e.energy_j;
  r.load_kg = e.load_kg;
  if (e.kind == TaskEvent::Kind::delivered) r.penalty = e.penalty;
  return r;
}

// The robot may act on the request: it holds it, or nobody is known to (its award message can
// arrive after its first task event, they travel on different topics).
bool may_act(const RequestState& s, RobotId robot) { return !s.robot || *s.robot == robot; }

std::string seconds(Millis t) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3f s", millis_to_seconds(t));
  return text;
}

}  // namespace

std::optional<Transition> award(const RequestState& s, RequestId id, RobotId robot, Millis t, unsigned round,
                                std::optional<std::int64_t> rank) {
  RequestState next = s;
  next.round = std::max(s.round, round);
  TraceRecord r{t, "awarded", id, robot, {}, {}, {}, {}, {}};
  // Of one round, times order the outcomes (a drop reopens the request within its round's
  // bookkeeping here); of different rounds, the later round wins, whenever it is heard.
  const bool stale = round < s.round || (round == s.round && t < s.fleet_time);
  if (s.status == RequestStatus::pending) {
    if (stale) return std::nullopt;  // an auction round a later drop or round superseded
  } else if (s.status == RequestStatus::in_progress) {
    if (s.robot == robot) {
      // A pickup reported before its award: fill in the award; otherwise a repeat.
      if (s.awarded) return std::nullopt;
      next.awarded = t;
      next.fleet_time = std::max(s.fleet_time, t);
      return Transition{next, r};
    }
    // Two auctioneers of one round: the earlier in the succession wins, whichever was heard
    // first and whatever the times (the robots let go of the other's award alike).
    if (round == s.round && rank && s.award_rank && *rank != *s.award_rank) {
      if (*rank > *s.award_rank) return std::nullopt;
    } else if (stale) {
      return std::nullopt;  // else the fleet moved it to another robot (e.g. the holder failed)
    }
    r.event = "reassigned";
  } else if (s.status == RequestStatus::completed && s.robot == robot && !s.awarded) {
    // Replayed after a restart, the delivery came before its award: fill in the award only.
    next.awarded = t;
    return Transition{next, r};
  } else {
    return std::nullopt;  // resolved: a late award changes nothing
  }
  next.status = RequestStatus::in_progress;
  next.robot = robot;
  next.awarded = t;
  next.picked_up.reset();
  next.fleet_time = t;
  next.award_rank = rank;
  return Transition{next, r};
}

std::optional<Transition> reject(const RequestState& s, RequestId id, const std::string& reason, Millis t,
                                 unsigned round) {
  // In progress but not picked up: the fleet re-auctioned it (a drop we did not hear of) and
  // nobody can take it now. Once on board, only the holder's events count.
  const bool open = s.status == RequestStatus::pending || (s.status == RequestStatus::in_progress && !s.picked_up);
  if (!open || round < s.round || (round == s.round && t < s.fleet_time)) return std::nullopt;
  RequestState next = s;
  next.round = round;
  next.status = RequestStatus::rejected;
  next.robot.reset();
  next.reason = reason;
  next.fleet_time = t;
  return Transition{next, {t, "rejected", id, {}, {}, {}, {}, {}, reason}};
}

std::optional<Transition> lost_with(const RequestState& s, RequestId id, RobotId robot, Millis t) {
  if (s.status != RequestStatus::in_progress || s.robot != robot || !s.picked_up) return std::nullopt;
  RequestState next = s;
  next.status = RequestStatus::rejected;
  next.reason = "robot " + robot.str() + " failed with it on board";
  next.fleet_time = std::max(s.fleet_time, t);
  return Transition{next, {t, "rejected", id, robot, {}, {}, {}, {}, next.reason}};
}

std::optional<Transition> task_event(const RequestState& s, const TaskEvent& e) {
  if (!about_request(e.kind) || e.request < 0) return std::nullopt;
  RequestState next = s;
  const TraceRecord r = record_of(e);
  switch (e.kind) {
    case TaskEvent::Kind::picked_up:
      if (s.picked_up || !may_act(s, e.robot)) return std::nullopt;
      if (s.status == RequestStatus::pending) {
        if (e.t < s.fleet_time) return std::nullopt;
        next.status = RequestStatus::in_progress;  // its award is still on the way
      } else if (s.status != RequestStatus::in_progress && s.status != RequestStatus::cancelled) {
        return std::nullopt;
      }
      // A cancelled request stays cancelled; the pickup is recorded because a delivery may follow.
      next.robot = e.robot;
      next.picked_up = e.t;
      return Transition{next, r};

    case TaskEvent::Kind::delivered: {
      if (!may_act(s, e.robot)) return std::nullopt;
      if (s.status == RequestStatus::pending && e.t < s.fleet_time) return std::nullopt;
      // Cancelled: the robot had it on board before the cancel reached it, so it was delivered
      // anyway. Rejected as lost with its robot (lost_with): the robot was cut off, not gone (a
      // network partition), and delivered it meanwhile. The delivery is what happened, so it
      // wins; cancelled_time and the loss stay in the trace.
      const bool lost_with_it = s.status == RequestStatus::rejected && s.picked_up && s.robot == e.robot;
      if (s.status != RequestStatus::pending && s.status != RequestStatus::in_progress &&
          s.status != RequestStatus::cancelled && !lost_with_it)
        return std::nullopt;
      if (lost_with_it) next.reason.reset();
      next.status = RequestStatus::completed;
      next.robot = e.robot;
      next.delivered = e.t;
      next.penalty = e.penalty;
      return Transition{next, r};
    }

    case TaskEvent::Kind::dropped:
      // The robot let it go: back in the queue, to be offered again.
      if (s.status != RequestStatus::in_progress || s.robot != e.robot || e.t < s.fleet_time) return std::nullopt;
      next.status = RequestStatus::pending;
      next.robot.reset();
      next.awarded.reset();
      next.picked_up.reset();
      next.fleet_time = e.t;
      return Transition{next, r};

    default:
      return std::nullopt;
  }
}

CancelDecision cancel(const RequestState& s, RequestId id, Millis t) {
  switch (s.status) {
    case RequestStatus::pending:
    case RequestStatus::in_progress: {
      if (s.picked_up)
        return {std::nullopt, "already picked up by " + (s.robot ? s.robot->str() : std::string("a robot")) + " at " +
                                  seconds(*s.picked_up)};
      RequestState next = s;
      next.status = RequestStatus::cancelled;
      next.cancelled = t;
      return {Transition{next, {t, "cancelled", id, s.robot, {}, {}, {}, {}, {}}}, {}};
    }
    case RequestStatus::completed: return {std::nullopt, "already completed"};
    case RequestStatus::rejected: return {std::nullopt, "already rejected"};
    case RequestStatus::cancelled: return {std::nullopt, "already cancelled"};
  }
  return {std::nullopt, "unknown status"};
}

}  // namespace lifecycle
}  // namespace hmr::server
