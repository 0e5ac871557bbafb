#include "hmr/eval/trace_check.hpp"

#include <gtest/gtest.h>

#include <sstream>

namespace hmr {
namespace {

class TraceCheckTest : public ::testing::Test {
 protected:
  Fleet fleet = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  Map map = Map::load(std::string(HMR_DATA_DIR) + "/maps/hospital.map");
  RobotId fast{0, 1}, other{1, 2};
  std::map<RequestId, RequestWindow> windows{{1, {10000, 200000}}};
  // The straight line from Kitchen to StaffRoom at CL0's speed, less 2.3 m at either end (a crowded
  // arrival, nudged while waiting), in ms.
  Millis fastest() const {
    const double meters =
        (map.location(map.find("Kitchen")).position - map.location(map.find("StaffRoom")).position).norm();
    return seconds_to_millis((meters - 4.6) / fleet.robot_class(0).speed_mps);
  }
  static TraceRecord event(Millis t, const char* what, std::optional<RobotId> robot, const char* location = nullptr,
                           double load_kg = 0) {
    TraceRecord r;
    r.t = t;
    r.event = what;
    r.request = 1;
    r.robot = robot;
    if (location) r.location = location;
    if (location) r.load_kg = load_kg;
    return r;
  }
  std::vector<TraceRecord> served_by(RobotId robot, Millis picked = 20000) const {
    return {event(5000, "received", std::nullopt, "Kitchen"), event(5100, "awarded", robot),
            event(picked, "picked_up", robot, "Kitchen", 5), event(picked + fastest() + 2000, "delivered", robot, "StaffRoom")};
  }
  std::vector<std::string> check(const std::vector<TraceRecord>& records) const {
    return check_trace(records, windows, fleet, map);
  }
};

TEST_F(TraceCheckTest, AServedRequestPasses) { EXPECT_TRUE(check(served_by(fast)).empty()); }

TEST_F(TraceCheckTest, RefusesAPickupBeforeTheEarliestTime) {
  const auto problems = check(served_by(fast, 9000));
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("before its earliest time"), std::string::npos) << problems[0];
}

TEST_F(TraceCheckTest, RefusesARequestServedByTwoRobotsOrTwice) {
  auto trace = served_by(fast);
  trace.push_back(event(300000, "picked_up", other, "Kitchen", 5));
  trace.push_back(event(400000, "delivered", other, "StaffRoom"));
  const auto problems = check(trace);
  ASSERT_EQ(problems.size(), 3u);  // picked up again, delivered twice, by a robot it was never awarded to
  EXPECT_NE(problems[0].find("picked up again by R1_2"), std::string::npos) << problems[0];
  EXPECT_NE(problems[1].find("delivered twice"), std::string::npos) << problems[1];
  EXPECT_NE(problems[2].find("never awarded to it"), std::string::npos) << problems[2];
}

TEST_F(TraceCheckTest, RefusesALoadOverCapacityAndALegFasterThanTheClassSpeed) {
  auto trace = served_by(fast);
  trace[2].load_kg = fleet.robot_class(0).capacity_kg + 1;
  trace[3].t = trace[2].t + fastest() - 100;
  const auto problems = check(trace);
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("capacity"), std::string::npos) << problems[0];
  EXPECT_NE(problems[1].find("faster than 1.50 m/s allows"), std::string::npos) << problems[1];
}

// A drop on the way names the place the robot last reached; it is no visit there.
TEST_F(TraceCheckTest, ADropOnTheWayIsNoVisit) {
  RequestId second = 2;
  windows[second] = {10000, 200000};
  auto trace = served_by(fast);
  // Let go a second before the delivery, naming the pickup it left a leg ago.
  TraceRecord drop = event(trace[3].t - 1000, "dropped", fast, "Kitchen");
  drop.request = second;
  TraceRecord awarded = event(5200, "awarded", fast);
  awarded.request = second;
  TraceRecord received = event(5000, "received", std::nullopt, "Kitchen");
  received.request = second;
  TraceRecord rejected = event(trace[3].t + 1000, "rejected", std::nullopt);
  rejected.request = second;
  trace.insert(trace.begin() + 3, drop);
  trace.insert(trace.begin() + 1, received);
  trace.insert(trace.begin() + 2, awarded);
  trace.push_back(rejected);
  // Delivered at StaffRoom as fast as the check allows from the pickup, not from the drop.
  EXPECT_TRUE(check(trace).empty()) << check(trace).front();
}

TEST_F(TraceCheckTest, RefusesARequestThatNeverBecameFinal) {
  auto trace = served_by(fast);
  trace.pop_back();
  const auto problems = check(trace);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0], "request 1 never became final");
}

TEST_F(TraceCheckTest, ReadsTheLinesItWrites) {
  const auto trace = served_by(fast);
  std::stringstream lines;
  write_trace(lines, trace);
  lines << "{\"t\": 1.0, \"ev\n";  // a line a crash cut short
  const auto back = read_trace(lines);
  ASSERT_EQ(back.size(), trace.size());
  EXPECT_EQ(back[2].robot, fast);
  EXPECT_EQ(back[2].location, "Kitchen");
  EXPECT_EQ(back[3].t, trace[3].t);
  EXPECT_TRUE(check(back).empty());
}

}  // namespace
}  // namespace hmr
