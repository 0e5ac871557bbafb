// Faults of the live fleet, each across the real processes (robot_agent, request_server,
// sim_world over Cyclone DDS and HTTP), with this test watching the fleet's topics.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <vector>

#include <chrono>
#include <cmath>
#include <fstream>
#include <thread>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <optional>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "hmr/auction.hpp"
#include "hmr/dds/entities.hpp"
#include "hmr/dds/topics.hpp"
#include "fleet_harness.hpp"

namespace hmr {
namespace {

using namespace std::chrono_literals;
using json = nlohmann::json;

// A soft T1 request any of CL0-CL2 can serve (Pharmacy to GeneralWard2, 900 s): its id, or 0.
std::int64_t post_soft_request(test::RunningFleet& fleet) {
  const double now = fleet.get("/healthz").value("time_s", 0.0);
  const json body = {{"pickup", "Pharmacy"}, {"dropoff", "GeneralWard2"}, {"type", "T1"},       {"demand_kg", 5},
                     {"deadline", now + 900},  {"constraint", "soft"}};
  auto http = fleet.client();
  const auto r = http.Post("/api/v1/requests", body.dump(), "application/json");
  EXPECT_TRUE(r && r->status == 201) << (r ? r->body : "no answer");
  return r && r->status == 201 ? json::parse(r->body)["id"].get<std::int64_t>() : 0;
}

// The auctioneer of a request dies in the middle of its auction: frozen (SIGSTOP) before the
// request exists, so it cannot award however fast the bids come, then killed (SIGKILL) once the
// first bid for the request has been sent to it (round 0 needs no call: robots bid to the
// auctioneer algorithm 2 names as soon as they see the request). The rest of the fleet takes the
// request over (the next auctioneer of the succession, once the dead one's lease lapses) and it
// is served once, by one robot, never awarded to the dead one.
TEST(FleetFaults, AnAuctioneerKilledMidAuctionLeavesTheRequestServedOnce) {
  test::RunningFleet fleet("auctioneer_killed", 1, 10.0);
  // This process joins the fleet's DDS domain the way its processes do.
  ::setenv("CYCLONEDDS_URI", fleet.env().front().substr(std::string("CYCLONEDDS_URI=").size()).c_str(), 1);
  ASSERT_TRUE(fleet.up(90s)) << fleet.logs();
  const std::vector<RobotId> robots = fleet.fleet().robots();
  const std::vector<pid_t> pids = fleet.agent_pids();
  constexpr RequestId kFirst = 1;  // a fresh queue's first id
  const std::string killed = auctioneer(kFirst, fleet.fleet()).str();
  pid_t auctioneer_pid = -1;
  for (std::size_t i = 0; i < robots.size(); ++i)
    if (robots[i].str() == killed) auctioneer_pid = pids[i];
  ASSERT_GT(auctioneer_pid, 0);

  std::mutex mutex;
  std::optional<msg::Bid> first_bid;
  dds::Participant participant(test::test_slot().domain());
  // Bids go out in their auctioneer's group partition (docs/protocol.md): this reader hears all.
  const auto bids = dds::make_reader<msg::Bid>(participant, "auctioneers/*", [&](std::vector<msg::Bid> taken) {
    const std::lock_guard lock(mutex);
    for (const msg::Bid& b : taken)
      if (!first_bid && b.request_id == kFirst) first_bid = b;
  });
  // The test's reader must be matched before the request exists, or it could miss its bids.
  // Every agent writes bids in each partition a robot of the fleet is reached in.
  std::set<std::string> partitions;
  for (const RobotId& r : robots) partitions.insert(dds::auctioneer_partition(r.cls, dds::auctioneer_group(r.index)));
  const std::size_t bid_writers = robots.size() * partitions.size();
  ASSERT_TRUE(test::eventually([&] { return bids.matched_writers() >= bid_writers; }, 30s, 50ms))
      << bids.matched_writers() << " of " << bid_writers << " bid writers matched";

  ASSERT_EQ(::kill(auctioneer_pid, SIGSTOP), 0);
  const std::int64_t id = post_soft_request(fleet);
  ASSERT_GT(id, 0);
  ASSERT_EQ(id, kFirst);
  const bool bid_sent = test::eventually(
      [&] {
        const std::lock_guard lock(mutex);
        return first_bid.has_value();
      },
      30s, 50ms);
  ::kill(auctioneer_pid, SIGKILL);
  ASSERT_TRUE(bid_sent) << "no bid for the request within 30 s\n" << fleet.logs();
  {
    const std::lock_guard lock(mutex);
    EXPECT_EQ(first_bid->auctioneer, killed) << "the bid went to another auctioneer than algorithm 2's";
  }
  const auto status = [&] { return fleet.get("/api/v1/requests/" + std::to_string(id)).value("status", ""); };
  ASSERT_TRUE(test::eventually([&] { return status() == "completed"; }, 180s, 500ms)) << status() << "\n" << fleet.logs();

  std::vector<std::string> delivered_by, awarded_to;
  for (const json& e : fleet.http_trace()) {
    if (!e["request"].is_number() || e["request"].get<std::int64_t>() != id) continue;  // null: no request's
    if (e.value("event", "") == "delivered") delivered_by.push_back(e["robot"]);
    if (e.value("event", "") == "awarded") awarded_to.push_back(e["robot"]);
  }
  ASSERT_EQ(delivered_by.size(), 1u) << fleet.logs();
  ASSERT_FALSE(awarded_to.empty());
  for (const std::string& robot : awarded_to) EXPECT_NE(robot, killed) << "awarded to the dead auctioneer";
  EXPECT_NE(delivered_by.front(), killed);
  EXPECT_EQ(awarded_to.back(), delivered_by.front()) << "the robot that delivered it held the last award";
  const json final_request = fleet.get("/api/v1/requests/" + std::to_string(id));
  EXPECT_EQ(final_request["robot"], delivered_by.front());
}

// sim_world killed (SIGKILL) while a robot drives a request, and started again: while it is away
// the fleet's time stands (every process extrapolates the world's clock by at most 500 ms) and
// the agents hold, dropping nothing; the new world resumes from its state file, at the time and
// with the bodies where the old one left them (not on their start docks at time 0), receives the
// agents' last motion commands (transient-local), and the request is delivered once, by the
// robot that held it.
TEST(FleetFaults, SimWorldKilledAndRestartedResumesWhereItStoppedAndTheFleetCarriesOn) {
  test::RunningFleet fleet("world_restart", 1, 10.0);
  ASSERT_TRUE(fleet.up(90s)) << fleet.logs();
  const auto robots = [&] { return fleet.get("/api/v1/robots"); };
  const json at_start = robots();
  const std::int64_t id = post_soft_request(fleet);
  ASSERT_GT(id, 0);
  const auto request = [&] { return fleet.get("/api/v1/requests/" + std::to_string(id)); };
  const auto robot_of = [](const json& r) { return r.contains("robot") && r["robot"].is_string() ? r["robot"].get<std::string>() : ""; };
  std::string holder;
  const auto driven_m = [&](const std::string& robot) {
    const json now = robots();
    if (!now.contains(robot) || !at_start.contains(robot)) return 0.0;
    return std::hypot(now[robot]["x"].get<double>() - at_start[robot]["x"].get<double>(),
                      now[robot]["y"].get<double>() - at_start[robot]["y"].get<double>());
  };
  // Well on its way: 10 m from where it started.
  ASSERT_TRUE(test::eventually(
      [&] {
        holder = robot_of(request());
        return !holder.empty() && driven_m(holder) > 10.0;
      },
      120s, 200ms))
      << request().dump() << "\n" << fleet.logs();

  fleet.kill_world();
  const json left = json::parse(std::ifstream(fleet.world_state_file()));
  json left_body;
  for (const json& b : left["bodies"])
    if (b["robot"] == holder) left_body = b;
  ASSERT_TRUE(left_body.is_object()) << left.dump();

  // The fleet's time stands: two readings a second apart agree.
  const auto fleet_time = [&] { return fleet.get("/healthz").value("time_s", -1.0); };
  double stood_at = -1;
  ASSERT_TRUE(test::eventually(
      [&] {
        const double before = fleet_time();
        std::this_thread::sleep_for(1s);  // the interval measured, not a wait for an event
        stood_at = fleet_time();
        return before == stood_at;
      },
      10s, 0ms))
      << "the fleet's time went on without its world";
  // Held, not given up: after 5 s of wall time without a world the request is where it was.
  std::this_thread::sleep_for(5s);  // the outage itself
  EXPECT_EQ(request().value("status", ""), "in_progress");
  EXPECT_EQ(robot_of(request()), holder);
  EXPECT_EQ(fleet_time(), stood_at);
  EXPECT_TRUE(fleet.exited().size() == 1 && fleet.exited().front() == "sim_world") << ::testing::PrintToString(fleet.exited());

  fleet.start_world();
  // Resumed: the clock and the bodies carry on from the old one's last state (read within a
  // fraction of a simulated second of the restart, before the holder can have driven far).
  ASSERT_TRUE(test::eventually([&] { return fleet_time() > stood_at; }, 30s, 100ms)) << fleet.logs();
  const json resumed = json::parse(std::ifstream(fleet.world_state_file()));
  EXPECT_GE(resumed["time_ms"].get<double>(), left["time_ms"].get<double>());
  EXPECT_LT(resumed["time_ms"].get<double>(), left["time_ms"].get<double>() + 60000) << "the clock jumped";
  for (const json& b : resumed["bodies"]) {
    if (b["robot"] != holder) continue;
    EXPECT_LT(std::hypot(b["x"].get<double>() - left_body["x"].get<double>(),
                           b["y"].get<double>() - left_body["y"].get<double>()),
                5.0)
        << "the body did not resume where it stood: " << b.dump() << " after " << left_body.dump();
  }

  ASSERT_TRUE(test::eventually([&] { return request().value("status", "") == "completed"; }, 180s, 500ms))
      << request().dump() << "\n" << fleet.logs();
  std::vector<std::string> delivered_by;
  for (const json& e : fleet.http_trace()) {
    if (!e["request"].is_number() || e["request"].get<std::int64_t>() != id) continue;
    const std::string event = e.value("event", "");
    if (event == "delivered") delivered_by.push_back(e["robot"]);
    EXPECT_NE(event, "dropped") << e.dump();
    EXPECT_NE(event, "robot_failed") << e.dump();
  }
  EXPECT_EQ(delivered_by, std::vector<std::string>{holder});
  EXPECT_TRUE(fleet.exited().empty()) << ::testing::PrintToString(fleet.exited());
}

// tests/faults/split_network.sh's namespaces for one test, removed when it ends.
class SplitNetwork {
 public:
  // Empty `why_not()` once made; else why it could not be (not root, no iproute2, no netns).
  SplitNetwork(std::string prefix, const std::vector<std::string>& nodes) : prefix_(std::move(prefix)) {
    if (::geteuid() != 0 || test::system_program("ip").empty() || test::system_program("nsenter").empty()) {
      why_not_ = "needs root, iproute2 (ip netns, bridge) and nsenter";
      return;
    }
    run("down");  // a run killed before it could clean up
    std::string names;
    for (const auto& n : nodes) names += " " + n;
    if (!run("up", names)) why_not_ = "split_network.sh up failed: " + output_;
  }
  ~SplitNetwork() { run("down"); }
  const std::string& why_not() const { return why_not_; }
  const std::string& prefix() const { return prefix_; }
  bool split(const std::set<std::string>& side) {
    std::string names;
    for (const auto& n : side) names += " " + n;
    return run("split", names);
  }
  bool heal() { return run("heal"); }
  const std::string& output() const { return output_; }

 private:
  bool run(const std::string& command, const std::string& args = "") {
    const std::string line = std::string(HMR_SPLIT_NETWORK) + " " + command + " " + prefix_ + args + " 2>&1";
    output_.clear();
    FILE* pipe = ::popen(line.c_str(), "r");
    if (!pipe) return false;
    char buffer[256];
    while (std::fgets(buffer, sizeof buffer, pipe)) output_ += buffer;
    return ::pclose(pipe) == 0;
  }
  std::string prefix_, why_not_, output_;
};

// The fleet split in two by the network (namespaces on bridges, tests/faults/split_network.sh),
// the request server with the larger side, the world reaching both (it stands for physics), and
// healed. The larger side keeps serving: new requests, and the one the smaller side held and had
// not picked up (taken over once the cut-off robots' leases lapse). The smaller side delivers
// what it had on board and starts no pickup. Healed, no request was picked up twice and each
// has one record, which says what happened: the requests delivered on the cut-off side too.
// The request the cut-off side holds cannot be picked up before its earliest time, well after the
// split is noticed: a pickup in the lease's seconds before then is what this rule cannot cover
// (docs/protocol.md, "Network partition").
TEST(FleetFaults, AFleetSplitInTwoKeepsServingGivesNoRequestTwiceAndHasOneRecordPerRequestWhenHealed) {
  constexpr double kRtf = 2.0;
  std::vector<std::string> nodes{"world", "server"};
  for (int c = 0; c < 4; ++c)
    for (int i = 0; i < 2; ++i) nodes.push_back(RobotId{c, i}.str());
  SplitNetwork network("hmrsplit" + std::to_string(test::test_slot().domain()), nodes);
  if (!network.why_not().empty()) GTEST_SKIP() << network.why_not();
  test::FleetOptions options;
  options.discovery = test::Discovery::multicast;
  options.netns_prefix = network.prefix();
  test::RunningFleet fleet("split_network", 2, kRtf, options);
  ASSERT_EQ(fleet.fleet().robot_count(), nodes.size() - 2);
  ASSERT_TRUE(fleet.up(120s)) << fleet.logs();

  const auto post = [&](double earliest_in_s) {
    const double now = fleet.get("/healthz").value("time_s", 0.0);
    const json body = {{"pickup", "Pharmacy"},       {"dropoff", "GeneralWard2"},       {"type", "T1"},
                       {"demand_kg", 5},             {"earliest_time", now + earliest_in_s}, {"deadline", now + 3600},
                       {"constraint", "soft"}};
    std::int64_t id = 0;
    fleet.in_server_network([&] {
      auto http = fleet.client();
      const auto r = http.Post("/api/v1/requests", body.dump(), "application/json");
      if (r && r->status == 201) id = json::parse(r->body)["id"].get<std::int64_t>();
      else ADD_FAILURE() << (r ? r->body : "no answer");
    });
    return id;
  };
  const auto request = [&](std::int64_t id) { return fleet.get("/api/v1/requests/" + std::to_string(id)); };
  const auto robot_of = [](const json& r) { return r.contains("robot") && r["robot"].is_string() ? r["robot"].get<std::string>() : ""; };
  const auto picked_up = [](const json& r) { return r.contains("picked_up_time") && r["picked_up_time"].is_number(); };
  const auto status = [](const json& r) { return r.value("status", ""); };

  // Two to be picked up at once; once on board, one that cannot be picked up for two simulated
  // minutes.
  std::vector<std::int64_t> now_ids{post(0), post(0)};
  ASSERT_TRUE(now_ids[0] > 0 && now_ids[1] > 0);
  ASSERT_TRUE(test::eventually([&] { return picked_up(request(now_ids[0])) && picked_up(request(now_ids[1])); }, 90s,
                               200ms))
      << request(now_ids[0]).dump() << "\n" << request(now_ids[1]).dump() << "\n" << fleet.logs();
  const std::int64_t later = post(120);
  ASSERT_GT(later, 0);
  std::string later_holder;
  ASSERT_TRUE(test::eventually(
      [&] {
        later_holder = robot_of(request(later));
        return !later_holder.empty();
      },
      30s, 100ms))
      << request(later).dump() << "\n" << fleet.logs();
  // The smaller side: the later request's holder, a robot with a request on board if one still
  // has it, and others up to three robots of eight; the server stays with the other five.
  std::set<std::string> cut_off{later_holder};
  std::optional<std::int64_t> carried_across;
  for (const std::int64_t id : now_ids) {
    const json r = request(id);
    if (status(r) != "in_progress" || carried_across) continue;
    if (cut_off.size() < 3 || cut_off.contains(robot_of(r))) {
      cut_off.insert(robot_of(r));
      carried_across = id;
    }
  }
  for (const auto& n : nodes)
    if (cut_off.size() < 3 && n != "world" && n != "server" && n.rfind("R3_", 0) != 0) cut_off.insert(n);
  ASSERT_TRUE(network.split(cut_off)) << network.output();
  std::cout << "cut off: " << ::testing::PrintToString(cut_off) << ", request " << later << " held there"
            << (carried_across ? ", request " + std::to_string(*carried_across) + " on board there" : "") << "\n";

  // The server's side sees the cut-off robots gone, takes the held request over and keeps serving.
  ASSERT_TRUE(test::eventually([&] { return fleet.get("/healthz").value("robots_alive", 0) == 5; }, 60s, 200ms))
      << fleet.get("/healthz").dump() << "\n" << fleet.logs();
  std::vector<std::int64_t> during{post(0), post(0)};
  const auto served_here = [&](std::int64_t id) {
    const json r = request(id);
    return status(r) == "completed" && !cut_off.contains(robot_of(r));
  };
  ASSERT_TRUE(test::eventually(
      [&] { return served_here(during[0]) && served_here(during[1]) && served_here(later); }, 150s, 500ms))
      << request(later).dump() << "\n" << request(during[0]).dump() << "\n" << request(during[1]).dump() << "\n"
      << fleet.logs();

  ASSERT_TRUE(network.heal()) << network.output();
  ASSERT_TRUE(fleet.up(60s)) << fleet.get("/healthz").dump() << "\n" << fleet.logs();
  std::vector<std::int64_t> all{now_ids[0], now_ids[1], later, during[0], during[1]};
  ASSERT_TRUE(test::eventually(
      [&] {
        return std::all_of(all.begin(), all.end(), [&](std::int64_t id) { return status(request(id)) == "completed"; });
      },
      60s, 500ms))
      << [&] {
           std::string all_requests;
           for (const auto id : all) all_requests += request(id).dump() + "\n";
           return all_requests;
         }() << fleet.logs();

  // One record per request, each picked up and delivered once, by the robot its record names.
  const json listed = fleet.get("/api/v1/requests?limit=100");
  ASSERT_TRUE(listed.contains("requests")) << listed.dump();
  std::map<std::int64_t, int> records;
  for (const json& r : listed["requests"]) ++records[r["id"].get<std::int64_t>()];
  EXPECT_EQ(records.size(), all.size());
  for (const auto& [id, n] : records) EXPECT_EQ(n, 1) << "request " << id;
  std::map<std::int64_t, std::vector<std::string>> pickups, deliveries;
  for (const json& e : fleet.trace()) {
    if (!e.contains("request") || !e["request"].is_number()) continue;
    const auto id = e["request"].get<std::int64_t>();
    if (e.value("event", "") == "picked_up") pickups[id].push_back(e["robot"]);
    if (e.value("event", "") == "delivered") deliveries[id].push_back(e["robot"]);
  }
  for (const auto id : all) {
    EXPECT_EQ(pickups[id].size(), 1u) << "request " << id << " picked up by " << ::testing::PrintToString(pickups[id]);
    EXPECT_EQ(deliveries[id], pickups[id]) << "request " << id;
    EXPECT_EQ(deliveries[id], std::vector<std::string>{robot_of(request(id))}) << "request " << id;
  }
  EXPECT_FALSE(cut_off.contains(robot_of(request(later)))) << "taken over by the server's side";
  if (carried_across) {
    EXPECT_TRUE(cut_off.contains(robot_of(request(*carried_across))));
  }
  EXPECT_TRUE(fleet.exited().empty()) << ::testing::PrintToString(fleet.exited());
}

// Messages no robot of the fleet could send, written on the fleet's topics while a robot serves
// a request: a delivery with an energy that is not a number, a state with a position that is not
// one, an award by and to a robot the fleet does not have, a motion command ten times the robot's
// speed. Each receiver drops each with one log line; the request is delivered once, by its robot,
// and the fleet view shows no forged value.
TEST(FleetFaults, MessagesNoRobotCouldSendAreDroppedAndTheFleetServesOn) {
  test::RunningFleet fleet("forged_messages", 1, 10.0);
  ::setenv("CYCLONEDDS_URI", fleet.env().front().substr(std::string("CYCLONEDDS_URI=").size()).c_str(), 1);
  ASSERT_TRUE(fleet.up(90s)) << fleet.logs();
  dds::Participant participant(test::test_slot().domain());
  auto events = dds::make_writer<msg::TaskEvent>(participant);
  auto states = dds::make_writer<msg::RobotState>(participant);
  auto awards = dds::make_writer<msg::Award>(participant);
  const std::size_t robots = fleet.fleet().robot_count();
  // Every agent and the server read events and awards; the server reads states.
  ASSERT_TRUE(test::eventually(
      [&] {
        return events.matched_readers() >= robots + 1 && awards.matched_readers() >= robots + 1 &&
               states.matched_readers() >= 1;
      },
      30s, 50ms));

  const std::int64_t id = post_soft_request(fleet);
  ASSERT_GT(id, 0);
  const auto request = [&] { return fleet.get("/api/v1/requests/" + std::to_string(id)); };
  ASSERT_TRUE(test::eventually([&] { return request().value("status", "") == "in_progress"; }, 60s, 100ms))
      << fleet.logs();
  const std::string holder = request()["robot"];
  const auto holder_class = RobotId::parse(holder)->cls;
  const double speed = fleet.fleet().robot_class(holder_class).speed_mps;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Motion commands travel in their robot's partition, where the world reads them.
  auto motion = dds::make_writer<msg::MotionCommand>(participant, dds::robot_partition(holder));
  ASSERT_TRUE(test::eventually([&] { return motion.matched_readers() >= 1; }, 30s, 50ms));

  events.write({holder, 1000, TaskEventKind::delivered, id, 1000, "GeneralWard2", nan, 0, 0});
  states.write({holder, 1000, nan, 0, 0, 1000, 0, RobotStatus::free, "Pharmacy", {}, 1, 1});
  awards.write({id, 99, "R9_9", "R9_9", msg::AwardState::ASSIGNED, Infeasibility::none, 1000});
  motion.write({holder, 999, msg::MotionGoal::FOLLOW, {{0, 0}, {1, 1}}, speed * 10, 0, 0, true});
  const auto logged = [&](const std::string& who, const std::string& what) {
    return test::eventually([&] { return fleet.logs().find(who + ": dropped " + what) != std::string::npos; }, 20s,
                            100ms);
  };
  EXPECT_TRUE(logged("request_server", "task event of " + holder));
  EXPECT_TRUE(logged("request_server", "robot state of " + holder));
  EXPECT_TRUE(logged("request_server", "award for request " + std::to_string(id)));
  EXPECT_TRUE(logged(holder, "award for request " + std::to_string(id)));
  EXPECT_TRUE(logged("sim_world", "motion command of " + holder));
  EXPECT_EQ(request().value("status", ""), "in_progress") << "a forged delivery was taken";
  EXPECT_EQ(request()["robot"], holder);

  ASSERT_TRUE(test::eventually([&] { return request().value("status", "") == "completed"; }, 180s, 500ms))
      << fleet.logs();
  EXPECT_EQ(request()["robot"], holder);
  int deliveries = 0;
  for (const json& e : fleet.http_trace())
    if (e["request"].is_number() && e["request"].get<std::int64_t>() == id && e.value("event", "") == "delivered") {
      ++deliveries;
      EXPECT_TRUE(e["energy_j"].is_number()) << e.dump();
    }
  EXPECT_EQ(deliveries, 1);
  const json robots_view = fleet.get("/api/v1/robots");
  EXPECT_TRUE(robots_view[holder]["x"].is_number()) << robots_view[holder].dump();
}

}  // namespace
}  // namespace hmr
