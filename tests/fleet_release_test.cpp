// The release path across processes: the real robot_agent and request_server executables over
// real Cyclone DDS, with this test as the world on sim_world's topics (the clock, one body state
// per robot in its partition, the motion commands). The first robot sent to drive is held where
// it set off, as in a jam; it releases the hard request it would now deliver late, and the fleet
// settles it with another robot, or rejects it: never held by two robots, never lost.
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

// Bodies that do what they are told at once (a follow ends at its path's end after its length at
// class speed), but for the first robot sent to drive: that one never gets anywhere.
class JammedWorld {
 public:
  JammedWorld(const Fleet& fleet, const Map& map, std::uint32_t domain, double rtf)
      : fleet_(fleet), participant_(domain), commands_(dds::make_reader<msg::MotionCommand>(participant_)),
        clock_(dds::make_writer<msg::Clock>(participant_)), rtf_(rtf) {
    for (const RobotId& id : fleet.robots()) {
      Body body;
      body.position = map.location(map.find(fleet.robot_class(id.cls).start_dock)).position;
      bodies_.emplace(id.str(), body);
      writers_.emplace(id.str(), dds::make_writer<msg::WorldRobot>(participant_, dds::robot_partition(id.str())));
    }
    thread_ = std::thread([this] { run(); });
  }
  ~JammedWorld() {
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
    body.command_id = c.command_id;
    body.done = c.goal == msg::MotionGoal::HOLD;
    if (body.done || c.path.empty()) return;
    body.goal = {c.path.back().x, c.path.back().y};
    double meters = 0.0;
    for (std::size_t i = 1; i < c.path.size(); ++i)
      meters += std::hypot(c.path[i].x - c.path[i - 1].x, c.path[i].y - c.path[i - 1].y);
    const RobotClass& cls = fleet_.robot_class(RobotId::parse(c.robot)->cls);
    body.done_at = now + static_cast<std::int64_t>(1000.0 * meters / cls.speed_mps) + c.charge_ms;
    std::lock_guard lock(mutex_);
    if (held_.empty() && c.goal == msg::MotionGoal::FOLLOW) held_ = c.robot;
    if (held_ == c.robot) body.done_at = std::numeric_limits<std::int64_t>::max();
  }

  const Fleet& fleet_;
  dds::Participant participant_;
  dds::Reader<msg::MotionCommand> commands_;
  dds::Writer<msg::Clock> clock_;
  std::map<std::string, dds::Writer<msg::WorldRobot>> writers_;
  std::map<std::string, Body> bodies_;
  double rtf_;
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
  JammedWorld world(fleet.fleet(), map, test::test_slot().domain(), 10.0);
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

}  // namespace
}  // namespace hmr
