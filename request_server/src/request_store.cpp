#include "hmr/server/request_store.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <functional>
#include <numeric>

#include "sqlite_statement.hpp"

namespace hmr::server {

using sqlite::opt_int;
using sqlite::opt_real;
using sqlite::opt_text;
using sqlite::Statement;
using sqlite::text;
using sqlite::Transaction;

std::size_t StatusCounts::total() const {
  return std::accumulate(std::begin(by_status), std::end(by_status), std::size_t{0});
}

namespace {

constexpr int kSchemaVersion = 6;

// Idempotency keys (schema 4): each names the request it was first used for and the body it came
// with, so that a retry of that body returns the request and another body is refused.
constexpr const char* kIdempotencyKeys = R"sql(
CREATE TABLE idempotency_keys (
  key     TEXT    PRIMARY KEY,
  request INTEGER NOT NULL REFERENCES requests (id),
  body    TEXT    NOT NULL
);
)sql";

// A request's priority (schema 6), one column definition for a new database and a migrated one:
// rows from before priorities are routine, as they were served.
#define HMR_PRIORITY_COLUMN "priority TEXT NOT NULL DEFAULT 'routine' CHECK (priority IN ('routine', 'urgent', 'stat'))"

// Schema 6 (1 had no auction_round, 2 no award_rank, 3 no idempotency keys, 4 no submitted_by,
// 5 no priority; migrate() adds them). Times are simulation milliseconds, as everywhere in the code; the API converts.
constexpr const char* kSchema = R"sql(
CREATE TABLE requests (
  id              INTEGER PRIMARY KEY AUTOINCREMENT,
  pickup          TEXT    NOT NULL,
  dropoff         TEXT    NOT NULL,
  type            TEXT    NOT NULL,
  demand_kg       REAL    NOT NULL,
  arrival_ms      INTEGER NOT NULL,
  earliest_ms     INTEGER NOT NULL,
  deadline_ms     INTEGER NOT NULL,
  time_constraint TEXT    NOT NULL CHECK (time_constraint IN ('hard', 'soft')),
  status          TEXT    NOT NULL
                  CHECK (status IN ('pending', 'in_progress', 'completed', 'rejected', 'cancelled')),
  robot           TEXT,
  awarded_ms      INTEGER,
  picked_up_ms    INTEGER,
  delivered_ms    INTEGER,
  cancelled_ms    INTEGER,
  penalty_ms      INTEGER,
  reason          TEXT,
  fleet_ms        INTEGER NOT NULL DEFAULT 0,
  auction_round   INTEGER NOT NULL DEFAULT 0,
  award_rank      INTEGER,
  submitted_by    TEXT,
  )sql" HMR_PRIORITY_COLUMN R"sql(
);
CREATE INDEX requests_by_status ON requests (status, id);
CREATE TABLE events (
  seq        INTEGER PRIMARY KEY AUTOINCREMENT,
  t_ms       INTEGER NOT NULL,
  event      TEXT    NOT NULL,
  request    INTEGER,
  robot      TEXT,
  location   TEXT,
  energy_j   REAL,
  load_kg    REAL,
  penalty_ms INTEGER,
  reason     TEXT
);
-- A message replayed by the fleet (or after a restart) must not be traced twice. NULLs are
-- distinct in a UNIQUE index, hence the IFNULLs.
CREATE UNIQUE INDEX events_once ON events (event, IFNULL(request, -1), IFNULL(robot, ''), t_ms);
)sql";

constexpr const char* kRequestColumns =
    "id, pickup, dropoff, type, demand_kg, arrival_ms, earliest_ms, deadline_ms, time_constraint, status, robot, "
    "awarded_ms, picked_up_ms, delivered_ms, cancelled_ms, penalty_ms, reason, fleet_ms, auction_round, "
    "award_rank, submitted_by, priority";
constexpr const char* kEventColumns = "seq, t_ms, event, request, robot, location, energy_j, load_kg, penalty_ms, reason";

}  // namespace

struct RequestStore::Statements {
  Statements(sqlite3* db, const std::filesystem::path& f)
      : begin(db, "BEGIN IMMEDIATE", f),
        commit(db, "COMMIT", f),
        insert_request(db,
                       "INSERT INTO requests (pickup, dropoff, type, demand_kg, arrival_ms, earliest_ms, deadline_ms, "
                       "time_constraint, status, submitted_by, priority) VALUES (?, ?, ?, ?, ?, ?, ?, ?, 'pending', ?, ?)",
                       f),
        select_request(db, std::string("SELECT ") + kRequestColumns + " FROM requests WHERE id = ?", f),
        // ?1 status, ?2 submitter, NULL for any.
        list(db,
             std::string("SELECT ") + kRequestColumns +
                 " FROM requests WHERE (?1 IS NULL OR status = ?1) AND (?2 IS NULL OR submitted_by = ?2)"
                 " ORDER BY id LIMIT ?3 OFFSET ?4",
             f),
        list_unresolved(db,
                        std::string("SELECT ") + kRequestColumns +
                            " FROM requests WHERE status IN ('pending', 'in_progress') ORDER BY id",
                        f),
        update_state(db,
                     "UPDATE requests SET status = ?, robot = ?, awarded_ms = ?, picked_up_ms = ?, delivered_ms = ?, "
                     "cancelled_ms = ?, penalty_ms = ?, reason = ?, fleet_ms = ?, auction_round = ?, award_rank = ? "
                     "WHERE id = ?",
                     f),
        count_by_status(db,
                        "SELECT status, COUNT(*) FROM requests WHERE (?1 IS NULL OR submitted_by = ?1) GROUP BY status",
                        f),
        tally(db,
              "SELECT status, type, CASE status WHEN 'rejected' THEN IFNULL(reason, '') END, COUNT(*) "
              "FROM requests GROUP BY 1, 2, 3",
              f),
        insert_event(db,
                     "INSERT OR IGNORE INTO events (t_ms, event, request, robot, location, energy_j, load_kg, "
                     "penalty_ms, reason) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                     f),
        select_events(db, std::string("SELECT ") + kEventColumns + " FROM events WHERE seq > ? ORDER BY seq LIMIT ?",
                      f),
        last_seq(db, "SELECT IFNULL(MAX(seq), 0) FROM events", f),
        last_time(db, "SELECT IFNULL(MAX(t_ms), 0) FROM events", f),
        select_key(db, "SELECT request, body FROM idempotency_keys WHERE key = ?", f),
        insert_key(db, "INSERT INTO idempotency_keys (key, request, body) VALUES (?, ?, ?)", f) {}

  Statement begin, commit;
  Statement insert_request, select_request, list, list_unresolved, update_state, count_by_status, tally;
  Statement insert_event, select_events, last_seq, last_time;
  Statement select_key, insert_key;
};

namespace {

TraceEntry read_event(sqlite3_stmt* s) {
  TraceEntry e;
  e.seq = sqlite3_column_int64(s, 0);
  TraceRecord& r = e.record;
  r.t = sqlite3_column_int64(s, 1);
  r.event = text(s, 2);
  r.request = opt_int(s, 3);
  if (const auto robot = opt_text(s, 4)) r.robot = RobotId::parse(*robot);
  r.location = opt_text(s, 5);
  r.energy_j = opt_real(s, 6);
  r.load_kg = opt_real(s, 7);
  r.penalty = opt_int(s, 8);
  r.reason = opt_text(s, 9);
  return e;
}

}  // namespace

RequestStore::RequestStore(const std::filesystem::path& file, const Fleet& fleet, const DistanceTable& map)
    : file_(file), fleet_(fleet), map_(map) {
  const std::string name = file.string();
  // An advisory lock of our own (flock, independent of SQLite's POSIX locks): two servers on
  // one queue would both hand out ids and publish to the fleet. Released by the kernel if the
  // process dies, so a crash never leaves a stale lock behind.
  lock_fd_ = ::open(name.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) throw StoreError("cannot open database " + name + ": " + std::strerror(errno));
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw StoreError("database " + name + " is in use by another process" +
                     (err == EWOULDBLOCK ? std::string(" (is another request_server running on it?)")
                                         : std::string(": ") + std::strerror(err)));
  }
  try {
    db_ = sqlite::open(file_);
    migrate();
    st_ = std::make_unique<Statements>(db_, file_);
  } catch (...) {
    st_.reset();
    if (db_) sqlite3_close_v2(db_);
    ::close(lock_fd_);
    throw;
  }
}

RequestStore::~RequestStore() {
  st_.reset();  // statements first: sqlite3_close refuses while they live
  if (db_) sqlite3_close_v2(db_);
  // After the connection: closing any descriptor of the file drops SQLite's POSIX locks.
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

void RequestStore::exec(const char* sql, const char* what) { sqlite::exec(db_, file_, sql, what); }

void RequestStore::migrate() {
  const int version = sqlite::user_version(db_, file_);
  if (version == kSchemaVersion) return;
  // Before awards were ordered by round (1), by auctioneer (2), before idempotency keys (3),
  // before requests named their submitter (4), before priorities (5).
  if (version >= 1 && version < kSchemaVersion) {
    exec("BEGIN IMMEDIATE", "migrating the schema to version 6");
    try {
      if (version == 1)
        exec("ALTER TABLE requests ADD COLUMN auction_round INTEGER NOT NULL DEFAULT 0", "migrating the schema to version 2");
      if (version <= 2) exec("ALTER TABLE requests ADD COLUMN award_rank INTEGER", "migrating the schema to version 3");
      if (version <= 3) exec(kIdempotencyKeys, "migrating the schema to version 4");
      if (version <= 4) exec("ALTER TABLE requests ADD COLUMN submitted_by TEXT", "migrating the schema to version 5");
      exec("ALTER TABLE requests ADD COLUMN " HMR_PRIORITY_COLUMN, "migrating the schema to version 6");
      exec(("PRAGMA user_version = " + std::to_string(kSchemaVersion)).c_str(), "setting the schema version");
      exec("COMMIT", "migrating the schema to version 6");
    } catch (...) {
      sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
      throw;
    }
    return;
  }
  if (version != 0)
    throw StoreError(file_.string() + ": schema version " + std::to_string(version) + ", this server reads version " +
                     std::to_string(kSchemaVersion));
  // Version 0 is a new file, unless someone else's database happens to have tables.
  exec("BEGIN IMMEDIATE", "creating the schema");
  try {
    if (!sqlite::empty(db_)) throw StoreError(file_.string() + ": not a request_server database (it has other tables)");
    exec(kSchema, "creating the schema");
    exec(kIdempotencyKeys, "creating the schema");
    exec(("PRAGMA user_version = " + std::to_string(kSchemaVersion)).c_str(), "setting the schema version");
    exec("COMMIT", "creating the schema");
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

StoredRequest RequestStore::read_request(sqlite3_stmt* s) const {
  StoredRequest out;
  ServiceRequest& r = out.request;
  r.id = sqlite3_column_int64(s, 0);
  out.pickup = text(s, 1);
  out.dropoff = text(s, 2);
  out.type = text(s, 3);
  r.pickup = map_.find(out.pickup);
  r.dropoff = map_.find(out.dropoff);
  // An unknown type keeps an id no fleet has; unresolved() refuses such rows.
  r.type = fleet_.find_type(out.type).value_or(static_cast<TypeId>(kMaxRequestTypes));
  r.demand_kg = sqlite3_column_double(s, 4);
  r.arrival = sqlite3_column_int64(s, 5);
  r.earliest = sqlite3_column_int64(s, 6);
  r.deadline = sqlite3_column_int64(s, 7);
  r.constraint = text(s, 8) == "hard" ? TimeConstraint::hard : TimeConstraint::soft;
  RequestState& st = out.state;
  st.status = parse_status(text(s, 9)).value_or(RequestStatus::pending);  // the CHECK allows no other
  if (const auto robot = opt_text(s, 10)) st.robot = RobotId::parse(*robot);
  st.awarded = opt_int(s, 11);
  st.picked_up = opt_int(s, 12);
  st.delivered = opt_int(s, 13);
  st.cancelled = opt_int(s, 14);
  st.penalty = opt_int(s, 15);
  st.reason = opt_text(s, 16);
  st.fleet_time = sqlite3_column_int64(s, 17);
  st.round = static_cast<unsigned>(sqlite3_column_int64(s, 18));
  st.award_rank = opt_int(s, 19);
  out.submitted_by = opt_text(s, 20);
  r.priority = parse_priority(text(s, 21)).value_or(Priority::routine);  // the CHECK allows no other
  return out;
}

std::optional<TraceEntry> RequestStore::insert_event(const TraceRecord& r) {
  Statement::Use use(st_->insert_event);
  use.bind(r.t).bind(r.event).bind(r.request).bind(r.robot).bind(r.location).bind(r.energy_j).bind(r.load_kg);
  use.bind(r.penalty).bind(r.reason);
  use.step("recording a trace line");
  if (sqlite3_changes(db_) == 0) return std::nullopt;  // the unique index: already traced
  return TraceEntry{sqlite3_last_insert_rowid(db_), r};
}

RequestStore::Added RequestStore::add(const ServiceRequest& request, const std::optional<std::string>& submitted_by,
                                      const std::optional<IdempotencyKey>& key) {
  const std::lock_guard lock(mutex_);
  Transaction tx(
      db_, [this] { Statement::Use(st_->begin).step("starting a transaction"); },
      [this] { Statement::Use(st_->commit).step("committing a new request"); });
  if (key) {
    Statement::Use use(st_->select_key);
    use.bind(key->key);
    if (use.step("reading an idempotency key")) {
      const RequestId first = sqlite3_column_int64(use.row(), 0);
      if (text(use.row(), 1) != key->body)
        throw IdempotencyConflict(first, "the key was first used for request " + std::to_string(first) +
                                             " with a different body");
      Statement::Use read(st_->select_request);
      read.bind(first);
      if (!read.step("reading a request"))
        throw StoreError(file_.string() + ": idempotency key of request " + std::to_string(first) + " without it");
      return {read_request(read.row()), {}, true};  // nothing written: the transaction rolls back
    }
  }
  StoredRequest stored;
  stored.request = request;
  stored.pickup = map_.name(request.pickup);
  stored.dropoff = map_.name(request.dropoff);
  stored.type = fleet_.types.at(request.type).name;
  stored.submitted_by = submitted_by;
  {
    Statement::Use use(st_->insert_request);
    use.bind(stored.pickup).bind(stored.dropoff).bind(stored.type).bind(request.demand_kg).bind(request.arrival);
    use.bind(request.earliest).bind(request.deadline).bind(to_string(request.constraint)).bind(submitted_by);
    use.bind(to_string(request.priority));
    use.step("storing a request");
  }
  stored.request.id = sqlite3_last_insert_rowid(db_);
  const auto received =
      insert_event({request.arrival, "received", stored.request.id, {}, stored.pickup, {}, {}, {}, {}});
  if (!received) throw StoreError(file_.string() + ": request " + std::to_string(stored.request.id) + " traced twice");
  if (key) {
    Statement::Use use(st_->insert_key);
    use.bind(key->key).bind(stored.request.id).bind(key->body);
    use.step("storing an idempotency key");
  }
  tx.commit();
  return {std::move(stored), *received};
}

std::optional<StoredRequest> RequestStore::get(RequestId id) const {
  const std::lock_guard lock(mutex_);
  Statement::Use use(st_->select_request);
  use.bind(id);
  if (!use.step("reading a request")) return std::nullopt;
  return read_request(use.row());
}

std::vector<StoredRequest> RequestStore::list(std::optional<RequestStatus> status, std::size_t limit, std::size_t offset,
                                              const std::optional<std::string>& submitted_by) const {
  const std::lock_guard lock(mutex_);
  Statement::Use use(st_->list);
  use.bind(status ? std::optional<std::string>(to_string(*status)) : std::nullopt).bind(submitted_by);
  use.bind(static_cast<std::int64_t>(limit)).bind(static_cast<std::int64_t>(offset));
  std::vector<StoredRequest> out;
  while (use.step("listing requests")) out.push_back(read_request(use.row()));
  return out;
}

std::vector<StoredRequest> RequestStore::unresolved() const {
  const std::lock_guard lock(mutex_);
  Statement::Use use(st_->list_unresolved);
  std::vector<StoredRequest> out;
  while (use.step("listing unresolved requests")) {
    StoredRequest r = read_request(use.row());
    auto missing = [&](const char* field, const std::string& value) {
      return StoreError(file_.string() + ": request " + std::to_string(r.request.id) + " is still " +
                        to_string(r.state.status) + " but its " + field + " '" + value +
                        "' is not in the current map or fleet; was the database written with another one?");
    };
    if (r.request.pickup == kNoLocation) throw missing("pickup", r.pickup);
    if (r.request.dropoff == kNoLocation) throw missing("dropoff", r.dropoff);
    if (r.request.type >= fleet_.types.size()) throw missing("type", r.type);
    out.push_back(std::move(r));
  }
  return out;
}

StatusCounts RequestStore::counts(const std::optional<std::string>& submitted_by) const {
  const std::lock_guard lock(mutex_);
  Statement::Use use(st_->count_by_status);
  use.bind(submitted_by);
  StatusCounts out;
  while (use.step("counting requests"))
    if (const auto s = parse_status(text(use.row(), 0)))
      out.by_status[static_cast<std::size_t>(*s)] = static_cast<std::size_t>(sqlite3_column_int64(use.row(), 1));
  return out;
}

std::vector<RequestStore::Tally> RequestStore::tally() const {
  const std::lock_guard lock(mutex_);
  Statement::Use use(st_->tally);
  std::vector<Tally> out;
  while (use.step("counting requests")) {
    Tally t;
    if (const auto s = parse_status(text(use.row(), 0))) t.status = *s;
    t.type = text(use.row(), 1);
    t.reason = opt_text(use.row(), 2);
    t.count = static_cast<std::size_t>(sqlite3_column_int64(use.row(), 3));
    out.push_back(std::move(t));
  }
  return out;
}

RequestStore::Distribution RequestStore::distribution(Measure measure, const std::vector<Millis>& upper_bounds) const {
  const char* value = "awarded_ms - arrival_ms";
  const char* which = "awarded_ms IS NOT NULL";
  if (measure != Measure::allocation_latency) {
    value = "MAX(0, delivered_ms - deadline_ms)";
    which = measure == Measure::lateness_hard ? "status = 'completed' AND time_constraint = 'hard'"
                                              : "status = 'completed' AND time_constraint = 'soft'";
  }
  // The bucket of each value, worked out by SQLite: the bounds are ours, integers, not input.
  std::string bucket = "CASE";
  for (std::size_t i = 0; i < upper_bounds.size(); ++i)
    bucket += " WHEN v <= " + std::to_string(upper_bounds[i]) + " THEN " + std::to_string(i);
  bucket += " ELSE " + std::to_string(upper_bounds.size()) + " END";
  const std::string sql = "SELECT " + bucket + ", COUNT(*), SUM(v) FROM (SELECT " + value +
                          " AS v FROM requests WHERE " + which + ") GROUP BY 1";
  const std::lock_guard lock(mutex_);
  Statement statement(db_, sql, file_);
  Statement::Use use(statement);
  Distribution out;
  out.counts.assign(upper_bounds.size() + 1, 0);
  while (use.step("measuring requests")) {
    const auto b = static_cast<std::size_t>(sqlite3_column_int64(use.row(), 0));
    if (b < out.counts.size()) out.counts[b] = static_cast<std::size_t>(sqlite3_column_int64(use.row(), 1));
    out.sum += sqlite3_column_int64(use.row(), 2);
  }
  return out;
}

RequestStore::UpdateResult RequestStore::update(RequestId id, const Change& change) {
  const std::lock_guard lock(mutex_);
  Transaction tx(
      db_, [this] { Statement::Use(st_->begin).step("starting a transaction"); },
      [this] { Statement::Use(st_->commit).step("committing a state change"); });
  UpdateResult result;
  {
    Statement::Use use(st_->select_request);
    use.bind(id);
    if (!use.step("reading a request")) return result;
    result.request = read_request(use.row());
  }
  const std::optional<Transition> t = change(*result.request);
  result.outcome = Outcome::unchanged;
  if (!t) return result;
  const auto entry = insert_event(t->record);
  if (!entry) return result;
  {
    const RequestState& s = t->next;
    Statement::Use use(st_->update_state);
    use.bind(to_string(s.status)).bind(s.robot).bind(s.awarded).bind(s.picked_up).bind(s.delivered);
    use.bind(s.cancelled).bind(s.penalty).bind(s.reason).bind(s.fleet_time).bind(static_cast<std::int64_t>(s.round));
    use.bind(s.award_rank);
    use.bind(id);
    use.step("updating a request");
  }
  tx.commit();
  result.outcome = Outcome::applied;
  result.request->state = t->next;
  result.entry = entry;
  return result;
}

std::optional<TraceEntry> RequestStore::record(const TraceRecord& record) {
  const std::lock_guard lock(mutex_);
  return insert_event(record);  // one statement: its own transaction
}

std::vector<TraceEntry> RequestStore::trace(std::int64_t since, std::size_t limit) const {
  const std::lock_guard lock(mutex_);
  Statement::Use use(st_->select_events);
  use.bind(since).bind(static_cast<std::int64_t>(limit));
  std::vector<TraceEntry> out;
  while (use.step("reading the trace")) out.push_back(read_event(use.row()));
  return out;
}

std::int64_t RequestStore::last_seq() const {
  const std::lock_guard lock(mutex_);
  Statement::Use use(st_->last_seq);
  use.step("reading the trace");
  return sqlite3_column_int64(use.row(), 0);
}

Millis RequestStore::last_time() const {
  const std::lock_guard lock(mutex_);
  Statement::Use use(st_->last_time);
  use.step("reading the trace");
  return sqlite3_column_int64(use.row(), 0);
}

}  // namespace hmr::server
