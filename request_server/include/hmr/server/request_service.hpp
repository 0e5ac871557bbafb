// The request server's core, below HTTP and above the fleet link: accepts users' requests into
// the durable queue, offers them to the fleet, records what the fleet reports and keeps the
// trace. It is never the auctioneer: robots auction among themselves and tell it the outcome.
//
// Threads: any number of HTTP threads and the link's receiving threads call in at once. Changes
// are serialised by one lock held across "read the fleet clock, commit, write the trace line,
// tell the link", so ids follow arrival times, trace lines follow commits, and the link sees
// requests and cancels in commit order. Reads only take the store's lock.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/server/fleet_link.hpp"
#include "hmr/server/lifecycle.hpp"
#include "hmr/server/request_store.hpp"
#include "hmr/server/trace_file.hpp"

namespace hmr::server {

struct ServiceOptions {
  std::filesystem::path trace_file;  // JSON Lines copy of the trace; empty for none
  // Diagnostics (ignored fleet messages, trace file trouble); silent when empty.
  std::function<void(const std::string&)> log;
};

// A request as the API shows it: the body a user sent, plus id, arrival_time, status, robot,
// awarded_time, picked_up_time, delivered_time, cancelled_time, penalty_s, reason, submitted_by
// and link.
// Times in seconds, as users speak them.
nlohmann::json to_json(const StoredRequest& request);
std::string request_link(RequestId id);  // "/api/v1/requests/<id>"

class RequestService {
 public:
  // Everything passed must outlive the service. Throws std::runtime_error when the trace file
  // cannot be written.
  RequestService(const Fleet& fleet, const Map& map, RequestStore& store, FleetLink& link, ServiceOptions options = {});

  // Offers every pending and in-progress request to the fleet again; call once on startup.
  // Returns how many. Throws StoreError when one no longer fits the map or fleet.
  std::size_t republish_unresolved();

  // ---- users (the HTTP API) ----

  // Validates with hmr::parse_request at the fleet's current time, commits with the next id
  // (naming `submitted_by`, the caller's token name, when given), then publishes. Throws
  // ValidationError naming every failing field.
  //
  // With a client's Idempotency-Key: a retry of a body already committed under it returns that
  // request (`replayed`: no new row, no second auction); another body under it throws
  // IdempotencyConflict. Keys are the submitter's own: two devices may use the same one.
  struct Submission {
    StoredRequest request;
    bool replayed = false;
  };
  Submission submit(const nlohmann::json& body, const std::optional<std::string>& idempotency_key,
                    const std::optional<std::string>& submitted_by);
  StoredRequest submit(const nlohmann::json& body) { return submit(body, std::nullopt, std::nullopt).request; }
  std::optional<StoredRequest> find(RequestId id) const;
  // Every submitter's when `submitted_by` is empty.
  std::vector<StoredRequest> list(std::optional<RequestStatus> status, std::size_t limit, std::size_t offset,
                                  const std::optional<std::string>& submitted_by = std::nullopt) const;
  StatusCounts counts(const std::optional<std::string>& submitted_by = std::nullopt) const;

  struct CancelResult {
    enum class Outcome { unknown_request, cancelled, refused } outcome = Outcome::unknown_request;
    std::optional<StoredRequest> request;
    std::string refusal;  // refused: e.g. "already picked up by R1_0 at 12.000 s"
  };
  CancelResult cancel(RequestId id);

  std::vector<TraceEntry> trace(std::int64_t since, std::size_t limit) const;
  std::int64_t last_seq() const;
  // Robot id -> its last reported state (the JSON the link passed in).
  nlohmann::json robots() const;
  std::size_t robots_reporting() const;
  // The robots whose state changed after `version` (every robot for 0), and the version now:
  // an event stream sends only what moved since its last tick.
  struct RobotChanges {
    nlohmann::json robots = nlohmann::json::object();  // robot id -> state, as robots()
    std::uint64_t version = 0;
  };
  RobotChanges robots_since(std::uint64_t version) const;
  // The queue in numbers (/metrics).
  std::vector<RequestStore::Tally> tally() const { return store_.tally(); }
  RequestStore::Distribution distribution(RequestStore::Measure m, const std::vector<Millis>& bounds) const {
    return store_.distribution(m, bounds);
  }
  // Robots alive, and of those the ones that see at least as many alive (fleet_seen): who runs
  // an auction is decided on each robot's own view, so the fleet is ready for requests once
  // every robot sees all of it (/healthz; hmr_load --wait-robots waits for it).
  struct FleetView {
    std::size_t alive = 0;
    std::size_t seeing_all = 0;
  };
  FleetView fleet_view() const;
  Millis now() const { return link_.now(); }
  double real_time_factor() const { return link_.real_time_factor(); }

  const Fleet& fleet() const { return fleet_; }
  const Map& map() const { return map_; }

  // ---- the fleet (called by the link when its messages arrive) ----
  // Each returns true when it changed something, false when it was repeated, late, about an
  // unknown request or robot, or contradicts what is known (logged).

  // hmr_msg::Award, state ASSIGNED, of auction round `round` (later rounds supersede earlier ones),
  // written by `auctioneer` when known (of one round, the earlier in algorithm 2's succession wins).
  bool on_awarded(RequestId id, RobotId robot, Millis t, unsigned round = 0,
                  std::optional<RobotId> auctioneer = std::nullopt);
  // hmr_msg::Award, state REJECTED; `reason` as to_string(Infeasibility), e.g. "hard deadline missed".
  bool on_rejected(RequestId id, const std::string& reason, Millis t, unsigned round = 0);
  // hmr_msg::TaskEvent: picked_up, delivered and dropped change the request (a dropped one is
  // published again); charge_start and charge_end are traced only; robot_failed (a robot whose
  // battery ran flat away from a charge, or that is stuck) is traced, and what it has on board is rejected as lost
  // with it (a delivery from it later still completes the request).
  bool on_task_event(const TaskEvent& event);
  // hmr_msg::RobotState as JSON, at least {"robot": "R0_3", ...}; a "time_ms" older than the
  // one held is ignored (states may arrive out of order). "alive": false after the robot was
  // alive means its process is gone: traced `robot_failed` (at its last known place, energy and
  // load), and what it had on board is rejected, as nobody can deliver it.
  bool on_robot_state(const nlohmann::json& state);

 private:
  // Applies a fleet-side change to one request under the change lock; true when applied.
  bool change(RequestId id, const char* what, const RequestStore::Change& rule);
  void append_trace(const TraceEntry& entry);
  // Traces `robot_failed` at time t and rejects what `robot` had on board; false if heard before.
  // `why` for the log.
  bool robot_failed(RobotId robot, Millis t, const TraceRecord& last, const std::string& why);
  void resolved(const StoredRequest& request);
  void log(const std::string& message) const;

  const Fleet& fleet_;
  const Map& map_;
  RequestStore& store_;
  FleetLink& link_;
  ServiceOptions options_;
  TraceFile trace_file_;

  std::mutex change_mutex_;
  mutable std::mutex robots_mutex_;
  // Each robot's last state, and the value of robots_version_ when it last changed.
  struct HeldState {
    nlohmann::json state;
    std::uint64_t version = 0;
  };
  std::map<std::string, HeldState> robots_;
  std::uint64_t robots_version_ = 0;
};

}  // namespace hmr::server
