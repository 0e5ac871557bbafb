// The whole fleet as users run it: sim_world, request_server and one robot_agent process per
// robot, over real Cyclone DDS and real HTTP, on the domain and port of this test's slot.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <chrono>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "hmr/dds/entities.hpp"
#include "hmr/dds/topics.hpp"
#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "fleet_harness.hpp"  // last: it includes httplib

namespace hmr {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

using test::RunningFleet;

TEST(FleetIntegration, ASmallFleetServesScriptedRequestsEndToEnd) {
  RunningFleet fleet("small_fleet", 2, 20.0);
  ASSERT_TRUE(fleet.up(90s)) << fleet.logs();
  auto http = fleet.client();
  const double now = fleet.get("/healthz").value("time_s", 0.0);
  // Loose deadlines: every one of these can be done; the last cannot (a hard deadline that has
  // already all but passed).
  const std::vector<json> script = {
      {{"pickup", "Pharmacy"}, {"dropoff", "GeneralWard2"}, {"type", "T1"}, {"demand_kg", 5}},
      {{"pickup", "Lab"}, {"dropoff", "Emergency"}, {"type", "T2"}, {"demand_kg", 3}},  // CL0 only
      {{"pickup", "Store"}, {"dropoff", "ICU"}, {"type", "T6"}, {"demand_kg", 40}},
      {{"pickup", "Reception"}, {"dropoff", "Radiology"}, {"type", "T4"}, {"demand_kg", 20}},
      {{"pickup", "Kitchen"}, {"dropoff", "GeneralWard3"}, {"type", "T7"}, {"demand_kg", 10}},
      {{"pickup", "WaitingRoom"}, {"dropoff", "OperationTheatre"}, {"type", "T3"}, {"demand_kg", 2}},
  };
  std::vector<std::int64_t> ids;
  for (json body : script) {
    body["deadline"] = now + 3000;
    body["constraint"] = ids.size() % 2 ? "hard" : "soft";
    const auto r = http.Post("/api/v1/requests", body.dump(), "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 201) << r->body;
    ids.push_back(json::parse(r->body)["id"]);
  }
  // Due a second sooner than the fastest class could drive pickup to drop-off from the moment it
  // arrives: nobody can make it, and the server, whose clock ran on meanwhile, still takes it
  // (a deadline 2 s ahead of a time read before six POSTs had passed by then at x20).
  const Map map = Map::load(std::string(HMR_DATA_DIR) + "/maps/hospital.map");
  const double fastest_s = map.distances().meters(map.find("Emergency"), map.find("GeneralWard3")) / 1.5;
  ASSERT_GT(fastest_s, 10.0);
  json impossible = {{"pickup", "Emergency"}, {"dropoff", "GeneralWard3"}, {"type", "T1"}, {"demand_kg", 1},
                     {"deadline", fleet.get("/healthz").value("time_s", 0.0) + fastest_s - 1.0}, {"constraint", "hard"}};
  const auto r = http.Post("/api/v1/requests", impossible.dump(), "application/json");
  ASSERT_TRUE(r && r->status == 201);
  const std::int64_t rejected_id = json::parse(r->body)["id"];

  auto status = [&](std::int64_t id) { return fleet.get("/api/v1/requests/" + std::to_string(id)).value("status", ""); };
  const bool resolved = test::eventually(
      [&] {
        for (auto id : ids)
          if (status(id) != "completed") return false;
        return status(rejected_id) == "rejected";
      },
      180s, 500ms);
  ASSERT_TRUE(resolved) << fleet.logs();

  const Fleet classes = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const json req = fleet.get("/api/v1/requests/" + std::to_string(ids[i]));
    const auto robot = RobotId::parse(req["robot"].get<std::string>());
    ASSERT_TRUE(robot);
    EXPECT_TRUE(classes.robot_class(robot->cls).serves(*classes.find_type(script[i]["type"].get<std::string>())))
        << "request " << ids[i] << " went to " << robot->str();
    EXPECT_LE(req["picked_up_time"].get<double>(), req["delivered_time"].get<double>());
    if (req["constraint"] == "hard") {
      EXPECT_EQ(req["penalty_s"].get<double>(), 0.0);
    }
  }
  EXPECT_EQ(fleet.get("/api/v1/requests/" + std::to_string(rejected_id))["reason"], "hard deadline missed");

  // The trace: every request received, awarded once (or rejected), picked up, delivered, in order.
  std::map<std::int64_t, std::vector<std::string>> events;
  for (const json& line : fleet.trace())
    if (line["request"].is_number()) events[line["request"]].push_back(line["event"]);
  for (auto id : ids)
    EXPECT_EQ(events[id], (std::vector<std::string>{"received", "awarded", "picked_up", "delivered"})) << id;
  EXPECT_EQ(events[rejected_id], (std::vector<std::string>{"received", "rejected"}));

  // Resolved requests leave nothing behind on DDS: the server disposed and unregistered each, and
  // the agents unregistered their awards of it. A process joining the domain now gets, from the
  // transient-local histories, the request and the award of one still open (not to be picked
  // up for a long while), and neither of the resolved ones.
  json open = script[0];
  open["earliest_time"] = fleet.get("/healthz").value("time_s", 0.0) + 2000;
  open["deadline"] = open["earliest_time"].get<double>() + 3000;
  open["constraint"] = "soft";
  const auto posted = http.Post("/api/v1/requests", open.dump(), "application/json");
  ASSERT_TRUE(posted);
  ASSERT_EQ(posted->status, 201) << posted->body;
  const std::int64_t open_id = json::parse(posted->body)["id"];
  ASSERT_TRUE(test::eventually([&] { return status(open_id) == "in_progress"; }, 60s, 200ms)) << fleet.logs();
  ::setenv("CYCLONEDDS_URI", fleet.env().front().substr(std::string("CYCLONEDDS_URI=").size()).c_str(), 1);
  dds::Participant late(static_cast<std::uint32_t>(test::test_slot().domain()));
  auto awards = dds::make_reader<msg::Award>(late);
  auto requests = dds::make_reader<msg::ServiceRequest>(late);
  std::set<std::int64_t> awarded, requested;
  const auto gather = [&] {
    for (const msg::Award& a : awards.take()) awarded.insert(a.request_id);
    for (const msg::ServiceRequest& q : requests.take()) requested.insert(q.id);
    return awarded.contains(open_id) && requested.contains(open_id);
  };
  ASSERT_TRUE(test::eventually(gather, 30s, 100ms)) << fleet.logs();
  ids.push_back(rejected_id);
  for (auto id : ids) {
    EXPECT_FALSE(awarded.contains(id)) << "an award of resolved request " << id << " is still there";
    EXPECT_FALSE(requested.contains(id)) << "resolved request " << id << " is still there";
  }
}

// CPU time (user + system, all threads) a process has used so far, from /proc.
std::chrono::milliseconds cpu_time(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream fields(stat.substr(stat.rfind(')') + 2));  // after "pid (comm) "
  std::string field;
  long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && fields >> field; ++i) {  // fields 14 and 15 of proc(5)
    if (i == 14) utime = std::stoll(field);
    if (i == 15) stime = std::stoll(field);
  }
  return std::chrono::milliseconds((utime + stime) * 1000 / sysconf(_SC_CLK_TCK));
}

// Agents started before the world (a robot booted before the simulator, or the systemd units in
// any order) wait for its clock without spinning, even with data for them arriving meanwhile (a
// request posted before the world is up), and serve that request once the world is there.
TEST(FleetIntegration, AgentsStartedBeforeTheWorldWaitIdleForItsClockThenServe) {
  RunningFleet fleet("world_later", 1, 20.0, {.world_later = true});
  ASSERT_TRUE(fleet.server_ready(30s)) << fleet.logs();
  auto http = fleet.client();
  const double now = fleet.get("/healthz").value("time_s", 0.0);
  const json body = {{"pickup", "Pharmacy"}, {"dropoff", "GeneralWard2"}, {"type", "T1"},     {"demand_kg", 5},
                     {"deadline", now + 3000}, {"constraint", "soft"}};
  const auto r = http.Post("/api/v1/requests", body.dump(), "application/json");
  ASSERT_TRUE(r && r->status == 201) << (r ? r->body : "no answer");
  const std::int64_t id = json::parse(r->body)["id"];

  // Over 3 s of waiting, with the request on hmr/requests for every agent to read: an agent that
  // spun on its waitset would use most of a core; a waiting one uses Cyclone's timers only.
  const auto pids = fleet.agent_pids();
  std::vector<std::chrono::milliseconds> before;
  for (const pid_t pid : pids) before.push_back(cpu_time(pid));
  const auto window = 3000ms;
  std::this_thread::sleep_for(window);  // a measurement window, not a synchronisation
  for (std::size_t i = 0; i < pids.size(); ++i) {
    const auto used = cpu_time(pids[i]) - before[i];
    EXPECT_LT(used, window / 4) << fleet.fleet().robots()[i].str() << " used " << used.count() << " ms of CPU waiting";
  }
  EXPECT_EQ(fleet.get("/api/v1/requests/" + std::to_string(id)).value("status", ""), "pending");

  fleet.start_world();
  ASSERT_TRUE(fleet.up(90s)) << fleet.logs();
  EXPECT_TRUE(test::eventually(
      [&] { return fleet.get("/api/v1/requests/" + std::to_string(id)).value("status", "") == "completed"; }, 180s,
      500ms))
      << fleet.logs();
  EXPECT_TRUE(fleet.exited().empty()) << fleet.exited().front();
}

}  // namespace
}  // namespace hmr
