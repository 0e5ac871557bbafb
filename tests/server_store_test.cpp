// The durable queue on real database files: WAL, ids across restarts, reload, atomic and
// de-duplicated updates, clear errors.
#include "hmr/server/request_store.hpp"

#include <sqlite3.h>

#include <fstream>

#include <gtest/gtest.h>

#include "hmr/validation.hpp"
#include "server_support.hpp"

namespace hmr::server {
namespace {

using nlohmann::json;
using test::TempDir;

ServiceRequest request_at(Millis arrival, const char* pickup = "Pharmacy", const char* type = "T1") {
  json body = test::good_request();
  body["pickup"] = pickup;
  body["type"] = type;
  return parse_request(body, 0, arrival, test::fleet(), test::map().distances());
}

RequestStore open_store(const std::filesystem::path& file) {
  return RequestStore(file, test::fleet(), test::map().distances());
}

// Runs SQL on the file with a connection of its own, as an operator with the sqlite3 shell would.
std::string sql(const std::filesystem::path& file, const std::string& statement) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
  std::string out;
  char* error = nullptr;
  sqlite3_exec(
      db, statement.c_str(),
      [](void* o, int n, char** values, char**) {
        auto& s = *static_cast<std::string*>(o);
        for (int i = 0; i < n; ++i) s += std::string(values[i] ? values[i] : "NULL") + (i + 1 < n ? "|" : "\n");
        return 0;
      },
      &out, &error);
  EXPECT_EQ(error, nullptr) << error;
  sqlite3_free(error);
  sqlite3_close(db);
  return out;
}

std::optional<Transition> award_to(const StoredRequest& r, RobotId robot, Millis t) {
  return lifecycle::award(r.state, r.request.id, robot, t);
}

TEST(ServerStore, CreatesAWalDatabaseWithTheSchema) {
  TempDir dir;
  { auto store = open_store(dir / "q.db"); }
  EXPECT_EQ(sql(dir / "q.db", "PRAGMA journal_mode"), "wal\n");
  EXPECT_EQ(sql(dir / "q.db", "PRAGMA user_version"), "6\n");
  EXPECT_EQ(sql(dir / "q.db", "SELECT name FROM sqlite_schema WHERE type = 'table' AND name NOT LIKE 'sqlite%' "
                              "ORDER BY name"),
            "events\nidempotency_keys\nrequests\n");
}

// Schema 1 (the server before awards were ordered by auction round) gains the round and rank
// columns and keeps every request.
TEST(ServerStore, MigratesASchema1DatabaseKeepingItsRequests) {
  TempDir dir;
  {
    auto store = open_store(dir / "q.db");
    store.add(request_at(10));
  }
  sql(dir / "q.db",
      "ALTER TABLE requests DROP COLUMN auction_round; ALTER TABLE requests DROP COLUMN award_rank; "
      "DROP TABLE idempotency_keys; ALTER TABLE requests DROP COLUMN submitted_by; ALTER TABLE requests DROP COLUMN priority; "
      "PRAGMA user_version = 1");
  {
    auto store = open_store(dir / "q.db");
    ASSERT_TRUE(store.get(1));
    EXPECT_EQ(store.get(1)->state.round, 0u);
    EXPECT_EQ(store.add(request_at(20)).request.request.id, 2);
  }
  EXPECT_EQ(sql(dir / "q.db", "PRAGMA user_version"), "6\n");
  EXPECT_EQ(sql(dir / "q.db", "SELECT id, auction_round, IFNULL(award_rank, '-') FROM requests ORDER BY id"),
            "1|0|-\n2|0|-\n");
}

// Schema 2 (before awards of one round were ordered by auctioneer) gains the rank column.
TEST(ServerStore, MigratesASchema2DatabaseKeepingItsRequests) {
  TempDir dir;
  {
    auto store = open_store(dir / "q.db");
    store.add(request_at(10));
  }
  sql(dir / "q.db", "ALTER TABLE requests DROP COLUMN award_rank; DROP TABLE idempotency_keys; "
      "ALTER TABLE requests DROP COLUMN submitted_by; ALTER TABLE requests DROP COLUMN priority; PRAGMA user_version = 2");
  {
    auto store = open_store(dir / "q.db");
    ASSERT_TRUE(store.get(1));
    EXPECT_FALSE(store.get(1)->state.award_rank);
  }
  EXPECT_EQ(sql(dir / "q.db", "PRAGMA user_version"), "6\n");
}

// Schema 3 (before idempotency keys) gains their table; its requests keep no key.
TEST(ServerStore, MigratesASchema3DatabaseAddingIdempotencyKeys) {
  TempDir dir;
  {
    auto store = open_store(dir / "q.db");
    store.add(request_at(10));
  }
  sql(dir / "q.db", "DROP TABLE idempotency_keys; ALTER TABLE requests DROP COLUMN submitted_by; "
      "ALTER TABLE requests DROP COLUMN priority; PRAGMA user_version = 3");
  {
    auto store = open_store(dir / "q.db");
    EXPECT_EQ(store.add(request_at(20), std::nullopt, RequestStore::IdempotencyKey{"k", "{}"}).request.request.id, 2);
  }
  EXPECT_EQ(sql(dir / "q.db", "PRAGMA user_version"), "6\n");
  EXPECT_EQ(sql(dir / "q.db", "SELECT key, request FROM idempotency_keys"), "k|2\n");
}

// Schema 4 (before requests named their submitter) gains the column; its requests name none.
TEST(ServerStore, MigratesASchema4DatabaseAddingTheSubmitter) {
  TempDir dir;
  {
    auto store = open_store(dir / "q.db");
    store.add(request_at(10));
  }
  sql(dir / "q.db",
      "ALTER TABLE requests DROP COLUMN submitted_by; ALTER TABLE requests DROP COLUMN priority; PRAGMA user_version = 4");
  {
    auto store = open_store(dir / "q.db");
    EXPECT_FALSE(store.get(1)->submitted_by);
    EXPECT_EQ(store.add(request_at(20), std::string("ward3-handheld")).request.submitted_by, "ward3-handheld");
  }
  EXPECT_EQ(sql(dir / "q.db", "PRAGMA user_version"), "6\n");
  EXPECT_EQ(sql(dir / "q.db", "SELECT id, IFNULL(submitted_by, '-') FROM requests ORDER BY id"), "1|-\n2|ward3-handheld\n");
}

// Schema 5 (before priorities) gains the column; its requests are routine, as they were served.
TEST(ServerStore, MigratesASchema5DatabaseAddingPriorities) {
  TempDir dir;
  {
    auto store = open_store(dir / "q.db");
    store.add(request_at(10));
  }
  sql(dir / "q.db", "ALTER TABLE requests DROP COLUMN priority; PRAGMA user_version = 5");
  {
    auto store = open_store(dir / "q.db");
    EXPECT_EQ(store.get(1)->request.priority, Priority::routine);
    ServiceRequest stat = request_at(20);
    stat.priority = Priority::stat;
    EXPECT_EQ(store.add(stat).request.request.priority, Priority::stat);
    EXPECT_EQ(store.get(2)->request.priority, Priority::stat);
  }
  EXPECT_EQ(sql(dir / "q.db", "PRAGMA user_version"), "6\n");
  EXPECT_EQ(sql(dir / "q.db", "SELECT id, priority FROM requests ORDER BY id"), "1|routine\n2|stat\n");
}

// A device sees its own: listing and counting by submitter.
TEST(ServerStore, ListsAndCountsTheRequestsOfOneSubmitter) {
  TempDir dir;
  auto store = open_store(dir / "q.db");
  store.add(request_at(10), std::string("ward3"));
  store.add(request_at(20), std::string("ward4"));
  store.add(request_at(30), std::string("ward3"));
  store.update(3, [](const StoredRequest& r) { return award_to(r, RobotId{1, 0}, 40); });
  std::vector<RequestId> ids;
  for (const auto& r : store.list(std::nullopt, 10, 0, std::string("ward3"))) ids.push_back(r.request.id);
  EXPECT_EQ(ids, (std::vector<RequestId>{1, 3}));
  EXPECT_EQ(store.list(RequestStatus::in_progress, 10, 0, std::string("ward3")).size(), 1u);
  EXPECT_TRUE(store.list(RequestStatus::in_progress, 10, 0, std::string("ward4")).empty());
  EXPECT_EQ(store.counts(std::string("ward3")).total(), 2u);
  EXPECT_EQ(store.counts(std::string("ward3")).of(RequestStatus::pending), 1u);
  EXPECT_EQ(store.counts().total(), 3u);
  EXPECT_EQ(store.list(std::nullopt, 10, 0).size(), 3u);
}

// An idempotency key is committed with its request: reopened (as after a crash between the commit
// and the 201), the same key and body find that request and add nothing; another body under it
// is refused, naming the request.
TEST(ServerStore, AKeyIsCommittedWithItsRequestAndFoundAfterARestart) {
  TempDir dir;
  const RequestStore::IdempotencyKey key{"ward3-handheld-0001", R"({"pickup":"Pharmacy"})"};
  {
    auto store = open_store(dir / "q.db");
    const auto added = store.add(request_at(10), std::nullopt, key);
    EXPECT_FALSE(added.replayed);
    EXPECT_EQ(added.request.request.id, 1);
  }
  auto store = open_store(dir / "q.db");
  const auto again = store.add(request_at(30), std::nullopt, key);
  EXPECT_TRUE(again.replayed);
  EXPECT_EQ(again.request.request.id, 1);
  EXPECT_EQ(again.request.request.arrival, 10) << "the original request, not the retry's";
  try {
    store.add(request_at(40), std::nullopt, RequestStore::IdempotencyKey{key.key, R"({"pickup":"Lab"})"});
    FAIL() << "another body under a used key was taken";
  } catch (const IdempotencyConflict& e) {
    EXPECT_EQ(e.request, 1);
    EXPECT_NE(std::string(e.what()).find("request 1"), std::string::npos) << e.what();
  }
  EXPECT_EQ(store.add(request_at(50), std::nullopt, RequestStore::IdempotencyKey{"another", key.body}).request.request.id, 2);
  EXPECT_EQ(store.add(request_at(60)).request.request.id, 3) << "without a key, as before";
  EXPECT_EQ(sql(dir / "q.db", "SELECT COUNT(*) FROM requests"), "3\n");
  EXPECT_EQ(sql(dir / "q.db", "SELECT COUNT(*) FROM events WHERE event = 'received'"), "3\n");
}

TEST(ServerStore, IdsAreMonotonicAcrossARestart) {
  TempDir dir;
  {
    auto store = open_store(dir / "q.db");
    for (RequestId expected = 1; expected <= 3; ++expected) EXPECT_EQ(store.add(request_at(10)).request.request.id, expected);
  }
  auto store = open_store(dir / "q.db");
  EXPECT_EQ(store.add(request_at(20)).request.request.id, 4);
}

TEST(ServerStore, IdsAreNeverReusedEvenAfterRowsAreDeleted) {
  TempDir dir;
  { auto store = open_store(dir / "q.db"); for (int i = 0; i < 3; ++i) store.add(request_at(10)); }
  sql(dir / "q.db", "DELETE FROM requests WHERE id >= 2");
  auto store = open_store(dir / "q.db");
  EXPECT_EQ(store.add(request_at(20)).request.request.id, 4);
  EXPECT_FALSE(store.get(3));
}

TEST(ServerStore, ReloadsEveryAttributeAndState) {
  TempDir dir;
  const ServiceRequest original = request_at(1234, "Store", "T2");
  RequestId id = 0;
  {
    auto store = open_store(dir / "q.db");
    const auto added = store.add(original);
    id = added.request.request.id;
    EXPECT_EQ(added.received.record.event, "received");
    EXPECT_EQ(added.received.record.location, "Store");
    EXPECT_EQ(added.received.record.t, 1234);
    store.update(id, [](const StoredRequest& r) { return award_to(r, RobotId{0, 4}, 2000); });
  }
  auto store = open_store(dir / "q.db");
  const auto back = store.get(id);
  ASSERT_TRUE(back);
  ServiceRequest expected = original;
  expected.id = id;
  EXPECT_EQ(back->request, expected);
  EXPECT_EQ(back->pickup, "Store");
  EXPECT_EQ(back->dropoff, "ICU");
  EXPECT_EQ(back->type, "T2");
  EXPECT_EQ(back->state.status, RequestStatus::in_progress);
  EXPECT_EQ(back->state.robot, (RobotId{0, 4}));
  EXPECT_EQ(back->state.awarded, 2000);
  EXPECT_EQ(back->state.fleet_time, 2000);
}

TEST(ServerStore, UnresolvedAreThePendingAndInProgressOnes) {
  TempDir dir;
  auto store = open_store(dir / "q.db");
  for (int i = 0; i < 5; ++i) store.add(request_at(10));
  store.update(2, [](const StoredRequest& r) { return award_to(r, RobotId{1, 0}, 20); });
  store.update(3, [](const StoredRequest& r) { return lifecycle::reject(r.state, 3, "capacity exceeded", 20); });
  store.update(4, [](const StoredRequest& r) { return lifecycle::cancel(r.state, 4, 20).transition; });
  std::vector<RequestId> ids;
  for (const auto& r : store.unresolved()) ids.push_back(r.request.id);
  EXPECT_EQ(ids, (std::vector<RequestId>{1, 2, 5}));

  const StatusCounts counts = store.counts();
  EXPECT_EQ(counts.total(), 5u);
  EXPECT_EQ(counts.of(RequestStatus::pending), 2u);
  EXPECT_EQ(counts.of(RequestStatus::in_progress), 1u);
  EXPECT_EQ(counts.of(RequestStatus::rejected), 1u);
  EXPECT_EQ(counts.of(RequestStatus::cancelled), 1u);
  EXPECT_EQ(counts.of(RequestStatus::completed), 0u);

  EXPECT_EQ(store.list(RequestStatus::pending, 10, 0).size(), 2u);
  const auto page = store.list(std::nullopt, 2, 1);
  ASSERT_EQ(page.size(), 2u);
  EXPECT_EQ(page[0].request.id, 2);
  EXPECT_EQ(page[1].request.id, 3);
}

TEST(ServerStore, UpdatesAreTracedOnceAndUnknownIdsReported) {
  TempDir dir;
  auto store = open_store(dir / "q.db");
  store.add(request_at(10));
  const auto first = store.update(1, [](const StoredRequest& r) { return award_to(r, RobotId{1, 0}, 20); });
  EXPECT_EQ(first.outcome, RequestStore::Outcome::applied);
  ASSERT_TRUE(first.entry);
  EXPECT_EQ(first.entry->seq, 2);
  const auto again = store.update(1, [](const StoredRequest& r) { return award_to(r, RobotId{1, 0}, 20); });
  EXPECT_EQ(again.outcome, RequestStore::Outcome::unchanged);
  EXPECT_EQ(store.update(99, [](const StoredRequest& r) { return award_to(r, RobotId{1, 0}, 20); }).outcome,
            RequestStore::Outcome::unknown_request);

  // A rule that would accept the same record again (an award replayed after a drop) is refused
  // by the trace's uniqueness, and the state stays as it was.
  TaskEvent drop;
  drop.kind = TaskEvent::Kind::dropped;
  drop.robot = {1, 0};
  drop.request = 1;
  drop.t = 20;
  EXPECT_EQ(store.update(1, [&](const StoredRequest& r) { return lifecycle::task_event(r.state, drop); }).outcome,
            RequestStore::Outcome::applied);
  const auto replay = store.update(1, [](const StoredRequest& r) { return award_to(r, RobotId{1, 0}, 20); });
  EXPECT_EQ(replay.outcome, RequestStore::Outcome::unchanged);
  EXPECT_EQ(store.get(1)->state.status, RequestStatus::pending);
  EXPECT_EQ(store.last_seq(), 3);
}

TEST(ServerStore, AFailingChangeRollsBackEverything) {
  TempDir dir;
  auto store = open_store(dir / "q.db");
  store.add(request_at(10));
  EXPECT_THROW(store.update(1, [](const StoredRequest&) -> std::optional<Transition> { throw std::runtime_error("boom"); }),
               std::runtime_error);
  // The connection is usable and nothing was written.
  EXPECT_EQ(store.update(1, [](const StoredRequest& r) { return award_to(r, RobotId{1, 0}, 20); }).outcome,
            RequestStore::Outcome::applied);
  EXPECT_EQ(store.last_seq(), 2);
}

TEST(ServerStore, TraceOnlyRecordsAreKeptOnce) {
  TempDir dir;
  auto store = open_store(dir / "q.db");
  const TraceRecord charge{5000, "charge_start", {}, RobotId{0, 1}, "Dock1", 400.0, 0.0, {}, {}};
  const auto first = store.record(charge);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->seq, 1);
  EXPECT_FALSE(store.record(charge));
  TraceRecord other = charge;
  other.robot = RobotId{0, 2};
  EXPECT_TRUE(store.record(other));
  const auto trace = store.trace(0, 100);
  ASSERT_EQ(trace.size(), 2u);
  EXPECT_EQ(trace[0].record.event, "charge_start");
  EXPECT_EQ(trace[0].record.location, "Dock1");
  EXPECT_EQ(trace[0].record.energy_j, 400.0);
  EXPECT_FALSE(trace[0].record.request);
  EXPECT_EQ(store.trace(1, 100).size(), 1u);
  EXPECT_EQ(store.last_time(), 5000);
}

TEST(ServerStore, RefusesASecondOpenOfTheSameFile) {
  TempDir dir;
  auto store = open_store(dir / "q.db");
  try {
    open_store(dir / "q.db");
    FAIL() << "a second store opened the same queue";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("in use by another process"), std::string::npos) << e.what();
  }
}

TEST(ServerStore, ReportsFilesItCannotUse) {
  TempDir dir;
  {
    std::ofstream(dir / "text.db") << "this is not a database, just some text that is long enough to have a header\n";
  }
  try {
    open_store(dir / "text.db");
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("text.db"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not a database"), std::string::npos) << e.what();
  }
  try {
    open_store(dir / "no-such-folder" / "q.db");
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open database"), std::string::npos) << e.what();
  }
  sql(dir / "other.db", "CREATE TABLE t (x)");
  EXPECT_THROW(open_store(dir / "other.db"), StoreError);
}

TEST(ServerStore, AnUnresolvedRequestTheMapLacksIsReportedClearly) {
  TempDir dir;
  { auto store = open_store(dir / "q.db"); store.add(request_at(10)); }
  sql(dir / "q.db", "UPDATE requests SET pickup = 'Mars'");
  auto store = open_store(dir / "q.db");
  EXPECT_EQ(store.get(1)->pickup, "Mars");  // still readable
  try {
    store.unresolved();
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("pickup 'Mars'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hmr::server

namespace hmr::server {
namespace {

using test::TempDir;

// The token file holds hashes, not tokens: a copy of it lets nobody in. It is the owner's only.
TEST(ServerTokens, TheFileKeepsOnlyAHashOfEachSecretAndIsTheOwnersOnly) {
  TempDir dir;
  TokenStore tokens(dir / "tokens.db");
  const auto issued = tokens.add(Role::device, "ward3-handheld");
  ASSERT_EQ(issued.token.rfind("hmr_1_", 0), 0u) << issued.token;
  const std::string secret = issued.token.substr(6);
  EXPECT_EQ(secret.size(), 64u);
  std::ifstream in(dir / "tokens.db", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(bytes.find(secret), std::string::npos) << "the secret is in the file";
  EXPECT_EQ(sql(dir / "tokens.db", "SELECT name, role, length(secret_sha256) FROM tokens"), "ward3-handheld|device|32\n");
  const auto perms = std::filesystem::status(dir / "tokens.db").permissions();
  EXPECT_EQ(perms & (std::filesystem::perms::group_all | std::filesystem::perms::others_all), std::filesystem::perms::none);
}

TEST(ServerTokens, OnlyTheExactLiveTokenAuthenticates) {
  TempDir dir;
  TokenStore tokens(dir / "tokens.db");
  const auto device = tokens.add(Role::device, "ward3-handheld");
  const auto viewer = tokens.add(Role::viewer, "wall-screen");
  const auto who = tokens.authenticate(device.token);
  ASSERT_TRUE(who);
  EXPECT_EQ(who->name, "ward3-handheld");
  EXPECT_EQ(who->role, Role::device);
  EXPECT_EQ(who->token_id, 1);

  std::string flipped = device.token;
  flipped.back() = flipped.back() == '0' ? '1' : '0';
  const std::string viewer_secret_under_device_id = "hmr_1_" + viewer.token.substr(6);
  for (const std::string& bad : {flipped, viewer_secret_under_device_id, std::string("hmr_1_"), std::string(""),
                                 "hmr_x_" + device.token.substr(6), device.token + "0", "HMR_" + device.token.substr(4),
                                 "hmr_99_" + device.token.substr(6)})
    EXPECT_FALSE(tokens.authenticate(bad)) << bad;

  EXPECT_EQ(tokens.live(), 2u);
  EXPECT_EQ(tokens.revoke("ward3-handheld").size(), 1u);
  EXPECT_FALSE(tokens.authenticate(device.token)) << "revoked";
  EXPECT_TRUE(tokens.authenticate(viewer.token));
  EXPECT_TRUE(tokens.revoke(1).empty()) << "already revoked";
  EXPECT_EQ(tokens.live(), 1u);
  ASSERT_EQ(tokens.list().size(), 2u);
  EXPECT_TRUE(tokens.list()[0].revoked_unix_s);
}

TEST(ServerTokens, NamesAreCheckedAndAFileOfAnotherKindIsRefused) {
  TempDir dir;
  TokenStore tokens(dir / "tokens.db");
  for (const char* bad : {"", "123", "ward 3", "ward3/x", "é"}) EXPECT_THROW(tokens.add(Role::device, bad), std::invalid_argument) << bad;
  EXPECT_NO_THROW(tokens.add(Role::device, "R2-D2.ward_3"));
  { auto store = open_store(dir / "q.db"); }
  EXPECT_THROW(TokenStore(dir / "q.db"), StoreError) << "a request database is no token file";
}

}  // namespace
}  // namespace hmr::server
