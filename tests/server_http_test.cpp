// The HTTP API over real sockets (httplib::Client), each test on a port of its own, with real
// database files: every endpoint and error, restart durability, and many devices at once.
#include "hmr/server/http_server.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "process_harness.hpp"  // eventually
#include "server_support.hpp"

namespace hmr::server {
namespace {

using nlohmann::json;
using test::body_of;
using test::post;
using test::RecordingLink;
using test::Stack;
using test::TempDir;


std::vector<std::string> fields_of(const httplib::Result& r) {
  const json body = body_of(r);  // held: a range-for over a temporary's member would dangle
  std::vector<std::string> fields;
  for (const auto& f : body["fields"]) fields.push_back(f["field"]);
  return fields;
}

class ServerHttp : public ::testing::Test {
 protected:
  TempDir dir;
  RecordingLink link;
  std::unique_ptr<Stack> stack = std::make_unique<Stack>(dir / "q.db", link, ServiceOptions{dir / "t.jsonl", nullptr});
  std::unique_ptr<httplib::Client> client = stack->client();

  void expect_json_error(const httplib::Result& r, int status) {
    ASSERT_TRUE(r) << httplib::to_string(r.error());
    EXPECT_EQ(r->status, status) << r->body;
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
    const json body = body_of(r);
    ASSERT_TRUE(body.is_object()) << r->body;
    EXPECT_TRUE(body["error"].is_string()) << r->body;
  }
};

TEST_F(ServerHttp, PostAnswers201WithIdAndLocationThenGetShowsIt) {
  link.time = 2500;
  const auto r = post(*client, test::good_request());
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 201);
  EXPECT_EQ(r->get_header_value("Location"), "/api/v1/requests/1");
  const json created = body_of(r);
  EXPECT_EQ(created["id"], 1);
  EXPECT_EQ(created["status"], "pending");
  EXPECT_EQ(created["link"], "/api/v1/requests/1");
  EXPECT_EQ(created["arrival_time"], 2.5);
  // Committed before the answer: the row is there for any other connection.
  EXPECT_TRUE(stack->store.get(1));

  const auto g = client->Get("/api/v1/requests/1");
  ASSERT_TRUE(g);
  EXPECT_EQ(g->status, 200);
  const json shown = body_of(g);
  EXPECT_EQ(shown["pickup"], "Pharmacy");
  EXPECT_EQ(shown["dropoff"], "ICU");
  EXPECT_EQ(shown["type"], "T1");
  EXPECT_EQ(shown["demand_kg"], 5.0);
  EXPECT_EQ(shown["arrival_time"], 2.5);
  EXPECT_EQ(shown["earliest_time"], 2.5);
  EXPECT_EQ(shown["deadline"], 400.0);
  EXPECT_EQ(shown["constraint"], "hard");
  EXPECT_EQ(shown["priority"], "routine");  // the default
  EXPECT_EQ(shown["status"], "pending");
  for (const char* key : {"robot", "awarded_time", "picked_up_time", "delivered_time", "cancelled_time", "penalty_s",
                          "reason"})
    EXPECT_TRUE(shown.contains(key) && shown[key].is_null()) << key;
  EXPECT_EQ(post(*client, test::good_request())->status, 201);
  EXPECT_EQ(body_of(post(*client, test::good_request()))["id"], 3);
}

// A handheld retrying a POST after a timeout sends the same Idempotency-Key: the request it made
// comes back (201, the same id, marked replayed), with no second row and no second auction;
// the key with another body is refused, naming the request; a malformed key is a 400.
TEST_F(ServerHttp, ARetryUnderItsIdempotencyKeyReturnsTheOriginalRequest) {
  const auto post_keyed = [&](const json& body, const std::string& key) {
    return client->Post("/api/v1/requests", {{"Idempotency-Key", key}}, body.dump(), "application/json");
  };
  link.time = 1000;
  const auto first = post_keyed(test::good_request(), "ward3-handheld-0001");
  ASSERT_TRUE(first);
  EXPECT_EQ(first->status, 201);
  EXPECT_FALSE(first->has_header("Idempotent-Replayed"));
  link.time = 4000;
  const auto retry = post_keyed(test::good_request(), "ward3-handheld-0001");
  ASSERT_TRUE(retry);
  EXPECT_EQ(retry->status, 201);
  EXPECT_EQ(retry->get_header_value("Idempotent-Replayed"), "true");
  EXPECT_EQ(retry->get_header_value("Location"), "/api/v1/requests/1");
  EXPECT_EQ(body_of(retry)["id"], 1);
  EXPECT_EQ(body_of(retry)["arrival_time"], 1.0) << "the original's arrival, not the retry's";
  EXPECT_EQ(link.published_ids(), std::vector<RequestId>{1}) << "auctioned once";

  json other = test::good_request();
  other["pickup"] = "Lab";
  const auto conflict = post_keyed(other, "ward3-handheld-0001");
  expect_json_error(conflict, 422);
  EXPECT_EQ(fields_of(conflict), std::vector<std::string>{"Idempotency-Key"});
  EXPECT_EQ(body_of(conflict)["request"], 1);

  for (const std::string& bad : {std::string(256, 'k'), std::string("two words"), std::string("caf\xc3\xa9")}) {
    const auto r = post_keyed(test::good_request(), bad);
    expect_json_error(r, 400);
    EXPECT_EQ(fields_of(r), std::vector<std::string>{"Idempotency-Key"}) << "key '" << bad << "'";
  }
  // A new key is a new request; an invalid body under a new key commits nothing.
  EXPECT_EQ(body_of(post_keyed(test::good_request(), "ward3-handheld-0002"))["id"], 2);
  json invalid = test::good_request();
  invalid["pickup"] = "Nowhere";
  expect_json_error(post_keyed(invalid, "ward3-handheld-0003"), 400);
  EXPECT_EQ(body_of(post_keyed(test::good_request(), "ward3-handheld-0003"))["id"], 3);
  EXPECT_EQ(link.published_ids(), (std::vector<RequestId>{1, 2, 3}));
}

// Without a valid token every endpoint but /healthz answers 401 with a Bearer challenge and a
// JSON body naming the Authorization header; nothing is stored.
TEST_F(ServerHttp, WithoutAValidTokenEveryEndpointButHealthIs401) {
  const auto anonymous = stack->client("");
  const auto forged = stack->client("hmr_1_" + std::string(64, '0'));
  const auto garbage = stack->client("not-a-token");
  for (httplib::Client* c : {anonymous.get(), forged.get(), garbage.get()}) {
    for (const char* path : {"/api/v1/requests", "/api/v1/requests/1", "/api/v1/robots", "/api/v1/map", "/api/v1/trace"}) {
      const auto r = c->Get(path);
      expect_json_error(r, 401);
      EXPECT_EQ(fields_of(r), std::vector<std::string>{"Authorization"}) << path;
      EXPECT_EQ(r->get_header_value("WWW-Authenticate").rfind("Bearer realm=\"hmr-fleet\"", 0), 0u) << path;
    }
    expect_json_error(post(*c, test::good_request()), 401);
    expect_json_error(c->Delete("/api/v1/requests/1"), 401);
    const auto health = c->Get("/healthz");
    ASSERT_TRUE(health);
    EXPECT_EQ(health->status, 200) << "/healthz stays open";
  }
  EXPECT_EQ(forged->Get("/api/v1/robots")->get_header_value("WWW-Authenticate"),
            "Bearer realm=\"hmr-fleet\", error=\"invalid_token\"");
  httplib::Client basic("127.0.0.1", stack->port);
  basic.set_basic_auth("operator", stack->operator_token.c_str());
  EXPECT_EQ(basic.Get("/api/v1/robots")->status, 401) << "only the Bearer scheme";
  EXPECT_EQ(stack->store.counts().total(), 0u);
  EXPECT_TRUE(link.published().empty());
}

// A revoked token is refused from the next request on, by the running server.
TEST_F(ServerHttp, ARevokedTokenIsRefusedFromTheNextRequest) {
  const auto issued = stack->tokens.add(Role::viewer, "wall-screen");
  const auto c = stack->client(issued.token);
  EXPECT_EQ(c->Get("/api/v1/requests")->status, 200);
  // Revoked through a store of its own on the file, as the token command does from another process.
  TokenStore(stack->tokens.file()).revoke(issued.info.credential.token_id);
  expect_json_error(c->Get("/api/v1/requests"), 401);
  EXPECT_EQ(stack->client()->Get("/api/v1/requests")->status, 200) << "other tokens still work";
}

// Roles: a viewer reads everything and changes nothing; a device submits, and reads and cancels
// only what it submitted; an operator does everything. Each request names its submitter.
TEST_F(ServerHttp, EachRoleMayDoWhatItsRoleAllowsAndNoMore) {
  const auto ward3 = stack->client(stack->tokens.add(Role::device, "ward3-handheld").token);
  const auto ward4 = stack->client(stack->tokens.add(Role::device, "ward4-handheld").token);
  const auto viewer = stack->client(stack->tokens.add(Role::viewer, "wall-screen").token);
  const auto operator_client = stack->client();

  ASSERT_EQ(post(*ward3, test::good_request())->status, 201);   // 1
  ASSERT_EQ(post(*ward4, test::good_request())->status, 201);   // 2
  ASSERT_EQ(post(*operator_client, test::good_request())->status, 201);  // 3
  const auto refused = post(*viewer, test::good_request());
  expect_json_error(refused, 403);
  EXPECT_EQ(body_of(refused)["role"], "viewer");
  EXPECT_EQ(stack->store.counts().total(), 3u) << "the viewer's POST stored nothing";
  EXPECT_EQ(body_of(operator_client->Get("/api/v1/requests/1"))["submitted_by"], "ward3-handheld");
  EXPECT_EQ(body_of(operator_client->Get("/api/v1/requests/3"))["submitted_by"], "test-operator");

  // A device lists and reads its own only.
  const json own = body_of(ward3->Get("/api/v1/requests"));
  ASSERT_EQ(own["requests"].size(), 1u) << own.dump();
  EXPECT_EQ(own["requests"][0]["id"], 1);
  EXPECT_EQ(own["total"], 1);
  EXPECT_EQ(ward3->Get("/api/v1/requests/1")->status, 200);
  expect_json_error(ward3->Get("/api/v1/requests/2"), 403);
  expect_json_error(ward3->Get("/api/v1/trace"), 403);
  EXPECT_EQ(ward3->Get("/api/v1/robots")->status, 200);
  EXPECT_EQ(ward3->Get("/api/v1/map")->status, 200);
  EXPECT_EQ(ward3->Get("/api/v1/requests/99")->status, 404);

  // The viewer and the operator read every request and the trace.
  for (httplib::Client* c : {viewer.get(), operator_client.get()}) {
    EXPECT_EQ(body_of(c->Get("/api/v1/requests"))["total"], 3);
    EXPECT_EQ(c->Get("/api/v1/requests/2")->status, 200);
    EXPECT_EQ(c->Get("/api/v1/trace")->status, 200);
  }

  // Cancelling: a device its own only, a viewer nothing, an operator any.
  expect_json_error(ward3->Delete("/api/v1/requests/2"), 403);
  expect_json_error(viewer->Delete("/api/v1/requests/2"), 403);
  EXPECT_EQ(stack->store.get(2)->state.status, RequestStatus::pending) << "refused cancels change nothing";
  EXPECT_EQ(ward3->Delete("/api/v1/requests/1")->status, 200);
  EXPECT_EQ(operator_client->Delete("/api/v1/requests/2")->status, 200);
  EXPECT_EQ(stack->store.get(1)->state.status, RequestStatus::cancelled);
  EXPECT_EQ(stack->store.get(2)->state.status, RequestStatus::cancelled);
}

// Idempotency keys are each submitter's own: another device's identical key makes a request of its own.
TEST_F(ServerHttp, IdempotencyKeysAreScopedToTheirSubmitter) {
  const auto ward3 = stack->client(stack->tokens.add(Role::device, "ward3-handheld").token);
  const auto ward4 = stack->client(stack->tokens.add(Role::device, "ward4-handheld").token);
  const httplib::Headers key = {{"Idempotency-Key", "0001"}};
  const auto first = ward3->Post("/api/v1/requests", key, test::good_request().dump(), "application/json");
  const auto other = ward4->Post("/api/v1/requests", key, test::good_request().dump(), "application/json");
  const auto again = ward3->Post("/api/v1/requests", key, test::good_request().dump(), "application/json");
  ASSERT_TRUE(first && other && again);
  EXPECT_EQ(body_of(first)["id"], 1);
  EXPECT_EQ(body_of(other)["id"], 2);
  EXPECT_EQ(other->get_header_value("Idempotent-Replayed"), "");
  EXPECT_EQ(body_of(again)["id"], 1);
  EXPECT_EQ(again->get_header_value("Idempotent-Replayed"), "true");
}

TEST_F(ServerHttp, GetShowsWhatTheFleetReported) {
  post(*client, test::good_request());
  stack->service.on_awarded(1, RobotId{1, 2}, 3000);
  TaskEvent e;
  e.kind = TaskEvent::Kind::picked_up;
  e.robot = {1, 2};
  e.request = 1;
  e.t = 9000;
  stack->service.on_task_event(e);
  e.kind = TaskEvent::Kind::delivered;
  e.t = 405500;
  e.penalty = 5500;
  stack->service.on_task_event(e);
  const json shown = body_of(client->Get("/api/v1/requests/1"));
  EXPECT_EQ(shown["status"], "completed");
  EXPECT_EQ(shown["robot"], "R1_2");
  EXPECT_EQ(shown["awarded_time"], 3.0);
  EXPECT_EQ(shown["picked_up_time"], 9.0);
  EXPECT_EQ(shown["delivered_time"], 405.5);
  EXPECT_EQ(shown["penalty_s"], 5.5);
}

// A priority is stored with the request and shown as sent; a bad one is a field error.
TEST_F(ServerHttp, APriorityIsKeptAndABadOneNamed) {
  json b = test::good_request();
  b["priority"] = "stat";
  const auto created = post(*client, b);
  ASSERT_EQ(created->status, 201);
  EXPECT_EQ(body_of(client->Get("/api/v1/requests/1"))["priority"], "stat");
  EXPECT_EQ(stack->store.get(1)->request.priority, Priority::stat);
  b["priority"] = "high";
  const auto refused = post(*client, b);
  expect_json_error(refused, 400);
  EXPECT_EQ(fields_of(refused), (std::vector<std::string>{"priority"}));
}

TEST_F(ServerHttp, BadRequestsListEveryFailingField) {
  // The section-3.5 cases of tests/request_test.cpp, through HTTP.
  const json bad = {{"pickup", "Nowhere"}, {"dropoff", 3},   {"type", "T1"},         {"demand_kg", -2},
                    {"earliest_time", 50}, {"deadline", 40}, {"constraint", "firm"}, {"priority", 1}};
  auto r = post(*client, bad);
  expect_json_error(r, 400);
  EXPECT_EQ(body_of(r)["error"], "invalid request");
  EXPECT_EQ(fields_of(r), (std::vector<std::string>{"priority", "pickup", "dropoff", "demand_kg", "deadline", "constraint"}));
  const json refused = body_of(r);
  for (const auto& f : refused["fields"]) EXPECT_FALSE(f["reason"].get<std::string>().empty());

  r = post(*client, json::object());
  expect_json_error(r, 400);
  EXPECT_EQ(fields_of(r), (std::vector<std::string>{"pickup", "dropoff", "type", "demand_kg", "deadline", "constraint"}));

  json b = test::good_request();
  b["type"] = "T2";  // CL0 only, 60 kg
  b["demand_kg"] = 61;
  r = post(*client, b);
  EXPECT_EQ(fields_of(r), (std::vector<std::string>{"demand_kg"}));
  EXPECT_NE(body_of(r)["fields"][0]["reason"].get<std::string>().find("largest 60 kg"), std::string::npos);

  b = test::good_request();
  b["type"] = "T9";
  b["deadline"] = "soon";
  EXPECT_EQ(fields_of(post(*client, b)), (std::vector<std::string>{"type", "deadline"}));

  link.time = 450000;  // the deadline, 400 s, is now in the past
  r = post(*client, test::good_request());
  EXPECT_EQ(fields_of(r), (std::vector<std::string>{"deadline"}));
  EXPECT_NE(body_of(r)["fields"][0]["reason"].get<std::string>().find("arrival time (450 s)"), std::string::npos);

  r = post(*client, json::array({1, 2}));
  EXPECT_EQ(fields_of(r), (std::vector<std::string>{"(body)"}));
  EXPECT_EQ(stack->store.counts().total(), 0u);  // nothing stored, no id used up
  EXPECT_EQ(body_of(post(*client, [] {
              json g = test::good_request();
              g["deadline"] = 900;
              return g;
            }()))["id"],
            1);
}

TEST_F(ServerHttp, NonJsonOversizedAndWronglyTypedBodies) {
  auto r = client->Post("/api/v1/requests", "{\"pickup\": ", "application/json");
  expect_json_error(r, 400);
  EXPECT_EQ(body_of(r)["error"], "invalid JSON");
  EXPECT_EQ(fields_of(r), (std::vector<std::string>{"(body)"}));

  r = client->Post("/api/v1/requests", std::string(64 * 1024 + 1, ' '), "application/json");
  expect_json_error(r, 413);
  EXPECT_EQ(body_of(r)["limit_bytes"], 65536);
  // Exactly at the limit is read (and refused only for what it says).
  r = client->Post("/api/v1/requests", std::string(64 * 1024, ' '), "application/json");
  expect_json_error(r, 400);

  // Deeply nested, and not UTF-8: refused like any other bad body, without harm to the server.
  r = client->Post("/api/v1/requests", std::string(20000, '[') + std::string(20000, ']'), "application/json");
  EXPECT_EQ(fields_of(r), (std::vector<std::string>{"(body)"}));
  r = client->Post("/api/v1/requests", "{\"pickup\": \"\xff\xfe\"}", "application/json");
  expect_json_error(r, 400);
  EXPECT_EQ(body_of(r)["error"], "invalid JSON");

  r = client->Post("/api/v1/requests", test::good_request().dump(), "text/plain");
  expect_json_error(r, 415);
  EXPECT_EQ(body_of(r)["got"], "text/plain");
  r = client->Post("/api/v1/requests", test::good_request().dump(), "application/json; charset=utf-8");
  EXPECT_EQ(r->status, 201);
  // The connection is still usable after every refusal.
  EXPECT_EQ(client->Get("/healthz")->status, 200);
}

TEST_F(ServerHttp, UnknownRoutesIdsAndMethods) {
  auto r = client->Get("/api/v2/requests");
  expect_json_error(r, 404);
  EXPECT_EQ(body_of(r)["path"], "/api/v2/requests");
  expect_json_error(client->Get("/"), 404);

  r = client->Get("/api/v1/requests/42");
  expect_json_error(r, 404);
  EXPECT_EQ(body_of(r)["id"], 42);
  expect_json_error(client->Delete("/api/v1/requests/42"), 404);

  for (const char* id : {"abc", "1.5", "7x", "99999999999999999999", ""}) {
    r = client->Get((std::string("/api/v1/requests/") + id).c_str());
    expect_json_error(r, 400);
    EXPECT_EQ(fields_of(r), (std::vector<std::string>{"id"})) << id;
  }

  r = client->Get("/api/v1/requests/1?verbose=1");
  expect_json_error(r, 400);
  EXPECT_EQ(fields_of(r), (std::vector<std::string>{"verbose"}));
  EXPECT_EQ(fields_of(client->Get("/healthz?full")), (std::vector<std::string>{"full"}));

  r = client->Put("/api/v1/requests", test::good_request().dump(), "application/json");
  expect_json_error(r, 405);
  EXPECT_EQ(r->get_header_value("Allow"), "GET, POST, OPTIONS");
  r = client->Patch("/api/v1/requests/1", "{}", "application/json");
  expect_json_error(r, 405);
  EXPECT_EQ(r->get_header_value("Allow"), "GET, DELETE, OPTIONS");
  expect_json_error(client->Post("/healthz", "{}", "application/json"), 405);
  expect_json_error(client->Delete("/api/v1/robots"), 405);
  expect_json_error(client->Post("/api/v1/map", "", "application/json"), 405);
  r = client->Options("/api/v1/trace");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 204);
  EXPECT_EQ(r->get_header_value("Allow"), "GET, OPTIONS");
}

TEST_F(ServerHttp, ListFiltersByStatusWithLimitAndOffset) {
  for (int i = 0; i < 5; ++i) post(*client, test::good_request());
  stack->service.on_awarded(2, RobotId{0, 0}, 100);
  stack->service.on_awarded(4, RobotId{0, 1}, 100);
  stack->service.on_rejected(5, "capacity exceeded", 100);

  json list = body_of(client->Get("/api/v1/requests"));
  EXPECT_EQ(list["total"], 5);
  EXPECT_EQ(list["requests"].size(), 5u);
  EXPECT_EQ(list["limit"], 100);
  EXPECT_EQ(list["offset"], 0);

  list = body_of(client->Get("/api/v1/requests?status=in_progress"));
  EXPECT_EQ(list["total"], 2);
  ASSERT_EQ(list["requests"].size(), 2u);
  EXPECT_EQ(list["requests"][0]["id"], 2);
  EXPECT_EQ(list["requests"][1]["id"], 4);
  EXPECT_EQ(list["requests"][1]["robot"], "R0_1");

  list = body_of(client->Get("/api/v1/requests?status=pending&limit=1&offset=1"));
  EXPECT_EQ(list["total"], 2);
  ASSERT_EQ(list["requests"].size(), 1u);
  EXPECT_EQ(list["requests"][0]["id"], 3);
  EXPECT_EQ(body_of(client->Get("/api/v1/requests?status=rejected"))["requests"][0]["reason"], "capacity exceeded");
  EXPECT_EQ(body_of(client->Get("/api/v1/requests?status=completed"))["requests"].size(), 0u);

  auto r = client->Get("/api/v1/requests?status=done");
  expect_json_error(r, 400);
  EXPECT_EQ(fields_of(r), (std::vector<std::string>{"status"}));
  r = client->Get("/api/v1/requests?limit=0&offset=-1&sort=id");
  EXPECT_EQ(fields_of(r), (std::vector<std::string>{"sort", "limit", "offset"}));
  EXPECT_EQ(fields_of(client->Get("/api/v1/requests?limit=1001")), (std::vector<std::string>{"limit"}));
}

TEST_F(ServerHttp, CancelPendingIsAllowedPickedUpIsAConflict) {
  for (int i = 0; i < 3; ++i) post(*client, test::good_request());
  link.time = 4000;
  auto r = client->Delete("/api/v1/requests/1");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(body_of(r)["status"], "cancelled");
  EXPECT_EQ(body_of(r)["cancelled_time"], 4.0);
  EXPECT_EQ(link.cancels(), (std::vector<std::pair<RequestId, Millis>>{{1, 4000}}));

  // Awarded but not yet picked up: the robot is told to drop it.
  stack->service.on_awarded(2, RobotId{2, 0}, 4100);
  r = client->Delete("/api/v1/requests/2");
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(body_of(r)["robot"], "R2_0");

  stack->service.on_awarded(3, RobotId{2, 1}, 4200);
  TaskEvent picked;
  picked.kind = TaskEvent::Kind::picked_up;
  picked.robot = {2, 1};
  picked.request = 3;
  picked.t = 5000;
  stack->service.on_task_event(picked);
  r = client->Delete("/api/v1/requests/3");
  expect_json_error(r, 409);
  EXPECT_EQ(body_of(r)["status"], "in_progress");
  EXPECT_EQ(body_of(r)["reason"], "already picked up by R2_1 at 5.000 s");

  r = client->Delete("/api/v1/requests/1");
  expect_json_error(r, 409);
  EXPECT_EQ(body_of(r)["status"], "cancelled");
  EXPECT_EQ(body_of(r)["reason"], "already cancelled");
  EXPECT_EQ(body_of(client->Get("/api/v1/requests/3"))["status"], "in_progress");
}

TEST_F(ServerHttp, RobotsMapHealthAndTrace) {
  EXPECT_EQ(body_of(client->Get("/api/v1/robots")), json::object());
  stack->service.on_robot_state({{"robot", "R2_4"}, {"time_s", 0.1}, {"x", 3.5}, {"status", "FREE"}});
  const json robots = body_of(client->Get("/api/v1/robots"));
  EXPECT_EQ(robots["R2_4"]["x"], 3.5);

  const json map = body_of(client->Get("/api/v1/map"));
  EXPECT_EQ(map["name"], "hospital");
  ASSERT_EQ(map["locations"].size(), 24u);
  EXPECT_EQ(map["locations"][0], (json{{"name", "Emergency"}, {"kind", "service"}, {"x", 4.5}, {"y", 3.5}}));
  EXPECT_EQ(map["locations"][21]["kind"], "dock");
  EXPECT_EQ(map["width_m"], 52.0);

  post(*client, test::good_request());
  post(*client, test::good_request());
  stack->service.on_awarded(2, RobotId{0, 0}, 10);
  const json health = body_of(client->Get("/healthz"));
  EXPECT_EQ(health["status"], "ok");
  EXPECT_EQ(health["requests"]["total"], 2);
  EXPECT_EQ(health["requests"]["pending"], 1);
  EXPECT_EQ(health["requests"]["in_progress"], 1);
  EXPECT_EQ(health["robots_reporting"], 1);
  EXPECT_EQ(health["trace_records"], 3);
  EXPECT_EQ(health["robots_alive"], 0);  // R2_4's state did not say

  // Ready for requests once every robot alive sees every other (fleet_seen counts itself).
  stack->service.on_robot_state({{"robot", "R2_4"}, {"time_s", 0.2}, {"alive", true}, {"fleet_seen", 2}});
  stack->service.on_robot_state({{"robot", "R0_0"}, {"time_s", 0.2}, {"alive", true}, {"fleet_seen", 1}});
  const json filling = body_of(client->Get("/healthz"));
  EXPECT_EQ(filling["robots_alive"], 2);
  EXPECT_EQ(filling["robots_seeing_all"], 1);
  stack->service.on_robot_state({{"robot", "R0_0"}, {"time_s", 0.3}, {"alive", true}, {"fleet_seen", 2}});
  EXPECT_EQ(body_of(client->Get("/healthz"))["robots_seeing_all"], 2);

  auto r = client->Get("/api/v1/trace");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/x-ndjson");
  std::istringstream lines(r->body);
  std::vector<json> records;
  for (std::string line; std::getline(lines, line);) records.push_back(json::parse(line));
  ASSERT_EQ(records.size(), 3u);
  EXPECT_EQ(records[2]["event"], "awarded");
  EXPECT_EQ(records[2]["robot"], "R0_0");
  // The same bytes as the --trace file.
  std::ifstream file(dir / "t.jsonl");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(file), {}), r->body);

  r = client->Get("/api/v1/trace?since=2");
  EXPECT_EQ(std::count(r->body.begin(), r->body.end(), '\n'), 1);
  EXPECT_EQ(json::parse(r->body)["seq"], 3);
  EXPECT_EQ(client->Get("/api/v1/trace?since=3")->body, "");
  r = client->Get("/api/v1/trace?limit=2");
  EXPECT_EQ(std::count(r->body.begin(), r->body.end(), '\n'), 2);
  r = client->Get("/api/v1/trace?since=x");
  expect_json_error(r, 400);
  EXPECT_EQ(fields_of(r), (std::vector<std::string>{"since"}));
}

TEST_F(ServerHttp, EveryAcceptedRequestSurvivesARestartAndIsOfferedAgain) {
  std::vector<json> accepted;
  for (int i = 0; i < 30; ++i) {
    json b = test::good_request();
    b["demand_kg"] = i;
    const auto r = post(*client, b);
    ASSERT_EQ(r->status, 201);
    accepted.push_back(body_of(client->Get(body_of(r)["link"].get<std::string>().c_str())));
  }
  stack->service.on_awarded(3, RobotId{0, 2}, 100);
  stack->service.on_rejected(4, "capacity exceeded", 100);
  client->Delete("/api/v1/requests/5");
  accepted[2] = body_of(client->Get("/api/v1/requests/3"));
  accepted[3] = body_of(client->Get("/api/v1/requests/4"));
  accepted[4] = body_of(client->Get("/api/v1/requests/5"));

  client.reset();
  stack.reset();  // server, service and database closed
  RecordingLink fresh;
  stack = std::make_unique<Stack>(dir / "q.db", fresh, ServiceOptions{dir / "t.jsonl", nullptr});
  EXPECT_EQ(stack->service.republish_unresolved(), 28u);
  client = stack->client();
  for (const json& before : accepted)
    EXPECT_EQ(body_of(client->Get(before["link"].get<std::string>().c_str())), before);
  std::vector<RequestId> offered = fresh.published_ids();
  EXPECT_EQ(offered.size(), 28u);
  EXPECT_TRUE(std::find(offered.begin(), offered.end(), 3) != offered.end());  // in progress: offered too
  EXPECT_TRUE(std::find(offered.begin(), offered.end(), 4) == offered.end());
  EXPECT_TRUE(std::find(offered.begin(), offered.end(), 5) == offered.end());
  EXPECT_EQ(body_of(post(*client, test::good_request()))["id"], 31);
}

// 64 devices with kept-alive connections, 20 requests each, all at once.
// A fault behind a handler (here the fleet link) is the server's, not the client's: a 500 with a
// JSON body, logged with the request it happened on, and the connection still serves. Anything
// thrown that is not a std::exception reaches cpp-httplib's exception handler, which does the same.
class FaultyLink : public RecordingLink {
 public:
  void publish_request(const ServiceRequest&) override {
    if (non_standard) throw 42;
    throw std::runtime_error("the link is down");
  }
  bool non_standard = false;
};

TEST(ServerHttpFaults, AFaultBehindAHandlerIsA500ThatIsLogged) {
  TempDir dir;
  FaultyLink link;
  std::mutex log_mutex;
  std::vector<std::string> logged;
  HttpOptions http;
  http.log = [&](const std::string& message) {
    const std::lock_guard lock(log_mutex);
    logged.push_back(message);
  };
  Stack stack(dir / "q.db", link, {}, http);
  const auto client = stack.client();

  for (const bool non_standard : {false, true}) {
    link.non_standard = non_standard;
    const auto r = post(*client, test::good_request());
    ASSERT_TRUE(r) << httplib::to_string(r.error());
    EXPECT_EQ(r->status, 500);
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
    EXPECT_EQ(body_of(r), (json{{"error", "internal error"}}));
  }
  const auto health = client->Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  const std::lock_guard lock(log_mutex);
  EXPECT_EQ(logged, (std::vector<std::string>{"internal error on POST /api/v1/requests: the link is down",
                                              "internal error on POST /api/v1/requests: unknown exception"}));
}

TEST(ServerHttpLoad, SixtyFourDevicesPostingAtOnceLoseNothing) {
  TempDir dir;
  RecordingLink link;
  auto owned = std::make_unique<Stack>(dir / "q.db", link);
  Stack& stack = *owned;
  constexpr int kDevices = 64, kEach = 20;
  std::vector<std::vector<RequestId>> ids(kDevices);
  std::vector<int> failures(kDevices, 0);
  std::atomic<int> ready{0};
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::thread> devices;
  for (int d = 0; d < kDevices; ++d)
    devices.emplace_back([&, d] {
      auto c = stack.client();
      ++ready;
      while (ready.load() < kDevices) std::this_thread::yield();  // start together
      for (int i = 0; i < kEach; ++i) {
        const auto r = post(*c, test::good_request());
        if (!r || r->status != 201) {
          ++failures[d];
          continue;
        }
        ids[d].push_back(json::parse(r->body)["id"].get<RequestId>());
      }
    });
  for (auto& t : devices) t.join();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("[ figures  ] %d devices x %d POSTs: %.3f s wall, %.0f requests/s\n", kDevices, kEach, wall_s,
              kDevices * kEach / wall_s);
  RecordProperty("wall_ms", static_cast<int>(wall_s * 1000));

  std::set<RequestId> distinct;
  for (int d = 0; d < kDevices; ++d) {
    EXPECT_EQ(failures[d], 0) << "device " << d;
    EXPECT_TRUE(std::is_sorted(ids[d].begin(), ids[d].end()));  // one device's requests in its order
    distinct.insert(ids[d].begin(), ids[d].end());
  }
  EXPECT_EQ(distinct.size(), static_cast<std::size_t>(kDevices * kEach));
  EXPECT_EQ(*distinct.begin(), 1);
  EXPECT_EQ(*distinct.rbegin(), kDevices * kEach);
  EXPECT_EQ(stack.store.counts().total(), static_cast<std::size_t>(kDevices * kEach));
  EXPECT_EQ(link.published().size(), static_cast<std::size_t>(kDevices * kEach));
  // Published in id order, with arrival times that never go back.
  const auto published = link.published();
  for (std::size_t i = 1; i < published.size(); ++i) {
    EXPECT_EQ(published[i].id, published[i - 1].id + 1);
    EXPECT_GE(published[i].arrival, published[i - 1].arrival);
  }
  owned.reset();
  const RequestStore reopened(dir / "q.db", test::fleet(), test::map().distances());
  EXPECT_EQ(reopened.unresolved().size(), static_cast<std::size_t>(kDevices * kEach));
}

// The latencies are printed, not asserted: tests run beside others on a shared machine.
TEST(ServerHttpLoad, AThousandSequentialPostsOnOneConnectionAreAllStored) {
  TempDir dir;
  RecordingLink link;
  Stack stack(dir / "q.db", link);
  auto c = stack.client();
  constexpr int kRequests = 1000;
  std::vector<double> us;
  us.reserve(kRequests);
  for (int i = 0; i < kRequests; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = post(*c, test::good_request());
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 201);
  }
  std::sort(us.begin(), us.end());
  std::printf("[ figures  ] %d sequential POSTs on one kept-alive connection: median %.0f us, p90 %.0f us, "
              "p99 %.0f us, max %.0f us\n",
              kRequests, us[kRequests / 2], us[kRequests * 9 / 10], us[kRequests * 99 / 100], us.back());
  RecordProperty("median_us", static_cast<int>(us[kRequests / 2]));
  EXPECT_EQ(stack.store.counts().total(), static_cast<std::size_t>(kRequests));
}

}  // namespace
}  // namespace hmr::server

namespace hmr::server {
namespace {

// A TCP connection to the server that sends what it is told and nothing more: an idle or
// half-sent client.
class RawConnection {
 public:
  explicit RawConnection(int port) : fd_(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0)) {
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<std::uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = fd_ >= 0 && ::connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0;
  }
  ~RawConnection() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;
  bool connected() const { return connected_; }
  void send(const std::string& bytes) const { ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL); }
  // True once the server has closed its end (a read returns end of file), within `timeout`.
  bool closed_by_server(std::chrono::milliseconds timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    char buffer[4096];
    while (std::chrono::steady_clock::now() < deadline) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
      if (n == 0 || (n < 0 && errno == ECONNRESET)) return true;
    }
    return false;
  }

 private:
  int fd_;
  bool connected_ = false;
};

// Three hundred connections that send nothing do not hold up a device's POST. With a pool of
// threads each idle connection would hold one until its keep-alive timeout (30 s here), and the
// POST would wait behind them far past its 5 s read timeout.
TEST(ServerHttpLoad, ThreeHundredIdleConnectionsDoNotHoldUpAPost) {
  TempDir dir;
  RecordingLink link;
  HttpOptions http;
  http.keep_alive_timeout = std::chrono::seconds(30);
  Stack stack(dir / "q.db", link, {}, http);
  std::vector<std::unique_ptr<RawConnection>> idle;
  for (int i = 0; i < 300; ++i) {
    idle.push_back(std::make_unique<RawConnection>(stack.port));
    ASSERT_TRUE(idle.back()->connected()) << i;
  }
  // A device's POSTs on a new connection each, as a handheld waking from sleep connects anew.
  const auto median_post_ms = [&](int posts) {
    std::vector<double> ms;
    for (int i = 0; i < posts; ++i) {
      auto device = stack.client();
      device->set_connection_timeout(5, 0);
      device->set_read_timeout(5, 0);
      const auto start = std::chrono::steady_clock::now();
      const auto r = post(*device, test::good_request());
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
      EXPECT_TRUE(r && r->status == 201) << (r ? r->body : httplib::to_string(r.error()));
    }
    std::sort(ms.begin(), ms.end());
    return ms[ms.size() / 2];
  };
  const double with_idle = median_post_ms(20);
  idle.clear();
  const double without = median_post_ms(20);
  std::printf("[ figures  ] median POST on a new connection: %.2f ms with 300 idle connections open, %.2f ms "
              "without (ratio %.2f)\n", with_idle, without, with_idle / without);
  EXPECT_EQ(stack.store.counts().total(), 40u);
}

// Past its connections the server answers 503 with Retry-After, stores nothing and closes; once
// connections end it serves again.
TEST(ServerHttpLoad, PastItsConnectionsTheServerAnswers503AndServesAgainWhenTheyEnd) {
  TempDir dir;
  RecordingLink link;
  HttpOptions http;
  http.max_connections = 4;
  http.keep_alive_timeout = std::chrono::seconds(30);
  Stack stack(dir / "q.db", link, {}, http);
  std::vector<std::unique_ptr<RawConnection>> idle;
  for (int i = 0; i < 4; ++i) idle.push_back(std::make_unique<RawConnection>(stack.port));
  auto device = stack.client();
  const auto refused = post(*device, test::good_request());
  ASSERT_TRUE(refused) << httplib::to_string(refused.error());
  EXPECT_EQ(refused->status, 503) << refused->body;
  EXPECT_EQ(refused->get_header_value("Retry-After"), "1");
  EXPECT_EQ(refused->get_header_value("Connection"), "close");
  EXPECT_EQ(body_of(refused)["error"], "server busy");
  EXPECT_EQ(stack.store.counts().total(), 0u);
  idle.clear();
  EXPECT_TRUE(hmr::test::eventually(
      [&] {
        const auto r = post(*stack.client(), test::good_request());
        return r && r->status == 201;
      },
      std::chrono::seconds(10), std::chrono::milliseconds(50)));
  EXPECT_EQ(stack.store.counts().total(), 1u);
}

// A link that holds every publication until released: requests stay in flight for as long as
// the test wants.
class GatedLink : public test::RecordingLink {
 public:
  void publish_request(const ServiceRequest& r) override {
    std::unique_lock lock(gate_mutex_);
    ++waiting_;
    opened_.wait(lock, [&] { return open_; });
    lock.unlock();
    RecordingLink::publish_request(r);
  }
  void open() {
    {
      const std::lock_guard lock(gate_mutex_);
      open_ = true;
    }
    opened_.notify_all();
  }

 private:
  std::mutex gate_mutex_;
  std::condition_variable opened_;
  bool open_ = false;
  int waiting_ = 0;
};

// Past its requests in flight the server answers 503 with Retry-After at once, rather than
// queueing behind the store; /healthz still answers; the requests in flight complete.
TEST(ServerHttpLoad, PastItsRequestsInFlightTheServerAnswers503AndTheOthersComplete) {
  TempDir dir;
  GatedLink link;
  HttpOptions http;
  http.max_in_flight = 2;
  Stack stack(dir / "q.db", link, {}, http);
  std::vector<std::thread> posting;
  std::atomic<int> created{0};
  for (int i = 0; i < 2; ++i)
    posting.emplace_back([&] {
      const auto r = post(*stack.client(), test::good_request());
      if (r && r->status == 201) ++created;
    });
  ASSERT_TRUE(hmr::test::eventually([&] { return stack.http->in_flight() == 2; }, std::chrono::seconds(10),
                                    std::chrono::milliseconds(5)));
  const auto refused = post(*stack.client(), test::good_request());
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 503) << refused->body;
  EXPECT_EQ(refused->get_header_value("Retry-After"), "1");
  EXPECT_EQ(stack.client()->Get("/api/v1/robots")->status, 503);
  EXPECT_EQ(stack.client()->Get("/healthz")->status, 200) << "health is always answered";
  link.open();
  for (auto& t : posting) t.join();
  EXPECT_EQ(created.load(), 2);
  EXPECT_EQ(stack.store.counts().total(), 2u);
  EXPECT_EQ(post(*stack.client(), test::good_request())->status, 201);
}

// A connection that sends nothing is closed at the keep-alive timeout, one that stops halfway
// through its request at the read timeout: neither holds the server's resources for good.
TEST(ServerHttpLoad, IdleAndHalfSentConnectionsAreClosed) {
  TempDir dir;
  RecordingLink link;
  HttpOptions http;
  http.keep_alive_timeout = std::chrono::seconds(1);
  http.read_timeout = std::chrono::seconds(1);
  Stack stack(dir / "q.db", link, {}, http);
  RawConnection idle(stack.port);
  RawConnection half_sent(stack.port);
  half_sent.send("POST /api/v1/requests HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n");
  EXPECT_TRUE(idle.closed_by_server(std::chrono::seconds(10)));
  EXPECT_TRUE(half_sent.closed_by_server(std::chrono::seconds(10)));
  EXPECT_EQ(stack.store.counts().total(), 0u);
}

}  // namespace
}  // namespace hmr::server
