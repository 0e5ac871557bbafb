// The protocol's paths that move a request between robots, across processes: the real
// robot_agent and request_server executables over real Cyclone DDS, with this test as the world
// on sim_world's topics (the clock, one body state per robot in its partition, the motion
// commands). Release: the first robot sent to drive is held where it set off, as in a jam; it
// releases the hard request it would now deliver late, and the fleet settles it with another
// robot, or rejects it. Hand-over (hmr-odta+): a robot gives a request it holds to another to
// take a new one only it can serve. Either way never held by two robots, never lost.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

#include "hmr/dds/entities.hpp"
#include "hmr/dds/topics.hpp"
#include "hmr/map.hpp"
#include "fleet_harness.hpp"

namespace hmr {
namespace {

using namespace std::chrono_literals;
using json = nlohmann::json;

// Bodies that do what they are told (a follow ends at its path's end after its length at class
// speed), but, with `hold_first_driver`, the first robot sent to drive: that one never gets anywhere.
class ScriptedWorld {
 public:
  ScriptedWorld(const Fleet& fleet, const Map& map, std::uint32_t domain, double rtf, bool hold_first_driver)
      : fleet_(fleet), participant_(domain), commands_(dds::make_reader<msg::MotionCommand>(participant_, dds::robot_partition("*"))),
        clock_(dds::make_writer<msg::Clock>(participant_)), rtf_(rtf), hold_first_driver_(hold_first_driver) {
    for (const RobotId& id : fleet.robots()) {
      Body body;
      body.position = map.location(map.find(fleet.robot_class(id.cls).start_dock)).position;
      bodies_.emplace(id.str(), body);
      writers_.emplace(id.str(), dds::make_writer<msg::WorldRobot>(participant_, dds::robot_partition(id.str())));
    }
    thread_ = std::thread([this] { run(); });
  }
  ~ScriptedWorld() {
    stop_ = true;
    thread_.join();
  }
  std::string held() {
    std::lock_guard lock(mutex_);
    return held_;
  }

 private:
  struct Body {
    Eigen::Vector2d position = Eigen::Vector2d::Zero();
    std::uint32_t command_id = 0;
    bool done = true;
    std::int64_t done_at = 0;
    Eigen::Vector2d goal = Eigen::Vector2d::Zero();
  };
  void run() {
    const auto start = std::chrono::steady_clock::now();
    while (!stop_) {
      const auto wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const auto now = static_cast<std::int64_t>(1000.0 * rtf_ * wall);
      for (const msg::MotionCommand& c : commands_.take()) apply(c, now);
      clock_.write({now, rtf_});
      for (auto& [name, body] : bodies_) {
        if (!body.done && body.done_at <= now) {
          body.done = true;
          body.position = body.goal;
        }
        const RobotClass& cls = fleet_.robot_class(RobotId::parse(name)->cls);
        writers_.at(name).write({name, now, body.position.x(), body.position.y(), 0.0, 0.0, cls.initial_energy_j, false,
                                 body.command_id, body.done});
      }
      std::this_thread::sleep_for(50ms);
    }
  }
  void apply(const msg::MotionCommand& c, std::int64_t now) {
    const auto it = bodies_.find(c.robot);
    if (it == bodies_.end()) return;
    Body& body = it->second;
    const bool driving_there = !body.done && c.goal == msg::MotionGoal::FOLLOW && !c.path.empty() &&
                               body.goal == Eigen::Vector2d(c.path.back().x, c.path.back().y);
    body.command_id = c.command_id;
    if (driving_there) return;  // told again (urgent, say): a body drives on, as the world's do
    body.done = c.goal == msg::MotionGoal::HOLD;
    if (body.done || c.path.empty()) return;
    body.goal = {c.path.back().x, c.path.back().y};
    double meters = 0.0;
    for (std::size_t i = 1; i < c.path.size(); ++i)
      meters += std::hypot(c.path[i].x - c.path[i - 1].x, c.path[i].y - c.path[i - 1].y);
    const RobotClass& cls = fleet_.robot_class(RobotId::parse(c.robot)->cls);
    body.done_at = now + static_cast<std::int64_t>(1000.0 * meters / cls.speed_mps) + c.charge_ms;
    std::lock_guard lock(mutex_);
    if (hold_first_driver_ && held_.empty() && c.goal == msg::MotionGoal::FOLLOW) held_ = c.robot;
    if (held_ == c.robot) body.done_at = std::numeric_limits<std::int64_t>::max();
  }

  const Fleet& fleet_;
  dds::Participant participant_;
  dds::Reader<msg::MotionCommand> commands_;
  dds::Writer<msg::Clock> clock_;
  std::map<std::string, dds::Writer<msg::WorldRobot>> writers_;
  std::map<std::string, Body> bodies_;
  double rtf_;
  bool hold_first_driver_;
  std::mutex mutex_;
  std::string held_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST(FleetRelease, ARobotHeldUpReleasesItsHardRequestAndTheFleetSettlesItOnce) {
  // The robots wait where they are: spread over the floor (the agents' default), the first robot
  // to drive would be one going to its waiting place, not the winner.
  test::RunningFleet fleet("release", 1, 10.0, {.agent_args = {"--idle-wait", "stay"}, .world_later = true});
  // This process joins the fleet's DDS domain the way its processes do.
  ::setenv("CYCLONEDDS_URI", fleet.env().front().substr(std::string("CYCLONEDDS_URI=").size()).c_str(), 1);
  const Map map = Map::load(std::string(HMR_DATA_DIR) + "/maps/hospital.map");
  ScriptedWorld world(fleet.fleet(), map, test::test_slot().domain(), 10.0, true);
  ASSERT_TRUE(fleet.up(90s)) << fleet.logs();
  auto http = fleet.client();
  const double now = fleet.get("/healthz").value("time_s", 0.0);
  const json body = {{"pickup", "Pharmacy"}, {"dropoff", "GeneralWard2"}, {"type", "T1"},        {"demand_kg", 5},
                     {"deadline", now + 150},  {"constraint", "hard"}};
  const auto r = http.Post("/api/v1/requests", body.dump(), "application/json");
  ASSERT_TRUE(r && r->status == 201) << (r ? r->body : "no answer");
  const std::int64_t id = json::parse(r->body)["id"];
  const auto status = [&] { return fleet.get("/api/v1/requests/" + std::to_string(id)).value("status", ""); };
  ASSERT_TRUE(test::eventually([&] { return status() == "completed" || status() == "rejected"; }, 120s, 500ms))
      << status() << "\n" << fleet.logs();

  // Awarded to the held robot, dropped by it, then settled once: by another robot, or rejected.
  const std::string held = world.held();
  ASSERT_FALSE(held.empty());
  std::vector<std::string> holders;
  bool dropped = false;
  for (const json& e : fleet.http_trace()) {
    if (e.value("request", -1) != id) continue;
    const std::string event = e.value("event", "");
    if (event == "awarded") holders.push_back(e["robot"].get<std::string>());
    if (event == "dropped") {
      EXPECT_EQ(e["robot"], held);
      dropped = true;
    }
    if (event == "delivered") {
      EXPECT_TRUE(dropped) << "delivered before its release";
      EXPECT_NE(e["robot"], held) << "the held robot delivered it";
    }
  }
  EXPECT_TRUE(dropped) << fleet.logs();
  ASSERT_FALSE(holders.empty());
  EXPECT_EQ(holders.front(), held);
  for (std::size_t i = 1; i < holders.size(); ++i) EXPECT_NE(holders[i], held) << "given back to the held robot";
  EXPECT_LE(holders.size(), 2u);
}

// One robot per class, waiting where they start. R0_0 (CL0, the only class serving T2, at Dock2)
// wins k (T1, soft, Kitchen to GeneralWard3 from t+80 s, due 19 s later), which CL1 (R1_0, at
// Dock3) would deliver a few seconds late. Then j (T2, hard, Emergency to GeneralWard1 by
// t+130 s): R0_0 can make it only by serving j first, which makes k over a minute late. With
// hmr-odta+ R0_0 hands k to R1_0 and takes j; each delivers its own.
TEST(FleetHandOver, ARobotHandsARequestItHoldsToAnotherToTakeOneOnlyItServes) {
  test::RunningFleet fleet("hand-over", 1, 10.0,
                           {.agent_args = {"--allocator", "hmr-odta+", "--idle-wait", "stay", "--travel", "fleet"},
                            .world_later = true});
  ::setenv("CYCLONEDDS_URI", fleet.env().front().substr(std::string("CYCLONEDDS_URI=").size()).c_str(), 1);
  const Map map = Map::load(std::string(HMR_DATA_DIR) + "/maps/hospital.map");
  ScriptedWorld world(fleet.fleet(), map, test::test_slot().domain(), 10.0, false);
  ASSERT_TRUE(fleet.up(90s)) << fleet.logs();
  auto http = fleet.client();
  const double t0 = fleet.get("/healthz").value("time_s", 0.0);
  const auto post = [&](const json& body) {
    const auto r = http.Post("/api/v1/requests", body.dump(), "application/json");
    EXPECT_TRUE(r && r->status == 201) << (r ? r->body : "no answer");
    return r && r->status == 201 ? json::parse(r->body)["id"].get<std::int64_t>() : std::int64_t{-1};
  };
  const auto status = [&](std::int64_t id) {
    return fleet.get("/api/v1/requests/" + std::to_string(id)).value("status", "");
  };
  const std::int64_t k = post({{"pickup", "Kitchen"}, {"dropoff", "GeneralWard3"}, {"type", "T1"}, {"demand_kg", 5},
                               {"earliest_time", t0 + 80}, {"deadline", t0 + 99}, {"constraint", "soft"}});
  ASSERT_TRUE(test::eventually([&] { return status(k) == "in_progress"; }, 30s, 100ms)) << status(k) << fleet.logs();
  ASSERT_EQ(fleet.get("/api/v1/requests/" + std::to_string(k)).value("robot", ""), "R0_0") << fleet.logs();
  // Only once R0_0 plans with it: a request auctioned while the award of k is still on its way
  // to R0_0 is bid for as if R0_0 were free, and taken beside k without the move (seen 1 in 10).
  const auto plans_k = [&] {
    const json srl = fleet.get("/api/v1/robots")["R0_0"].value("srl", json::array());
    return std::find(srl.begin(), srl.end(), json(k)) != srl.end();
  };
  ASSERT_TRUE(test::eventually(plans_k, 30s, 100ms)) << fleet.logs();
  const std::int64_t j = post({{"pickup", "Emergency"}, {"dropoff", "GeneralWard1"}, {"type", "T2"}, {"demand_kg", 5},
                               {"deadline", t0 + 130}, {"constraint", "hard"}});
  for (const std::int64_t id : {k, j})
    ASSERT_TRUE(test::eventually([&] { return status(id) == "completed" || status(id) == "rejected"; }, 120s, 500ms))
        << id << ": " << status(id) << "\n" << fleet.logs();

  std::map<std::int64_t, std::vector<std::string>> awarded, picked_up, delivered;
  std::map<std::int64_t, double> penalty;
  for (const json& e : fleet.http_trace()) {
    if (!e["request"].is_number() || !e["robot"].is_string()) continue;  // received, charging
    const std::int64_t id = e["request"].get<std::int64_t>();
    const std::string event = e["event"].get<std::string>(), robot = e["robot"].get<std::string>();
    if (event == "awarded" || event == "reassigned") awarded[id].push_back(robot);
    if (event == "picked_up") picked_up[id].push_back(robot);
    if (event == "delivered") {
      delivered[id].push_back(robot);
      penalty[id] = e.value("penalty_s", 0.0);
    }
  }
  EXPECT_EQ(awarded[k], (std::vector<std::string>{"R0_0", "R1_0"})) << fleet.logs();
  EXPECT_EQ(picked_up[k], (std::vector<std::string>{"R1_0"}));
  EXPECT_EQ(delivered[k], (std::vector<std::string>{"R1_0"}));
  EXPECT_EQ(awarded[j], (std::vector<std::string>{"R0_0"}));
  EXPECT_EQ(delivered[j], (std::vector<std::string>{"R0_0"}));
  EXPECT_EQ(penalty[j], 0.0) << "a hard request, on time";
}

}  // namespace
}  // namespace hmr
