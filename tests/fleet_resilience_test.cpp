// The whole fleet under stress, as users run it: sim_world, request_server and one robot_agent
// process per robot over real Cyclone DDS and real HTTP (tests/fleet_harness.hpp). Each test has
// its own DDS domain and HTTP port (its process's test slot); ctest runs them alone (the fleet
// tier is RUN_SERIAL), since the whole-fleet test starts 82 processes.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <latch>
#include <map>
#include <mutex>
#include <regex>
#include <set>
#include <thread>

#include "hmr/fleet.hpp"
#include "fleet_harness.hpp"  // last: it includes httplib

namespace hmr {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;
using test::RunningFleet;

// Two robots per class (8 agents), but for the whole-fleet test.
constexpr int kPerClass = 2;
constexpr double kRtf = 20.0;

struct Answer {
  int status = 0;  // 0: no answer (connection failed)
  json body;       // discarded if the body is not JSON
};

Answer answer(const httplib::Result& r) {
  if (!r) return {};
  return {r->status, json::parse(r->body, nullptr, false)};
}

Answer post(httplib::Client& http, const json& body) {
  return answer(http.Post("/api/v1/requests", body.dump(), "application/json"));
}

bool resolved(const json& request) {
  const std::string s = request.value("status", "");
  return s == "completed" || s == "rejected";
}

// Every request the server holds, by id (one page: the tests make far fewer than 1000).
std::map<std::int64_t, json> all_requests(RunningFleet& fleet) {
  std::map<std::int64_t, json> out;
  const json page = fleet.get("/api/v1/requests?limit=1000");
  if (page.is_object())
    for (const json& r : page["requests"]) out[r["id"].get<std::int64_t>()] = r;
  return out;
}

// All of `ids` are completed or rejected.
bool all_resolved(RunningFleet& fleet, const std::set<std::int64_t>& ids) {
  const auto requests = all_requests(fleet);
  for (const auto id : ids)
    if (!requests.contains(id) || !resolved(requests.at(id))) return false;
  return true;
}

// Which of `ids` are not resolved yet, and how far they got: the first thing to read when a
// wait times out (the process logs follow it in the failure message).
std::string unresolved_summary(RunningFleet& fleet, const std::set<std::int64_t>& ids) {
  std::string out = "unresolved:";
  const auto requests = all_requests(fleet);
  for (const auto id : ids)
    if (!requests.contains(id) || !resolved(requests.at(id)))
      out += "\n  " + (requests.contains(id) ? requests.at(id).dump() : "request " + std::to_string(id) + " missing");
  return out + "\n";
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

std::size_t count_matches(const std::string& text, const char* pattern) {
  const std::regex re(pattern);
  return static_cast<std::size_t>(std::distance(std::sregex_iterator(text.begin(), text.end(), re), std::sregex_iterator()));
}

// The map's service rooms, corridor by corridor (y = 3, 21, 12 m), 7 each, west to east.
const std::vector<std::string> kPlaces = {
    "Emergency",    "Reception",     "WaitingRoom", "Washroom1",     "Pharmacy",      "Store",     "Kitchen",
    "GeneralWard1", "GeneralWard2",  "OperationTheatre", "DoctorOffice1", "DoctorOffice2", "Washroom2", "GeneralWard3",
    "ICU",          "Sterilisation", "Lab",         "Radiology",     "DoctorOffice3", "StaffRoom", "MedicalRecords"};

// The k-th request of a test: places, types and demands spread over the map and the classes.
json nth_request(int k, double now, double window_s) {
  // T1/T4 are served by three classes, T3 by two, T6/T7 only by CL3, T2/T5 only by CL0.
  static const std::vector<std::string> types = {"T1", "T4", "T3", "T1", "T6", "T4", "T7", "T2", "T1", "T5"};
  // kPlaces is three corridors of 7 rooms; the drop-off is one or two rooms along the pickup's
  // corridor: short trips, so that robots rarely stop to charge (300 s each) and the test stays short.
  const int pickup = k % static_cast<int>(kPlaces.size());
  const int dropoff = pickup / 7 * 7 + (pickup % 7 + 1 + k % 2) % 7;
  return {{"pickup", kPlaces[pickup]},
          {"dropoff", kPlaces[dropoff]},
          {"type", types[k % types.size()]},
          {"demand_kg", 8 + (k * 5) % 17},  // 8..24 kg: a few requests fill a robot's 60-95 kg
          {"deadline", std::floor(now) + window_s},  // whole seconds: stored in ms, read back equal
          {"constraint", "soft"}};
}

// What the trace says happened to one request.
struct History {
  int received = 0;
  std::set<std::string> given_to;  // every robot it was awarded or reassigned to
  int moves = 0;                   // reassigned or dropped: reasons for a second robot
  std::string holder;              // robot of the latest award or reassignment
  std::vector<std::string> delivered_by;
};

std::map<std::int64_t, History> histories(const std::vector<json>& trace) {
  std::map<std::int64_t, History> out;
  for (const json& line : trace) {
    if (!line["request"].is_number()) continue;
    History& h = out[line["request"].get<std::int64_t>()];
    const std::string event = line["event"];
    const std::string robot = line["robot"].is_string() ? line["robot"].get<std::string>() : "";
    if (event == "received") ++h.received;
    if (event == "awarded" || event == "reassigned") {
      h.given_to.insert(robot);
      h.holder = robot;
    }
    if (event == "reassigned" || event == "dropped") ++h.moves;
    if (event == "delivered") h.delivered_by.push_back(robot);
  }
  return out;
}

// (c) A burst of concurrent requests makes many auctioneers run at once and offer requests to
// the same robots in parallel; each robot must re-check its plan on every offer (protocol
// step 6). Checked from the server's trace and records, and from the robots' own reports.
TEST(FleetResilience, ConcurrentAuctionsNeverGiveARequestTwiceNorOverloadARobot) {
  RunningFleet fleet("concurrent_auctions", kPerClass, kRtf);
  ASSERT_TRUE(fleet.up(90s)) << fleet.logs();
  const double now = fleet.get("/healthz").value("time_s", 0.0);

  // 6 devices x 5 soft requests, released together by a latch; soft with a wide window, so only
  // capacity (or energy) can make a request infeasible.
  constexpr int kDevices = 6, kPerDevice = 5;
  std::mutex mutex;
  std::map<std::int64_t, json> accepted;  // id -> body
  std::vector<std::string> refusals;
  std::latch go(kDevices);
  std::vector<std::thread> devices;
  for (int d = 0; d < kDevices; ++d)
    devices.emplace_back([&, d] {
      auto http = fleet.client();
      go.arrive_and_wait();
      for (int i = 0; i < kPerDevice; ++i) {
        const json body = nth_request(d * kPerDevice + i, now, 1500);
        const Answer a = post(http, body);
        const std::lock_guard lock(mutex);
        if (a.status == 201) accepted[a.body["id"].get<std::int64_t>()] = body;
        else refusals.push_back(std::to_string(a.status) + " " + a.body.dump());
      }
    });
  for (auto& t : devices) t.join();
  ASSERT_TRUE(refusals.empty()) << refusals.front();
  ASSERT_EQ(accepted.size(), static_cast<std::size_t>(kDevices * kPerDevice));  // distinct ids
  std::set<std::int64_t> ids;
  for (const auto& [id, body] : accepted) ids.insert(id);

  // While the fleet works, sample what every robot reports it holds (srl) and carries.
  const Fleet& classes = fleet.fleet();
  std::map<std::int64_t, std::set<std::string>> held_by;  // request -> robots that listed it
  std::vector<std::string> overloads;
  std::size_t most_held = 0;
  auto sample_robots = [&] {
    const json robots = fleet.get("/api/v1/robots");
    for (const auto& [name, state] : robots.items()) {
      if (!state.contains("srl")) continue;
      const double capacity = classes.robot_class(RobotId::parse(name)->cls).capacity_kg;
      double listed = 0;
      most_held = std::max(most_held, state["srl"].size());
      for (const auto& entry : state["srl"]) {
        const auto id = entry.get<std::int64_t>();
        held_by[id].insert(name);
        if (accepted.contains(id)) listed += accepted.at(id)["demand_kg"].get<double>();
      }
      // Eq. 7 as the agents apply it by default (whole list): the demands of all it holds fit.
      if (listed > capacity || state["load_kg"].get<double>() > capacity)
        overloads.push_back(name + " reported " + state.dump());
    }
  };
  const bool done = test::eventually(
      [&] {
        sample_robots();
        return all_resolved(fleet, ids);
      },
      120s, 250ms);
  ASSERT_TRUE(done) << unresolved_summary(fleet, ids) << fleet.logs();
  EXPECT_TRUE(overloads.empty()) << overloads.front();

  const auto requests = all_requests(fleet);
  const std::vector<json> trace = fleet.http_trace();
  const auto history = histories(trace);
  std::size_t completed = 0;
  for (const auto id : ids) {
    const json& r = requests.at(id);
    const History& h = history.at(id);
    EXPECT_EQ(h.received, 1) << id;
    // Given to one robot only, unless the fleet moved it (a reassignment or a drop).
    EXPECT_LE(h.given_to.size(), 1u + h.moves) << "request " << id << " awarded to " << h.given_to.size() << " robots";
    if (held_by.contains(id)) {
      EXPECT_LE(held_by.at(id).size(), 1u + h.moves) << "request " << id << " held by " << held_by.at(id).size()
                                                     << " robots at once or in turn";
    }
    if (r["status"] == "completed") {
      ++completed;
      ASSERT_TRUE(r["robot"].is_string()) << r.dump();
      EXPECT_EQ(h.holder, r["robot"].get<std::string>()) << "request " << id << ": last awarded to '" << h.holder << "'";
      EXPECT_EQ(h.delivered_by, std::vector<std::string>{r["robot"].get<std::string>()}) << id;
    } else {
      EXPECT_EQ(r["status"], "rejected") << r.dump();
      EXPECT_TRUE(h.delivered_by.empty()) << id;
    }
  }
  // Every load a robot reported in the trace fits its class.
  for (const json& line : trace) {
    if (!line["robot"].is_string() || !line["load_kg"].is_number()) continue;
    const auto robot = RobotId::parse(line["robot"].get<std::string>());
    ASSERT_TRUE(robot) << line.dump();
    EXPECT_LE(line["load_kg"].get<double>(), classes.robot_class(robot->cls).capacity_kg) << line.dump();
  }
  // Not vacuous: the burst is feasible for most requests, so most are delivered, and robots held
  // several requests at once (so auctions of one robot's requests did overlap).
  EXPECT_GE(completed, ids.size() / 2) << fleet.logs();
  EXPECT_GE(most_held, 2u);
  // How often an offer met a plan that had changed since the bid (not asserted: timing decides).
  const std::string logs = fleet.logs();
  std::cout << completed << " of " << ids.size() << " completed, up to " << most_held
            << " requests held by one robot, " << count_matches(logs, R"(assigned to \S+ in round [1-9])")
            << " assigned after another round\n";
  EXPECT_TRUE(fleet.exited().empty()) << fleet.exited().front();
}

// (b) The paper's whole fleet, 80 agents, serves a generated stream of 40 requests (E-10E, the
// equal mix of deadline configurations) played by hmr_load at the fleet's clock, as handheld
// devices would: every request ends completed or rejected, none is given to two robots, no
// robot carries more than its capacity, and at most one hard request is delivered late. The
// live floor does not yet keep every hard deadline (issue 13: about one in a hundred and twenty
// requests; seen here in a fresh-debian run of 2026-12-21, 2.8 s late): more than one late in forty
// is a regression. Run alone (RUN_SERIAL): 82 processes take the machine.
TEST(FleetResilience, TheWholeFleetServesFortyRequestsWithinEveryRule) {
  // x10: a starved agent's reaction costs half the simulated time. Multicast where it works, as
  // README command 1 runs the fleet.
  RunningFleet fleet("whole_fleet", 20, 10.0, {.discovery = test::Discovery::multicast_where_it_works});
  std::cout << "80 agents discovering each other with " << fleet.discovery_config() << "\n";
  ASSERT_TRUE(fleet.up(600s)) << fleet.logs();
  test::ChildProcess load({(test::bin_dir() / "hmr_load").string(), "--server",
                           "http://127.0.0.1:" + std::to_string(fleet.port()), "--fleet", fleet.fleet_file().string(),
                           "--requests", "40", "--seed", "3", "--deadlines", "E-10E", "--timeout", "600"},
                          fleet.dir() / "hmr_load.log", fleet.env());
  const auto status = load.wait(900s);  // a slow machine's fleet at x10 falls behind its clock
  ASSERT_TRUE(status) << "hmr_load did not finish\n" << load.log();
  EXPECT_EQ(*status, 0) << load.log();

  const auto requests = all_requests(fleet);
  ASSERT_EQ(requests.size(), 40u) << load.log();
  const std::vector<json> trace = fleet.http_trace();
  const auto history = histories(trace);
  std::size_t completed = 0, hard = 0, hard_late = 0;
  for (const auto& [id, r] : requests) {
    const History& h = history.at(id);
    EXPECT_LE(h.given_to.size(), 1u + h.moves) << "request " << id << " awarded to " << h.given_to.size() << " robots";
    if (r["status"] == "completed") {
      ++completed;
      EXPECT_EQ(h.delivered_by, std::vector<std::string>{r["robot"].get<std::string>()}) << id;
      if (r["constraint"] == "hard") {
        ++hard;
        if (r["penalty_s"].get<double>() > 0.0) {
          ++hard_late;
          std::cout << "hard request delivered late: " << r.dump() << "\n";
        }
      }
    } else {
      EXPECT_EQ(r["status"], "rejected") << r.dump();
    }
  }
  for (const json& line : trace) {
    if (!line["robot"].is_string() || !line["load_kg"].is_number()) continue;
    const auto robot = RobotId::parse(line["robot"].get<std::string>());
    ASSERT_TRUE(robot) << line.dump();
    EXPECT_LE(line["load_kg"].get<double>(), fleet.fleet().robot_class(robot->cls).capacity_kg) << line.dump();
  }
  EXPECT_GE(completed, 30u) << load.log();  // not vacuous: the stream is mostly feasible
  EXPECT_GE(hard, 5u);
  EXPECT_LE(hard_late, 1u) << "hard requests delivered late";
  std::cout << completed << " of 40 completed, " << hard << " of them hard, " << hard_late << " of those late\n"
            << load.log();
  EXPECT_TRUE(fleet.exited().empty()) << fleet.exited().front();
}

// (d) A crash of the request server (SIGKILL, nothing flushed or closed) while the fleet works
// must lose no accepted request: each 201 came after the commit (docs/http_api.md,
// "Durability"), and what the robots did meanwhile reaches the restarted server from their
// transient-local awards and task events.
TEST(FleetResilience, RequestServerRestartKeepsEveryAcceptedRequest) {
  RunningFleet fleet("server_restart", kPerClass, kRtf);
  ASSERT_TRUE(fleet.up(90s)) << fleet.logs();
  const double now = fleet.get("/healthz").value("time_s", 0.0);
  auto http = fleet.client();
  std::map<std::int64_t, json> accepted;  // id -> what the device sent
  for (int k = 0; k < 10; ++k) {
    const json body = nth_request(3 * k, now, 1500);
    const Answer a = post(http, body);
    ASSERT_EQ(a.status, 201) << a.body.dump();
    accepted[a.body["id"].get<std::int64_t>()] = body;
  }
  std::set<std::int64_t> ids;
  for (const auto& [id, body] : accepted) ids.insert(id);
  // The crash must catch work in flight (a delivery takes seconds at this rtf), or it tests nothing.
  std::size_t unresolved = 0;
  for (const auto& [id, r] : all_requests(fleet)) unresolved += !resolved(r);
  ASSERT_GT(unresolved, 0u);
  const double last_arrival = fleet.get("/api/v1/requests/" + std::to_string(*ids.rbegin()))["arrival_time"];

  fleet.kill_server();
  // Robot agents log each task event they send ("event 1 request N": a delivery); counted after
  // the kill, so a new one is one the dead server cannot have heard.
  const auto deliveries = [&] { return count_of(fleet.logs(), " event 1 request "); };
  const std::size_t delivered_before = deliveries();
  // Down until a robot has delivered something the dead server never heard of: the restarted
  // one must learn it from the robots' transient-local task events and awards.
  ASSERT_TRUE(test::eventually([&] { return deliveries() > delivered_before; }, 60s, 100ms)) << fleet.logs();
  fleet.start_server();  // same --db, --trace and port; nothing is POSTed in between
  ASSERT_TRUE(fleet.server_ready(30s)) << fleet.logs();

  // Every 201 is still there, as it was sent.
  for (const auto& [id, body] : accepted) {
    const json r = fleet.get("/api/v1/requests/" + std::to_string(id));
    ASSERT_TRUE(r.is_object()) << "request " << id << " lost in the crash";
    for (const char* key : {"pickup", "dropoff", "type", "demand_kg", "deadline", "constraint"})
      EXPECT_EQ(r[key], body[key]) << "request " << id << " " << key;
  }
  // Ids and arrival times continue after the crash.
  const Answer next = post(http, nth_request(31, now, 1500));
  ASSERT_EQ(next.status, 201) << next.body.dump();
  const auto next_id = next.body["id"].get<std::int64_t>();
  EXPECT_EQ(next_id, *ids.rbegin() + 1);
  EXPECT_GE(next.body["arrival_time"].get<double>(), last_arrival);
  ids.insert(next_id);

  ASSERT_TRUE(test::eventually([&] { return all_resolved(fleet, ids); }, 120s, 250ms))
      << unresolved_summary(fleet, ids) << fleet.logs();
  // The trace agrees with the records, and the file holds every line the database does, once.
  const std::vector<json> trace = fleet.http_trace();
  const auto history = histories(trace);
  const auto requests = all_requests(fleet);
  EXPECT_EQ(requests.size(), ids.size());
  for (const auto id : ids) {
    const json& r = requests.at(id);
    EXPECT_EQ(history.at(id).received, 1) << id;
    if (r["status"] == "completed") {
      const History& h = history.at(id);
      EXPECT_EQ(h.delivered_by, std::vector<std::string>{r["robot"].get<std::string>()}) << id;
      EXPECT_LE(h.given_to.size(), 1u + h.moves) << id;
      if (!h.holder.empty()) {
        EXPECT_EQ(h.holder, r["robot"].get<std::string>()) << id;
      }
      // Its pickup and delivery survive, whichever server heard them. Not awarded_time: a
      // request delivered while the server was down loses its award when the restarted server
      // hears the replayed delivery first (lifecycle::award ignores awards of completed requests).
      for (const char* key : {"picked_up_time", "delivered_time", "penalty_s"})
        EXPECT_TRUE(r[key].is_number()) << key << " of " << r.dump();
    }
  }
  std::vector<std::int64_t> db_seqs, file_seqs;
  for (const json& line : trace) db_seqs.push_back(line["seq"]);
  for (const json& line : fleet.trace(/*skip_cut_lines=*/true)) file_seqs.push_back(line["seq"]);
  std::sort(file_seqs.begin(), file_seqs.end());
  EXPECT_EQ(file_seqs, db_seqs);
  EXPECT_TRUE(fleet.exited().empty()) << fleet.exited().front();
}

// (e) Bad input is refused with the documented status and error body, and costs the live fleet
// nothing: the request accepted before it is still served, and nothing refused is stored.
TEST(FleetResilience, BadInputAgainstALiveFleetIsRefusedAndLosesNothing) {
  RunningFleet fleet("bad_input", kPerClass, kRtf);
  ASSERT_TRUE(fleet.up(90s)) << fleet.logs();
  const double now = fleet.get("/healthz").value("time_s", 0.0);
  auto http = fleet.client();
  const json valid = {{"pickup", "Pharmacy"}, {"dropoff", "ICU"}, {"type", "T1"},
                      {"demand_kg", 5},       {"deadline", now + 1500}, {"constraint", "soft"}};
  const Answer first = post(http, valid);
  ASSERT_EQ(first.status, 201) << first.body.dump();
  const auto first_id = first.body["id"].get<std::int64_t>();

  // A 400 names exactly the failing fields, each with a reason (docs/http_api.md, "Refusals").
  auto expect_400 = [&](const std::string& body, const std::string& error,
                        const std::map<std::string, std::string>& reasons) {
    const Answer a = answer(http.Post("/api/v1/requests", body, "application/json"));
    ASSERT_EQ(a.status, 400) << body;
    ASSERT_TRUE(a.body.is_object()) << "not JSON: " << body;
    EXPECT_EQ(a.body["error"], error) << a.body.dump();
    std::map<std::string, std::string> got;
    for (const json& f : a.body["fields"]) got[f["field"].get<std::string>()] = f["reason"].get<std::string>();
    ASSERT_EQ(got.size(), reasons.size()) << a.body.dump();
    for (const auto& [field, reason] : reasons) {
      ASSERT_TRUE(got.contains(field)) << field << " not named in " << a.body.dump();
      EXPECT_NE(got[field].find(reason), std::string::npos) << field << ": " << got[field];
    }
  };
  auto with = [&](const char* key, const json& value) {
    json b = valid;
    b[key] = value;
    return b.dump();
  };
  expect_400(R"({"pickup": "Pharmacy", "dropoff": )", "invalid JSON", {{"(body)", "is not valid JSON"}});
  expect_400(R"({"pickup": "Pharmacy", "dropoff": "ICU"})", "invalid request",
             {{"type", "is required"}, {"demand_kg", "is required"}, {"deadline", "is required"},
              {"constraint", "is required"}});
  expect_400(with("pickup", "Nowhere"), "invalid request", {{"pickup", "'Nowhere' is not a location of the map"}});
  expect_400(with("type", "T9"), "invalid request", {{"type", "must be one of T1, T2"}});
  {
    json b = valid;
    b["earliest_time"] = now + 200;
    b["deadline"] = now + 100;
    expect_400(b.dump(), "invalid request", {{"deadline", "must be later than earliest_time"}});
  }
  expect_400(with("demand_kg", "five"), "invalid request", {{"demand_kg", "must be a number"}});

  // Over the 64 KiB body limit: 413 with the limit, whatever the body says.
  {
    const Answer a = answer(http.Post("/api/v1/requests", with("pickup", std::string(70000, 'x')), "application/json"));
    ASSERT_EQ(a.status, 413);
    EXPECT_EQ(a.body["error"], "request body too large") << a.body.dump();
    EXPECT_EQ(a.body["limit_bytes"], 65536) << a.body.dump();
  }
  {
    const Answer a = answer(http.Post("/api/v1/requests", valid.dump(), "text/plain"));
    EXPECT_EQ(a.status, 415);
    EXPECT_EQ(a.body["error"], "unsupported media type") << a.body.dump();
  }
  {
    const Answer a = answer(http.Get("/api/v1/nothing"));
    EXPECT_EQ(a.status, 404);
    EXPECT_TRUE(a.body.is_object() && a.body.contains("error")) << a.body.dump();
  }
  {
    const Answer a = answer(http.Delete("/api/v1/requests/999999"));
    EXPECT_EQ(a.status, 404);
    EXPECT_EQ(a.body["error"], "no request 999999") << a.body.dump();
    EXPECT_EQ(a.body["id"], 999999) << a.body.dump();
  }

  // Refusals used up no id, and the fleet still takes requests.
  const Answer second = answer(http.Post("/api/v1/requests", with("dropoff", "Lab"), "application/json"));
  ASSERT_EQ(second.status, 201) << second.body.dump();
  const auto second_id = second.body["id"].get<std::int64_t>();
  EXPECT_EQ(second_id, first_id + 1);

  const std::set<std::int64_t> ids = {first_id, second_id};
  ASSERT_TRUE(test::eventually([&] { return all_resolved(fleet, ids); }, 120s, 250ms))
      << unresolved_summary(fleet, ids) << fleet.logs();
  const auto requests = all_requests(fleet);
  EXPECT_EQ(requests.size(), 2u);
  for (const auto id : ids) EXPECT_EQ(requests.at(id)["status"], "completed") << requests.at(id).dump();
  EXPECT_EQ(fleet.get("/api/v1/requests")["total"], 2);
  // Nothing refused reached the trace either.
  for (const json& line : fleet.http_trace())
    if (line["request"].is_number()) {
      EXPECT_TRUE(ids.contains(line["request"].get<std::int64_t>())) << line.dump();
    }
  EXPECT_TRUE(fleet.exited().empty()) << fleet.exited().front();
}

}  // namespace
}  // namespace hmr
