// The durable global queue: one SQLite file holding every request the server accepted, its
// lifecycle state and the lifecycle trace. A 201 is sent only after add() returned, so the
// request is on disk: WAL journal with synchronous=FULL, i.e. the WAL is fsynced at every
// commit (NORMAL would only be safe against a crash of the process, not of the machine).
//
// Thread-safe: one connection, guarded by a mutex. Every operation is one short transaction, so
// sharing one connection costs nothing next to the fsync, and it keeps "next id" and "next
// trace record" trivially consistent.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "hmr/distance_table.hpp"
#include "hmr/fleet.hpp"
#include "hmr/request.hpp"
#include "hmr/server/lifecycle.hpp"
#include "hmr/trace.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace hmr::server {

// Anything wrong with the database. The message names the file and what was being done.
class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A submission under an Idempotency-Key whose request was committed with another body.
class IdempotencyConflict : public std::runtime_error {
 public:
  IdempotencyConflict(RequestId first, const std::string& what) : std::runtime_error(what), request(first) {}
  RequestId request;  // the one the key was first used for
};

struct StoredRequest {
  ServiceRequest request;             // location and type ids resolved against the server's map and fleet
  std::string pickup, dropoff, type;  // the names as given: the record stays readable whatever the map
  RequestState state;
  std::optional<std::string> submitted_by;  // the name of the token it came with; none when unauthenticated
};

// One line of the trace with its position: `seq` counts from 1, in commit order.
struct TraceEntry {
  std::int64_t seq = 0;
  TraceRecord record;
};

struct StatusCounts {
  std::size_t by_status[kStatuses.size()] = {};
  std::size_t total() const;
  std::size_t of(RequestStatus s) const { return by_status[static_cast<std::size_t>(s)]; }
};

class RequestStore {
 public:
  // Opens (creating if needed) and checks the database. `fleet` and `map` resolve names to ids
  // when reading and must outlive the store. Throws StoreError, e.g. when the file is not a
  // database, was written by a newer schema, or another process has it open (an exclusive
  // advisory lock on the file refuses a second server on the same queue).
  RequestStore(const std::filesystem::path& file, const Fleet& fleet, const DistanceTable& map);
  ~RequestStore();
  RequestStore(const RequestStore&) = delete;
  RequestStore& operator=(const RequestStore&) = delete;

  const std::filesystem::path& file() const { return file_; }

  // Stores a validated request (its id is ignored) with the next id and its `received` trace
  // line, in one transaction. Ids are 1, 2, 3, ... and never reused, across restarts and even if
  // rows are deleted by hand (AUTOINCREMENT keeps the highest id ever given).
  //
  // With `key` (a client's Idempotency-Key and its request body, canonical JSON), the key is
  // committed with the request, in the same transaction: a retry, even one after a crash between
  // the commit and the 201, finds it. A key already committed adds nothing: with the same body it
  // returns that request (`replayed`, `received` left empty); with another body it throws
  // IdempotencyConflict.
  struct IdempotencyKey {
    std::string key;
    std::string body;
  };
  struct Added {
    StoredRequest request;
    TraceEntry received;
    bool replayed = false;
  };
  Added add(const ServiceRequest& request, const std::optional<std::string>& submitted_by = std::nullopt,
            const std::optional<IdempotencyKey>& key = std::nullopt);

  std::optional<StoredRequest> get(RequestId id) const;
  // In id order; all statuses when `status` is empty, every submitter's when `submitted_by` is.
  std::vector<StoredRequest> list(std::optional<RequestStatus> status, std::size_t limit, std::size_t offset,
                                  const std::optional<std::string>& submitted_by = std::nullopt) const;
  // Pending and in progress, in id order: what must be offered to the fleet again after a
  // restart. Throws StoreError when one names a location or type the map or fleet lacks.
  std::vector<StoredRequest> unresolved() const;
  StatusCounts counts(const std::optional<std::string>& submitted_by = std::nullopt) const;

  // The whole queue in numbers, for /metrics: one GROUP BY, not a row per request.
  // Requests by status and type; `reason` is set for rejected ones (one group per reason).
  struct Tally {
    RequestStatus status = RequestStatus::pending;
    std::string type;
    std::optional<std::string> reason;
    std::size_t count = 0;
  };
  std::vector<Tally> tally() const;
  // How the requests measured by `measure` fall over `upper_bounds` (ascending, ms): counts[i]
  // of those <= upper_bounds[i] and above the bound before, counts.back() above the last;
  // `sum` of all. allocation_latency: awarded - arrival, of every request ever awarded;
  // lateness_hard and lateness_soft: max(0, delivered - deadline), of completed requests.
  enum class Measure { allocation_latency, lateness_hard, lateness_soft };
  struct Distribution {
    std::vector<std::size_t> counts;
    Millis sum = 0;
  };
  Distribution distribution(Measure measure, const std::vector<Millis>& upper_bounds) const;

  // Reads a request, asks `change` for a transition and commits it with its trace line, in one
  // transaction. Nothing is written when `change` returns std::nullopt or the trace already
  // holds the same record (event, request, robot, time): a replayed message is not traced twice.
  enum class Outcome { unknown_request, unchanged, applied };
  struct UpdateResult {
    Outcome outcome = Outcome::unknown_request;
    std::optional<StoredRequest> request;  // after the update (before, when unchanged)
    std::optional<TraceEntry> entry;       // applied: the committed trace line
  };
  using Change = std::function<std::optional<Transition>(const StoredRequest&)>;
  UpdateResult update(RequestId id, const Change& change);

  // A trace line about no request's state (charging, failures). std::nullopt if already held.
  std::optional<TraceEntry> record(const TraceRecord& record);
  // Lines with seq > since, at most `limit`, in order.
  std::vector<TraceEntry> trace(std::int64_t since, std::size_t limit) const;
  std::int64_t last_seq() const;
  // The latest time on record (0 when empty): a clock restarted from here never runs backwards.
  Millis last_time() const;

 private:
  struct Statements;

  StoredRequest read_request(sqlite3_stmt* row) const;
  std::optional<TraceEntry> insert_event(const TraceRecord& record);
  void exec(const char* sql, const char* what);
  void migrate();

  std::filesystem::path file_;
  const Fleet& fleet_;
  const DistanceTable& map_;
  int lock_fd_ = -1;
  sqlite3* db_ = nullptr;
  std::unique_ptr<Statements> st_;
  mutable std::mutex mutex_;
};

}  // namespace hmr::server
