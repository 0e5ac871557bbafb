#include "hmr/server/request_service.hpp"

#include <algorithm>

#include "hmr/auction.hpp"
#include "hmr/validation.hpp"

namespace hmr::server {

using nlohmann::json;

std::string request_link(RequestId id) { return "/api/v1/requests/" + std::to_string(id); }

json to_json(const StoredRequest& stored) {
  const ServiceRequest& r = stored.request;
  const RequestState& s = stored.state;
  auto time = [](const std::optional<Millis>& t) { return t ? json(millis_to_seconds(*t)) : json(nullptr); };
  return {{"id", r.id},
          {"pickup", stored.pickup},
          {"dropoff", stored.dropoff},
          {"type", stored.type},
          {"demand_kg", r.demand_kg},
          {"arrival_time", millis_to_seconds(r.arrival)},
          {"earliest_time", millis_to_seconds(r.earliest)},
          {"deadline", millis_to_seconds(r.deadline)},
          {"constraint", to_string(r.constraint)},
          {"priority", to_string(r.priority)},
          {"status", to_string(s.status)},
          {"robot", s.robot ? json(s.robot->str()) : json(nullptr)},
          {"awarded_time", time(s.awarded)},
          {"picked_up_time", time(s.picked_up)},
          {"delivered_time", time(s.delivered)},
          {"cancelled_time", time(s.cancelled)},
          {"penalty_s", time(s.penalty)},
          {"reason", s.reason ? json(*s.reason) : json(nullptr)},
          {"submitted_by", stored.submitted_by ? json(*stored.submitted_by) : json(nullptr)},
          {"link", request_link(r.id)}};
}

RequestService::RequestService(const Fleet& fleet, const Map& map, RequestStore& store, FleetLink& link,
                               ServiceOptions options)
    : fleet_(fleet), map_(map), store_(store), link_(link), options_(std::move(options)) {
  if (!options_.trace_file.empty()) trace_file_ = TraceFile(options_.trace_file, store_);
}

void RequestService::log(const std::string& message) const {
  if (options_.log) options_.log(message);
}

void RequestService::append_trace(const TraceEntry& entry) {
  // The database already holds the line; a file that cannot be written must not turn a
  // committed change into an error (the file catches up on the next start).
  try {
    trace_file_.append(entry);
  } catch (const std::exception& e) {
    log(e.what());
  }
}

std::size_t RequestService::republish_unresolved() {
  const std::lock_guard lock(change_mutex_);
  const auto requests = store_.unresolved();
  for (const StoredRequest& r : requests) link_.publish_request(r.request);
  return requests.size();
}

RequestService::Submission RequestService::submit(const json& body, const std::optional<std::string>& idempotency_key,
                                                  const std::optional<std::string>& submitted_by) {
  const std::lock_guard lock(change_mutex_);
  // The clock is read under the lock, so ids (given at commit) follow arrival times.
  const ServiceRequest request = parse_request(body, 0, link_.now(), fleet_, map_.distances());
  std::optional<RequestStore::IdempotencyKey> key;
  // Scoped by submitter (a space separates: keys hold only visible characters); the body with
  // its keys sorted is canonical.
  if (idempotency_key)
    key = RequestStore::IdempotencyKey{(submitted_by ? *submitted_by + " " : std::string()) + *idempotency_key,
                                       body.dump()};
  RequestStore::Added added = store_.add(request, submitted_by, key);
  if (added.replayed) return {std::move(added.request), true};
  append_trace(added.received);
  link_.announce_request(added.request.request);
  return {std::move(added.request), false};
}

std::optional<StoredRequest> RequestService::find(RequestId id) const { return store_.get(id); }

std::vector<StoredRequest> RequestService::list(std::optional<RequestStatus> status, std::size_t limit,
                                                std::size_t offset, const std::optional<std::string>& submitted_by) const {
  return store_.list(status, limit, offset, submitted_by);
}

StatusCounts RequestService::counts(const std::optional<std::string>& submitted_by) const {
  return store_.counts(submitted_by);
}

RequestService::CancelResult RequestService::cancel(RequestId id) {
  const std::lock_guard lock(change_mutex_);
  const Millis t = link_.now();
  std::string refusal;
  const auto result = store_.update(id, [&](const StoredRequest& r) {
    lifecycle::CancelDecision d = lifecycle::cancel(r.state, id, t);
    refusal = std::move(d.refusal);
    return d.transition;
  });
  CancelResult out;
  out.request = result.request;
  switch (result.outcome) {
    case RequestStore::Outcome::unknown_request: out.outcome = CancelResult::Outcome::unknown_request; break;
    case RequestStore::Outcome::unchanged:
      out.outcome = CancelResult::Outcome::refused;
      out.refusal = refusal.empty() ? "already cancelled" : refusal;  // empty: the same cancel, traced already
      break;
    case RequestStore::Outcome::applied:
      out.outcome = CancelResult::Outcome::cancelled;
      append_trace(*result.entry);
      link_.publish_cancel(id, t);
      link_.retract(id);
      break;
  }
  return out;
}

std::vector<TraceEntry> RequestService::trace(std::int64_t since, std::size_t limit) const {
  return store_.trace(since, limit);
}

std::int64_t RequestService::last_seq() const { return store_.last_seq(); }

json RequestService::robots() const {
  const std::lock_guard lock(robots_mutex_);
  json out = json::object();
  for (const auto& [id, held] : robots_) out[id] = held.state;
  return out;
}

RequestService::RobotChanges RequestService::robots_since(std::uint64_t version) const {
  const std::lock_guard lock(robots_mutex_);
  RobotChanges out;
  out.version = robots_version_;
  for (const auto& [id, held] : robots_)
    if (held.version > version) out.robots[id] = held.state;
  return out;
}

std::size_t RequestService::robots_reporting() const {
  const std::lock_guard lock(robots_mutex_);
  return robots_.size();
}

RequestService::FleetView RequestService::fleet_view() const {
  const std::lock_guard lock(robots_mutex_);
  FleetView view;
  for (const auto& [id, held] : robots_) view.alive += held.state.value("alive", false);
  for (const auto& [id, held] : robots_)
    if (held.state.value("alive", false) && held.state.value("fleet_seen", std::size_t{0}) >= view.alive)
      ++view.seeing_all;
  return view;
}

bool RequestService::change(RequestId id, const char* what, const RequestStore::Change& rule) {
  const std::lock_guard lock(change_mutex_);
  const auto result = store_.update(id, rule);
  switch (result.outcome) {
    case RequestStore::Outcome::unknown_request:
      log(std::string(what) + " for unknown request " + std::to_string(id) + ": ignored");
      return false;
    case RequestStore::Outcome::unchanged:
      return false;  // repeated or late: the normal case after a replay, not worth a log line
    case RequestStore::Outcome::applied:
      break;
  }
  append_trace(*result.entry);
  const StoredRequest& now = *result.request;
  if (now.state.status == RequestStatus::pending)
    link_.publish_request(now.request);  // dropped: back in the queue, offer it again
  else if (!unresolved(now.state.status))
    link_.retract(id);  // a repeat (a pickup or delivery after a cancel) is harmless
  return true;
}

bool RequestService::on_awarded(RequestId id, RobotId robot, Millis t, unsigned round,
                                std::optional<RobotId> auctioneer) {
  if (!fleet_.contains(robot)) {
    log("award of request " + std::to_string(id) + " to unknown robot " + robot.str() + ": ignored");
    return false;
  }
  std::optional<std::int64_t> rank;
  if (auctioneer) {
    const std::vector<RobotId> order = auctioneer_succession(id, fleet_);
    const auto at = std::find(order.begin(), order.end(), *auctioneer);
    if (at != order.end()) rank = at - order.begin();
  }
  return change(id, "award", [&](const StoredRequest& r) -> std::optional<Transition> {
    // No robot whose class does not serve the type bids for it: such an award is nobody's.
    if (!fleet_.robot_class(robot.cls).serves(r.request.type)) {
      log("award of request " + std::to_string(id) + " (" + r.type + ") to " + robot.str() +
          ", whose class does not serve it: ignored");
      return std::nullopt;
    }
    return lifecycle::award(r.state, id, robot, t, round, rank);
  });
}

bool RequestService::on_rejected(RequestId id, const std::string& reason, Millis t, unsigned round) {
  return change(id, "rejection",
                [&](const StoredRequest& r) { return lifecycle::reject(r.state, id, reason, t, round); });
}

bool RequestService::on_task_event(const TaskEvent& e) {
  if (!fleet_.contains(e.robot)) {
    log(std::string(to_string(e.kind)) + " from unknown robot " + e.robot.str() + ": ignored");
    return false;
  }
  if (about_request(e.kind))
    return change(e.request, to_string(e.kind), [&](const StoredRequest& r) { return lifecycle::task_event(r.state, e); });
  TraceRecord r;
  r.t = e.t;
  r.event = to_string(e.kind);
  r.robot = e.robot;
  if (!e.location.empty()) r.location = e.location;
  r.energy_j = e.energy_j;
  r.load_kg = e.load_kg;
  if (e.kind == TaskEvent::Kind::robot_failed) {
    return robot_failed(e.robot, e.t, r, "reported itself failed (battery flat, or stuck)");
  }
  // Charging: trace only.
  const std::lock_guard lock(change_mutex_);
  const auto entry = store_.record(r);
  if (!entry) return false;
  append_trace(*entry);
  return true;
}

bool RequestService::on_robot_state(const json& state) {
  if (!state.is_object() || !state.contains("robot") || !state["robot"].is_string()) {
    log("robot state without a \"robot\" id: ignored");
    return false;
  }
  const std::string name = state["robot"].get<std::string>();
  const auto id = RobotId::parse(name);
  if (!id || !fleet_.contains(*id)) {
    log("state of unknown robot " + name + ": ignored");
    return false;
  }
  json failed_state;  // set when this state says a live robot is gone
  {
    const std::lock_guard lock(robots_mutex_);
    auto& [held, version] = robots_[name];
    auto time_of = [](const json& j) {
      const auto it = j.find("time_s");
      return it != j.end() && it->is_number() ? std::optional<double>(it->get<double>()) : std::nullopt;
    };
    if (!held.is_null()) {
      const auto before = time_of(held), after = time_of(state);
      if (before && after && *after < *before) return false;
    }
    const bool was_alive = held.is_object() && held.value("alive", false);
    // Merged, so that "alive": false (its process gone) keeps the robot's last known state.
    if (held.is_null()) held = state;
    else held.update(state);
    version = ++robots_version_;
    if (was_alive && !held.value("alive", true)) failed_state = held;
  }
  if (!failed_state.is_null()) {  // outside the robots lock
    TraceRecord last;
    last.robot = *id;
    if (const auto it = failed_state.find("location"); it != failed_state.end() && it->is_string() && !it->get<std::string>().empty())
      last.location = it->get<std::string>();
    if (const auto it = failed_state.find("energy_j"); it != failed_state.end() && it->is_number()) last.energy_j = it->get<double>();
    if (const auto it = failed_state.find("load_kg"); it != failed_state.end() && it->is_number()) last.load_kg = it->get<double>();
    robot_failed(*id, link_.now(), last, "is gone (liveliness lost)");
  }
  return true;
}

bool RequestService::robot_failed(RobotId robot, Millis t, const TraceRecord& last, const std::string& why) {
  std::vector<RequestId> on_board;
  {
    const std::lock_guard lock(change_mutex_);
    TraceRecord r = last;
    r.t = t;
    r.event = "robot_failed";
    r.robot = robot;
    const auto entry = store_.record(r);
    if (!entry) return false;  // heard before
    append_trace(*entry);
    for (const StoredRequest& s : store_.unresolved())
      if (s.state.robot == robot && s.state.picked_up) on_board.push_back(s.request.id);
  }
  log("robot " + robot.str() + " " + why + ": " + std::to_string(on_board.size()) +
      " request(s) on board lost with it; the fleet auctions what it had not picked up");
  for (RequestId id : on_board)
    change(id, "loss", [&](const StoredRequest& s) { return lifecycle::lost_with(s.state, id, robot, t); });
  return true;
}

}  // namespace hmr::server
