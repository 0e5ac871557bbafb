// Receivers distrust what they receive: each message the fleet's processes send passes, and
// each field no fleet could send makes it implausible, with the field named.
#include "hmr/msg/checks.hpp"

#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "hmr/time.hpp"
#include "shipped_data.hpp"

namespace hmr::msg {
namespace {

const Fleet& fleet() { return test::shipped_fleet(); }
const DistanceTable& map() { return test::shipped_map().distances(); }
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

ServiceRequest request() { return {7, "Pharmacy", "ICU", "T1", 5, 1000, 1000, 400000, TimeConstraint::hard}; }

// Passes as it is; with `corrupt` applied, fails naming `field`.
template <class M, class F>
void expect_refused(M m, F corrupt, const std::string& field) {
  ASSERT_EQ(implausible(m, fleet(), map()), "") << "the plausible message was refused";
  corrupt(m);
  const std::string why = implausible(m, fleet(), map());
  EXPECT_NE(why.find(field), std::string::npos) << "'" << why << "' does not name " << field;
}

TEST(MessageChecks, ARequestNamesPlacesAndATypeOfTheFleetWithinItsWindow) {
  expect_refused(request(), [](auto& m) { m.pickup = "Nowhere"; }, "pickup");
  expect_refused(request(), [](auto& m) { m.type = "T99"; }, "type");
  expect_refused(request(), [](auto& m) { m.id = 0; }, "request id");
  expect_refused(request(), [](auto& m) { m.demand_kg = kNaN; }, "demand_kg");
  expect_refused(request(), [](auto& m) { m.demand_kg = -1; }, "demand_kg");
  expect_refused(request(), [](auto& m) { m.deadline_ms = std::numeric_limits<std::int64_t>::max(); }, "deadline");
  expect_refused(request(), [](auto& m) { m.earliest_ms = m.deadline_ms + 1; }, "window");
  expect_refused(RequestNotice{7, request()}, [](auto& m) { m.request.dropoff = "Moon"; }, "dropoff");
  expect_refused(RequestNotice{7, request()}, [](auto& m) { m.id = 8; }, "names request 7");
  expect_refused(RequestCancel{7, 5000}, [](auto& m) { m.time_ms = -1; }, "time");
}

TEST(MessageChecks, AuctionMessagesNameRobotsOfTheFleet) {
  const AuctionCall call{7, 1, 0, "R1_0", 2000, request(), ""};
  expect_refused(call, [](auto& m) { m.auctioneer = "R9_0"; }, "auctioneer");
  expect_refused(call, [](auto& m) { m.holder = "nobody"; }, "holder");
  expect_refused(call, [](auto& m) { m.request.type = "T0"; }, "type");

  Bid bid{7, 0, "R0_3", Infeasibility::none, 1200, 300, 90000, 0.5, 2000, 60000, 3, "R1_0"};
  expect_refused(bid, [](auto& m) { m.robot = "R0_99"; }, "robot");
  expect_refused(bid, [](auto& m) { m.efficiency = kNaN; }, "efficiency");
  expect_refused(bid, [](auto& m) { m.used_energy_j = kInf; }, "used_energy_j");
  expect_refused(bid, [](auto& m) { m.completion_ms = -5; }, "completion");
  Bid infinite = bid;  // an infeasible bid is "infinite": algorithm 3's kNever
  infinite.status = Infeasibility::deadline;
  infinite.penalty_ms = infinite.marginal_penalty_ms = infinite.completion_ms = kNever;
  EXPECT_EQ(implausible(infinite, fleet(), map()), "");

  expect_refused(Offer{7, 0, "R1_0", "R0_3", 2000}, [](auto& m) { m.robot = ""; }, "robot");
  expect_refused(Award{7, 0, "R1_0", "R0_3", AwardState::ASSIGNED, Infeasibility::none, 2000},
                 [](auto& m) { m.robot = "R7_7"; }, "robot");
  expect_refused(Award{7, 0, "R1_0", "", AwardState::REJECTED, Infeasibility::deadline, 2000},
                 [](auto& m) { m.auctioneer = "x"; }, "auctioneer");
  expect_refused(AwardReply{7, 0, "R0_3", true, "R1_0"}, [](auto& m) { m.auctioneer = "R1_0 "; }, "auctioneer");
}

TEST(MessageChecks, EnergiesAndLoadsFitTheRobotsClass) {
  const RobotClass& cl0 = fleet().robot_class(0);
  const TaskEvent picked{"R0_3", 4, TaskEventKind::picked_up, 7, 30000, "Pharmacy", cl0.initial_energy_j / 2, 5, 0};
  expect_refused(picked, [](auto& m) { m.energy_j = kNaN; }, "energy_j");
  expect_refused(picked, [&](auto& m) { m.energy_j = cl0.initial_energy_j * 2; }, "energy_j");
  expect_refused(picked, [&](auto& m) { m.load_kg = cl0.capacity_kg + 1; }, "load_kg");
  expect_refused(picked, [](auto& m) { m.request_id = -1; }, "request id");
  expect_refused(picked, [](auto& m) { m.location = "Mars"; }, "location");
  TaskEvent charging = picked;  // about no request: -1 is its request id
  charging.kind = TaskEventKind::charge_start;
  charging.request_id = -1;
  charging.location = "Dock1";
  EXPECT_EQ(implausible(charging, fleet(), map()), "");

  const RobotState state{"R0_3", 30000, 10, 20, 0.5, cl0.initial_energy_j, 0, RobotStatus::free, "Pharmacy", {7, 8}, 3, 80};
  expect_refused(state, [](auto& m) { m.x = kNaN; }, "x");
  expect_refused(state, [](auto& m) { m.srl = {7, 0}; }, "srl");
  expect_refused(state, [](auto& m) { m.fleet_seen = 81; }, "sees 81");
  expect_refused(state, [](auto& m) { m.load_kg = -0.5; }, "load_kg");
}

TEST(MessageChecks, TheWorldsMessagesAndCommandsStayWithinTheClass) {
  const RobotClass& cl1 = fleet().robot_class(1);
  const MotionCommand follow{"R1_2", 3, MotionGoal::FOLLOW, {{1, 2}, {3, 4}}, cl1.speed_mps, 5, 0, false};
  expect_refused(follow, [&](auto& m) { m.max_speed_mps = cl1.speed_mps * 10; }, "max_speed_mps");
  expect_refused(follow, [](auto& m) { m.path.push_back({kInf, 0}); }, "waypoint x");
  expect_refused(follow, [](auto& m) { m.robot = "R1_2x"; }, "robot");
  const WorldRobot body{"R1_2", 5000, 1, 2, 0, 0.4, cl1.initial_energy_j, false, 3, false};
  expect_refused(body, [](auto& m) { m.yaw = kNaN; }, "yaw");
  expect_refused(body, [](auto& m) { m.energy_j = -1; }, "energy_j");
  expect_refused(Clock{5000, 20}, [](auto& m) { m.real_time_factor = 0; }, "real_time_factor");
  expect_refused(RobotPresence{"R1_2", 0}, [](auto& m) { m.robot = "R4_0"; }, "robot");
  const LegRecord leg{"R1_2", 1, "Dock1", "Pharmacy", 30, 0.4, 75000, 78000, 80000, 400, 420};
  expect_refused(leg, [](auto& m) { m.meters = kNaN; }, "meters");
}

// A batch keeps its plausible messages in order and logs one line per dropped one.
TEST(MessageChecks, PlausibleKeepsTheRestInOrderAndLogsEachDrop) {
  std::vector<std::string> logged;
  std::vector<RequestCancel> taken = {{1, 10}, {0, 10}, {2, 20}, {3, -4}};
  const auto kept = plausible(std::move(taken), fleet(), map(), [&](const std::string& line) { logged.push_back(line); });
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_EQ(kept[0].id, 1);
  EXPECT_EQ(kept[1].id, 2);
  ASSERT_EQ(logged.size(), 2u);
  EXPECT_EQ(logged[0].rfind("dropped cancel for request 0", 0), 0u) << logged[0];
}

}  // namespace
}  // namespace hmr::msg

#include "hmr/msg/request_messages.hpp"

namespace hmr {
namespace {

// What the server sends is what the agents plan with, the priority included.
TEST(RequestMessages, ARequestCrossesWithItsPriority) {
  const Fleet& fleet = test::shipped_fleet();
  const DistanceTable& map = test::shipped_map().distances();
  ServiceRequest r;
  r.id = 7;
  r.pickup = map.find("Pharmacy");
  r.dropoff = map.find("ICU");
  r.demand_kg = 5;
  r.deadline = 400000;
  for (auto priority : {Priority::routine, Priority::urgent, Priority::stat}) {
    r.priority = priority;
    const msg::ServiceRequest m = to_message(r, fleet, map);
    EXPECT_EQ(m.priority, priority);
    EXPECT_EQ(from_message(m, fleet, map), r);
  }
  EXPECT_EQ(msg::ServiceRequest{}.priority, Priority::routine);  // a sender that sets none
}

}  // namespace
}  // namespace hmr
