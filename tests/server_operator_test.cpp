// The operator's surface of the request server over real sockets: the event stream
// (/api/v1/events), the metrics (/metrics, checked by promtool), the map's walls, the session,
// the fleet and the dashboard's static files. promtool's check of a scrape: metrics_promtool_test.cpp.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "process_harness.hpp"
#include "server_metrics_day.hpp"

namespace hmr::server {
namespace {

using nlohmann::json;
using test::body_of;
using test::post;
using test::RecordingLink;
using test::Stack;
using test::TempDir;


struct Event {
  std::string id, type, data;
  json body() const { return json::parse(data); }
};

std::vector<Event> parse_events(const std::string& text) {
  std::vector<Event> events;
  std::size_t at = 0;
  for (std::size_t end; (end = text.find("\n\n", at)) != std::string::npos; at = end + 2) {
    Event e;
    std::istringstream block(text.substr(at, end - at));
    for (std::string line; std::getline(block, line);) {
      if (line.rfind("id: ", 0) == 0) e.id = line.substr(4);
      else if (line.rfind("event: ", 0) == 0) e.type = line.substr(7);
      else if (line.rfind("data: ", 0) == 0) e.data += line.substr(6);
    }
    events.push_back(e);
  }
  return events;
}

std::vector<Event> of_type(const std::vector<Event>& events, const std::string& type) {
  std::vector<Event> out;
  for (const auto& e : events)
    if (e.type == type) out.push_back(e);
  return out;
}

// Reads GET `path` as an event stream until `done(events so far)`, calling `on_open` once the
// hello event has come; a stream silent for the client's read timeout (5 s) ends it too.
std::vector<Event> read_stream(const Stack& stack, const std::string& token, const std::string& path,
                               const httplib::Headers& headers, const std::function<void()>& on_open,
                               const std::function<bool(const std::vector<Event>&)>& done) {
  auto c = stack.client(token);
  c->set_read_timeout(5, 0);
  std::string text;
  bool opened = false;
  std::vector<Event> events;
  c->Get(path, headers, [&](const char* data, std::size_t length) {
    text.append(data, length);
    events = parse_events(text);
    if (!opened && !of_type(events, "hello").empty()) {
      opened = true;
      if (on_open) on_open();
    }
    return !done(events);
  });
  return events;
}

bool has_trace(const std::vector<Event>& events, const std::string& name) {
  for (const auto& e : of_type(events, "trace"))
    if (e.body()["event"] == name) return true;
  return false;
}

class ServerOperator : public ::testing::Test {
 protected:
  TempDir dir;
  RecordingLink link;
  std::unique_ptr<Stack> stack = std::make_unique<Stack>(dir / "q.db", link);
  std::unique_ptr<httplib::Client> client = stack->client();
};

TEST_F(ServerOperator, TheEventStreamCarriesEachChangeWithItsSeqAndResumesFromLastEventId) {
  const auto events = read_stream(
      *stack, stack->operator_token, "/api/v1/events?interval_ms=100", {},
      [&] {
        ASSERT_EQ(post(*client, test::good_request())->status, 201);
        stack->service.on_awarded(1, RobotId{1, 2}, 3000);
      },
      [](const auto& e) { return has_trace(e, "awarded"); });
  ASSERT_TRUE(has_trace(events, "awarded"));
  const auto traces = of_type(events, "trace");
  ASSERT_EQ(traces.size(), 2u);
  EXPECT_EQ(traces[0].body()["event"], "received");
  // Each trace record's id is its seq, in order.
  for (const auto& t : traces) EXPECT_EQ(t.id, std::to_string(t.body()["seq"].get<std::int64_t>()));
  EXPECT_LT(std::stoll(traces[0].id), std::stoll(traces[1].id));
  // The request as it is now comes before its last record of the batch.
  const auto requests = of_type(events, "request");
  ASSERT_FALSE(requests.empty());
  EXPECT_EQ(requests.back().body()["status"], "in_progress");
  EXPECT_EQ(requests.back().body()["robot"], "R1_2");

  // Reconnecting after the first record: only what came after it.
  const auto resumed = read_stream(
      *stack, stack->operator_token, "/api/v1/events?interval_ms=100", {{"Last-Event-ID", traces[0].id}}, nullptr,
      [](const auto& e) { return has_trace(e, "awarded"); });
  const auto again = of_type(resumed, "trace");
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].id, traces[1].id);
  EXPECT_EQ(again[0].body()["event"], "awarded");
}

TEST_F(ServerOperator, TheEventStreamSendsTheRobotsThatMoved) {
  stack->service.on_robot_state({{"robot", "R0_0"}, {"alive", true}, {"time_s", 1.0}, {"x", 1.0}, {"y", 2.0}});
  stack->service.on_robot_state({{"robot", "R0_1"}, {"alive", true}, {"time_s", 1.0}, {"x", 3.0}, {"y", 4.0}});
  std::size_t robot_events = 0;
  const auto events = read_stream(
      *stack, stack->operator_token, "/api/v1/events?interval_ms=100", {}, nullptr,
      [&](const auto& e) {
        const auto robots = of_type(e, "robots");
        if (robots.size() == 1 && robot_events == 0) {
          ++robot_events;  // the first tick: every robot; then one moves
          stack->service.on_robot_state({{"robot", "R0_1"}, {"alive", true}, {"time_s", 2.0}, {"x", 5.0}, {"y", 4.0}});
        }
        return robots.size() >= 2;
      });
  const auto robots = of_type(events, "robots");
  ASSERT_EQ(robots.size(), 2u);
  EXPECT_TRUE(robots[0].body().contains("R0_0"));
  EXPECT_TRUE(robots[0].body().contains("R0_1"));
  EXPECT_EQ(robots[1].body().size(), 1u);
  EXPECT_EQ(robots[1].body()["R0_1"]["x"], 5.0);
}

TEST_F(ServerOperator, ADeviceStreamCarriesOnlyItsOwnRequests) {
  const std::string device = stack->tokens.add(Role::device, "ward3").token;
  ASSERT_EQ(post(*client, test::good_request())->status, 201);  // the operator's, request 1
  auto device_client = stack->client(device);
  ASSERT_EQ(post(*device_client, test::good_request())->status, 201);  // request 2
  const auto events = read_stream(*stack, device, "/api/v1/events?since=0&interval_ms=100", {}, nullptr,
                                  [](const auto& e) { return !of_type(e, "trace").empty(); });
  const auto traces = of_type(events, "trace");
  ASSERT_EQ(traces.size(), 1u);
  EXPECT_EQ(traces[0].body()["request"], 2);
  for (const auto& r : of_type(events, "request")) EXPECT_EQ(r.body()["id"], 2);
  // The other's record still moves the stream's id on, so a reconnect does not ask for it again.
  bool skipped_one = false;
  for (const auto& e : events) skipped_one = skipped_one || (e.type.empty() && e.id == "1");
  EXPECT_TRUE(skipped_one);
}

TEST_F(ServerOperator, EventStreamsPastTheirBoundAre503AndABadLastEventIdIs400) {
  stack.reset();
  HttpOptions options;
  options.max_event_streams = 1;
  stack = std::make_unique<Stack>(dir / "q.db", link, ServiceOptions{}, options);
  client = stack->client();
  int second_status = 0;
  read_stream(*stack, stack->operator_token, "/api/v1/events?interval_ms=100", {},
              [&] {
                const auto r = stack->client()->Get("/api/v1/events");
                second_status = r ? r->status : -1;
              },
              [&](const auto&) { return second_status != 0; });
  EXPECT_EQ(second_status, 503);
  const auto bad = client->Get("/api/v1/events", {{"Last-Event-ID", "yesterday"}});
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_EQ(body_of(bad)["fields"][0]["field"], "Last-Event-ID");
  // The first stream's place is given back once the server has seen it end: at the latest
  // at the second keep-alive after ten quiet ticks of 100 ms.
  EXPECT_TRUE(hmr::test::eventually([&] { return stack->http->event_streams() == 0; }, std::chrono::seconds(15)));
  const auto events = read_stream(*stack, stack->operator_token, "/api/v1/events", {}, nullptr,
                                  [](const auto& e) { return !of_type(e, "hello").empty(); });
  EXPECT_EQ(of_type(events, "hello").size(), 1u);
}

TEST_F(ServerOperator, AStoppingServerEndsItsEventStreamsWithoutWaitingForTheirTick) {
  std::atomic<long long> stopping_ms{-1};
  std::thread reader([&] {
    read_stream(*stack, stack->operator_token, "/api/v1/events?interval_ms=10000", {},
                [&] {
                  // From within the stream: stop() has to end it while the stream waits out its tick.
                  std::thread([&] {
                    const auto t0 = std::chrono::steady_clock::now();
                    stack->http->stop();
                    stopping_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                                      std::chrono::steady_clock::now() - t0).count();
                  }).detach();
                },
                [](const auto&) { return false; });  // until the server ends it
  });
  reader.join();
  ASSERT_TRUE(hmr::test::eventually([&] { return stopping_ms >= 0; }, std::chrono::seconds(10)));
  EXPECT_LT(stopping_ms, 5000) << "stop() waited for the stream's 10 s tick";
}

// The samples of an exposition: "name{labels}" -> value.
std::map<std::string, double> samples(const std::string& text) {
  std::map<std::string, double> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    const auto space = line.rfind(' ');
    out[line.substr(0, space)] = std::stod(line.substr(space + 1));
  }
  return out;
}

TEST_F(ServerOperator, MetricsCountTheQueueTheRobotsAndTheApi) {
  test::make_a_day(*stack, link, *client);
  client->Get("/no/such/path");
  const auto r = client->Get("/metrics");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "text/plain; version=0.0.4; charset=utf-8");
  const auto m = samples(r->body);
  EXPECT_EQ(m.at(R"(hmr_requests{status="completed",type="T1"})"), 1);
  EXPECT_EQ(m.at(R"(hmr_requests{status="in_progress",type="T1"})"), 1);
  EXPECT_EQ(m.at(R"(hmr_requests{status="pending",type="T1"})"), 1);
  EXPECT_EQ(m.at(R"(hmr_requests{status="cancelled",type="T1"})"), 1);
  EXPECT_EQ(m.at(R"(hmr_requests{status="rejected",type="T1"})"), 1);
  EXPECT_EQ(m.at(R"(hmr_requests{status="pending",type="T7"})"), 0);  // every series from the start
  EXPECT_EQ(m.at(R"(hmr_requests_rejected{reason="hard deadline missed",type="T1"})"), 1);
  EXPECT_EQ(m.at("hmr_queue_depth"), 1);
  // Awarded at 0.5 s and 4 s: one in each of the buckets up to 0.5 s and up to 5 s.
  EXPECT_EQ(m.at(R"(hmr_allocation_latency_seconds_bucket{le="0.25"})"), 0);
  EXPECT_EQ(m.at(R"(hmr_allocation_latency_seconds_bucket{le="0.5"})"), 1);
  EXPECT_EQ(m.at(R"(hmr_allocation_latency_seconds_bucket{le="2"})"), 1);
  EXPECT_EQ(m.at(R"(hmr_allocation_latency_seconds_bucket{le="5"})"), 2);
  EXPECT_EQ(m.at(R"(hmr_allocation_latency_seconds_bucket{le="+Inf"})"), 2);
  EXPECT_EQ(m.at("hmr_allocation_latency_seconds_count"), 2);
  EXPECT_DOUBLE_EQ(m.at("hmr_allocation_latency_seconds_sum"), 4.5);
  EXPECT_EQ(m.at(R"(hmr_delivery_lateness_seconds_bucket{constraint="hard",le="0"})"), 0);
  EXPECT_EQ(m.at(R"(hmr_delivery_lateness_seconds_bucket{constraint="hard",le="30"})"), 1);
  EXPECT_DOUBLE_EQ(m.at(R"(hmr_delivery_lateness_seconds_sum{constraint="hard"})"), 30);
  EXPECT_EQ(m.at(R"(hmr_delivery_lateness_seconds_count{constraint="soft"})"), 0);
  EXPECT_EQ(m.at("hmr_robots_alive"), 2);
  EXPECT_EQ(m.at(R"(hmr_robots{status="busy"})"), 1);
  EXPECT_EQ(m.at(R"(hmr_robot_battery_ratio{robot="R1_1",class="CL1"})"), 0.5);
  EXPECT_EQ(m.at(R"(hmr_robot_load_kg{robot="R1_1",class="CL1"})"), 5);
  EXPECT_EQ(m.at(R"(hmr_robot_status{robot="R1_1",class="CL1",status="busy"})"), 1);
  EXPECT_EQ(m.at(R"(hmr_robot_status{robot="R1_1",class="CL1",status="free"})"), 0);
  EXPECT_EQ(m.at(R"(hmr_http_requests_total{route="/api/v1/requests",method="POST",code="201"})"), 5);
  EXPECT_EQ(m.at(R"(hmr_http_requests_total{route="/api/v1/requests/{id}",method="DELETE",code="200"})"), 1);
  EXPECT_EQ(m.at(R"m(hmr_http_requests_total{route="(none)",method="GET",code="404"})m"), 1);
}

TEST_F(ServerOperator, MetricsAreForOperatorsAndViewers) {
  const std::string device = stack->tokens.add(Role::device, "ward3").token;
  const std::string viewer = stack->tokens.add(Role::viewer, "wall").token;
  EXPECT_EQ(stack->client(device)->Get("/metrics")->status, 403);
  EXPECT_EQ(stack->client(viewer)->Get("/metrics")->status, 200);
  EXPECT_EQ(stack->client("")->Get("/metrics")->status, 401);
}

TEST_F(ServerOperator, TheMapsWallsFleetAndSessionAreServed) {
  const json grid = body_of(client->Get("/api/v1/map/grid"));
  const OccupancyGrid& g = test::map().grid();
  ASSERT_EQ(grid["rows"].size(), static_cast<std::size_t>(g.height()));
  EXPECT_EQ(grid["width"], g.width());
  // The first row is the top one; a location's cell is floor.
  const NamedLocation& pharmacy = *std::find_if(test::map().locations().begin(), test::map().locations().end(),
                                                [](const NamedLocation& l) { return l.name == "Pharmacy"; });
  const GridCell c = g.cell_of(pharmacy.position);
  EXPECT_EQ(grid["rows"][g.height() - 1 - c.row].get<std::string>()[static_cast<std::size_t>(c.col)], '.');
  EXPECT_EQ(grid["rows"][0].get<std::string>()[0], '#');

  const json f = body_of(client->Get("/api/v1/fleet"));
  EXPECT_EQ(f["classes"].size(), test::fleet().classes.size());
  EXPECT_EQ(f["request_types"][0]["name"], "T1");

  const json me = body_of(client->Get("/api/v1/session"));
  EXPECT_EQ(me["role"], "operator");
  EXPECT_EQ(me["name"], "test-operator");
}

TEST_F(ServerOperator, TheDashboardIsServedWithoutATokenAndLoadsNothingFromOutside) {
  stack.reset();
  HttpOptions options;
  options.web_root = std::filesystem::path(HMR_DATA_DIR) / "web";
  stack = std::make_unique<Stack>(dir / "q.db", link, ServiceOptions{}, options);
  auto anonymous = stack->client("");
  const auto page = anonymous->Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->get_header_value("Content-Type").find("text/html"), std::string::npos);
  EXPECT_NE(page->body.find("<canvas id=\"map\""), std::string::npos);
  EXPECT_EQ(page->get_header_value("Content-Security-Policy").rfind("default-src 'self'", 0), 0u);
  const auto script = anonymous->Get("/app.js");
  ASSERT_TRUE(script);
  EXPECT_EQ(script->status, 200);
  EXPECT_NE(script->get_header_value("Content-Type").find("javascript"), std::string::npos);
  // No file of it names another origin.
  for (const char* name : {"index.html", "app.js", "style.css"}) {
    std::ifstream in(options.web_root / name);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(text.find("http://"), std::string::npos) << name;
    EXPECT_EQ(text.find("https://"), std::string::npos) << name;
  }
  // The API still asks for a token.
  EXPECT_EQ(anonymous->Get("/api/v1/requests")->status, 401);
  EXPECT_EQ(anonymous->Get("/nothing.html")->status, 404);
}

TEST(ServerOperatorConfig, AWebRootWithoutAnIndexIsRefused) {
  TempDir dir;
  RecordingLink link;
  HttpOptions options;
  options.web_root = dir.path();
  EXPECT_THROW(Stack(dir / "q.db", link, ServiceOptions{}, options), HttpError);
}

}  // namespace
}  // namespace hmr::server
