#include "hmr/execution.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"

namespace hmr {
namespace {

using Kind = ExecutionEvent::Kind;
using test::request;

// The names the trace, the logs and GET /api/v1/robots print (docs/trace.md, docs/http_api.md).
TEST(ExecutionNames, StatusesAndEventKindsKeepTheirNames) {
  EXPECT_STREQ(to_string(RobotStatus::free), "free");
  EXPECT_STREQ(to_string(RobotStatus::busy), "busy");
  EXPECT_STREQ(to_string(RobotStatus::charging), "charging");
  EXPECT_STREQ(to_string(RobotStatus::failed), "failed");
  EXPECT_STREQ(to_string(Kind::picked_up), "picked_up");
  EXPECT_STREQ(to_string(Kind::delivered), "delivered");
  EXPECT_STREQ(to_string(Kind::charge_start), "charge_start");
  EXPECT_STREQ(to_string(Kind::charge_end), "charge_end");
  EXPECT_STREQ(to_string(Kind::dropped), "dropped");
  EXPECT_STREQ(to_string(Kind::robot_failed), "robot_failed");
}

class ExecutionTest : public ::testing::Test {
 protected:
  DistanceTable map = test::line_world();
  LocationId dock1 = map.find("Dock1"), a = map.find("A"), b = map.find("B"), c = map.find("C");
  RobotClass cls = test::simple_class();
  EnergyModel energy{test::simple_energy()};
  RobotPlanner planner{cls, 1.0, map, energy};

  RobotExecution robot_at(LocationId where, double energy_j = 10000) {
    return RobotExecution({0, 0}, planner, where, 0, energy_j);
  }
  static void win(RobotExecution& robot, Millis now, const ServiceRequest& r) {
    const Bid bid = robot.bid(now, r);
    ASSERT_TRUE(bid.feasible());
    robot.assign(now, r, bid);
  }
};

TEST_F(ExecutionTest, ANewPlannerRetimesWhatFollowsTheLegUnderWayAndKeepsItsCommitments) {
  RobotExecution robot = robot_at(dock1);
  win(robot, 0, request(1, a, b, 5, 0, 16, TimeConstraint::hard));  // to A in 5 s, B at 15 s
  ASSERT_EQ(robot.plan().back().end, 15000);
  // Learned: legs take 2 s more than d / v. Under way to A, that leg stays as it is; the leg to
  // B is re-timed, and the hard request, now late, is kept.
  const RobotPlanner slower(cls, 1.0, map, energy, {.travel = {{2.0, 1.0}, {2.0, 1.0}}});
  robot.use_planner(1000, slower);
  EXPECT_EQ(&robot.planner(), &slower);
  ASSERT_GE(robot.plan().size(), 2u);  // the leg under way, (serving at A,) the leg to B
  EXPECT_EQ(robot.plan().front().end, 5000);
  EXPECT_EQ(robot.plan().back().end, 5000 + 12000);
  EXPECT_EQ(robot.srl().size(), 1u);
  const auto events = robot.advance_to(60000);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[1], (ExecutionEvent{Kind::delivered, 17000, 1, b, 9470, 0, 1000}));
}

TEST_F(ExecutionTest, AFreeRobotDrivesToItsWaitingPlaceAndPlansFromThere) {
  ExecutionOptions options;
  options.waiting_place = b;
  RobotExecution robot({0, 0}, planner, dock1, 0, 10000, options);
  EXPECT_TRUE(robot.advance_to(0).empty());
  ASSERT_EQ(robot.plan().size(), 1u);  // Dock1 -> B, 30 m at 2 m/s
  EXPECT_EQ(robot.plan().front().to, b);
  EXPECT_EQ(robot.plan().front().end, 15000);
  EXPECT_EQ(robot.status(), RobotStatus::free);  // free all the same: it takes requests on the way
  const Bid bid = robot.bid(1000, request(1, b, c, 5, 0, 100));
  ASSERT_TRUE(bid.feasible());
  EXPECT_EQ(bid.completion, 15000 + planner.leg_time(b, c));  // from B, where the leg under way ends
  robot.advance_to(20000);
  EXPECT_EQ(robot.location(), b);
  EXPECT_TRUE(robot.plan().empty());  // there: it stays
  // Too little energy to arrive above the charging threshold: it charges instead.
  RobotExecution low({0, 1}, planner, dock1, 0, 0.31 * cls.initial_energy_j, options);
  low.advance_to(0);
  EXPECT_TRUE(low.plan().empty());
}

TEST_F(ExecutionTest, DrivesOneRequestAndReportsEvents) {
  RobotExecution robot = robot_at(dock1);
  EXPECT_EQ(robot.status(), RobotStatus::free);
  win(robot, 0, request(1, a, b, 5, 0, 12));
  EXPECT_EQ(robot.status(), RobotStatus::busy);
  EXPECT_TRUE(robot.advance_to(4999).empty());
  EXPECT_NEAR(robot.energy_at(2500), 10000 - 100, 1e-9);  // halfway along the first leg
  const auto first = robot.advance_to(5000);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0], (ExecutionEvent{Kind::picked_up, 5000, 1, a, 9800, 5, 0}));
  EXPECT_DOUBLE_EQ(robot.load_kg(), 5);
  const auto second = robot.advance_to(60000);
  ASSERT_EQ(second.size(), 1u);
  EXPECT_EQ(second[0], (ExecutionEvent{Kind::delivered, 15000, 1, b, 9470, 0, 3000}));  // 3 s late
  EXPECT_EQ(robot.status(), RobotStatus::free);
  EXPECT_TRUE(robot.srl().empty());
  EXPECT_EQ(robot.location(), b);
}

TEST_F(ExecutionTest, ReplansFromTheEndOfTheLegUnderWay) {
  RobotExecution robot = robot_at(dock1);
  win(robot, 0, request(1, c, c, 1, 0, 1000));  // 30 s to C
  robot.advance_to(10000);
  const auto view = robot.planning_view(10000);
  EXPECT_EQ(view.state.location, c);  // committed to the leg towards C
  EXPECT_EQ(view.state.time, 30000);
  ASSERT_EQ(view.sequence.size(), 2u);  // pickup and drop-off at C still to serve
  // A request at A, which the robot passed already, is served after C.
  win(robot, 10000, request(2, a, a, 1, 0, 1000));
  std::vector<RequestId> delivered;
  for (const auto& e : robot.advance_to(200000))
    if (e.kind == Kind::delivered) delivered.push_back(e.request);
  EXPECT_EQ(delivered, (std::vector<RequestId>{1, 2}));
}

TEST_F(ExecutionTest, CancelDropsARequestNotYetPickedUp) {
  RobotExecution robot = robot_at(dock1);
  win(robot, 0, request(1, a, b, 1, 0, 1000));
  win(robot, 0, request(2, c, c, 1, 0, 1000));
  EXPECT_TRUE(robot.cancel(0, 2));
  EXPECT_FALSE(robot.cancel(0, 2));  // gone already
  robot.advance_to(5000);            // request 1 picked up
  EXPECT_FALSE(robot.cancel(5000, 1));
  std::vector<RequestId> delivered;
  for (const auto& e : robot.advance_to(100000))
    if (e.kind == Kind::delivered) delivered.push_back(e.request);
  EXPECT_EQ(delivered, (std::vector<RequestId>{1}));
}

// hmr-odta+'s move at one robot: the bid without a request is the bid after cancel(), and the
// swap makes exactly that plan.
TEST_F(ExecutionTest, ABidWithoutARequestIsTheBidOnThePlanCancelLeaves) {
  RobotExecution robot = robot_at(dock1);
  win(robot, 0, request(1, a, b, 1, 0, 1000));
  win(robot, 0, request(2, c, c, 1, 0, 40));  // on time only if served first
  const ServiceRequest next = request(3, c, a, 1, 0, 1000);
  const auto without_1 = robot.bid_without(0, next, 1);
  ASSERT_TRUE(without_1);
  RobotExecution cancelled = robot;
  ASSERT_TRUE(cancelled.cancel(0, 1));
  const Bid after_cancel = cancelled.bid(0, next);
  EXPECT_EQ(without_1->bid.completion, after_cancel.completion);
  EXPECT_EQ(without_1->bid.penalty, after_cancel.penalty);
  EXPECT_EQ(without_1->saving, robot.bid(0, next).penalty - robot.bid(0, next).marginal_penalty - after_cancel.penalty +
                                   after_cancel.marginal_penalty);
  EXPECT_FALSE(robot.bid_without(0, next, 9));  // not held
  robot.swap(0, next, *without_1);
  std::vector<RequestId> ids;
  for (const auto& e : robot.srl()) ids.push_back(e.request.id);
  EXPECT_EQ(ids, (std::vector<RequestId>{2, 3}));
  // Once picked up, a request is not the robot's to give up.
  robot.advance_to(100000);
  EXPECT_FALSE(robot.bid_without(100000, next, 2));
}

// A request held for a hand-over is planned but its pickup waits until it is handed over.
TEST_F(ExecutionTest, AHeldPickupIsNotServedUntilReleased) {
  RobotExecution robot = robot_at(dock1);
  win(robot, 0, request(1, a, b, 1, 0, 1000));
  robot.hold_pickup(1, true);
  EXPECT_TRUE(robot.pickup_held(1));
  EXPECT_TRUE(robot.advance_to(60000).empty()) << "neither picked up nor delivered";
  ASSERT_EQ(robot.srl().size(), 1u);
  EXPECT_FALSE(robot.srl()[0].picked_up);
  robot.hold_pickup(1, false);
  std::vector<Kind> kinds;
  for (const auto& e : robot.advance_to(200000)) kinds.push_back(e.kind);
  EXPECT_EQ(kinds, (std::vector<Kind>{Kind::picked_up, Kind::delivered}));
  EXPECT_THROW(robot.hold_pickup(1, true), std::logic_error);  // delivered: nothing to hold
}

TEST_F(ExecutionTest, ChargingDetourIsReported) {
  RobotExecution robot = robot_at(a, 400);
  win(robot, 0, request(1, a, c, 0, 0, 400, TimeConstraint::hard));
  std::vector<Kind> kinds;
  std::vector<Millis> times;
  for (const auto& e : robot.advance_to(400000)) {
    kinds.push_back(e.kind);
    times.push_back(e.time);
  }
  EXPECT_EQ(kinds, (std::vector<Kind>{Kind::picked_up, Kind::charge_start, Kind::charge_end, Kind::delivered}));
  EXPECT_EQ(times, (std::vector<Millis>{0, 5000, 305000, 335000}));
}

TEST_F(ExecutionTest, FreeRobotLowOnEnergyGoesToCharge) {
  RobotExecution robot = robot_at(b, 2000);  // below 30 % of 10 kJ
  const auto events = robot.advance_to(1000);
  EXPECT_TRUE(events.empty());
  EXPECT_EQ(robot.status(), RobotStatus::charging);  // on its way to Dock1, 30 m away
  const auto later = robot.advance_to(400000);
  ASSERT_EQ(later.size(), 2u);
  EXPECT_EQ(later[0].kind, Kind::charge_start);
  EXPECT_EQ(later[0].time, 15000);
  EXPECT_EQ(later[1].kind, Kind::charge_end);
  EXPECT_EQ(later[1].time, 315000);
  EXPECT_DOUBLE_EQ(robot.energy_j(), 10000);
  EXPECT_EQ(robot.status(), RobotStatus::free);
}

TEST_F(ExecutionTest, AssignRefusesAStaleBid) {
  RobotExecution robot = robot_at(dock1);
  const ServiceRequest r = request(1, a, b, 1, 0, 1000);
  const Bid bid = robot.bid(0, r);
  Bid stale = bid;
  stale.pickup_position = 3;  // positions that do not exist in the robot's schedule
  stale.dropoff_position = 4;
  EXPECT_THROW(robot.assign(0, r, stale), std::invalid_argument);
  EXPECT_NO_THROW(robot.assign(0, r, bid));
}

}  // namespace
}  // namespace hmr

namespace hmr {
namespace {

using Kind = ExecutionEvent::Kind;
using test::request;

// Driven by a body: segments end when the body reports, and the rest is re-timed.
class DrivenExecutionTest : public ExecutionTest {
 protected:
  RobotExecution robot_with(const ServiceRequest& r, LocationId where = kNoLocation, double energy_j = 10000) {
    RobotExecution robot({0, 0}, planner, where == kNoLocation ? dock1 : where, 0, energy_j);
    const Bid bid = robot.bid(0, r);
    EXPECT_TRUE(bid.feasible());
    robot.assign(0, r, bid);
    return robot;
  }
};

TEST_F(DrivenExecutionTest, ArrivalLateRetimesTheRest) {
  RobotExecution robot = robot_with(request(1, a, b, 5, 0, 100));
  const auto version = robot.plan_version();
  const auto events = robot.complete_front(7000, 9750);  // 2 s later than planned, 50 J more used
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0], (ExecutionEvent{Kind::picked_up, 7000, 1, a, 9750, 5, 0}));
  EXPECT_NE(robot.plan_version(), version);
  ASSERT_EQ(robot.plan().size(), 1u);
  EXPECT_EQ(robot.plan().front().begin, 7000);
  EXPECT_EQ(robot.plan().front().end, 17000);
  EXPECT_DOUBLE_EQ(robot.plan().front().energy_end_j, 9750 - 330);
  const auto delivered = robot.complete_front(18000, 9400);
  ASSERT_EQ(delivered.size(), 1u);
  EXPECT_EQ(delivered[0].kind, Kind::delivered);
  EXPECT_EQ(delivered[0].time, 18000);
  EXPECT_EQ(robot.status(), RobotStatus::free);
}

TEST_F(DrivenExecutionTest, ADelayedHardRequestIsStillDeliveredWithItsPenalty) {
  RobotExecution robot = robot_with(request(1, a, b, 1, 0, 16, TimeConstraint::hard));
  robot.complete_front(9000, 9800);  // 4 s late at the pickup: the drop-off at 19 s misses 16 s
  ASSERT_EQ(robot.plan().size(), 1u);
  const auto events = robot.complete_front(19000, 9500);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, Kind::delivered);
  EXPECT_EQ(events[0].penalty, 3000);
}

// Monitoring: the body says the leg under way ends later; the rest is re-timed from there and a
// hard request not yet picked up that would now be late is named.
TEST_F(DrivenExecutionTest, ALegPredictedLateRetimesTheRestAndNamesTheHardRequestsItMakesLate) {
  RobotExecution robot = robot_with(request(1, a, b, 1, 0, 16, TimeConstraint::hard));
  EXPECT_TRUE(robot.late_hard_requests(2000).empty());  // planned: at A at 5 s, at B at 15 s
  const auto version = robot.plan_version();
  EXPECT_FALSE(robot.delay_front(2000, 5000));  // no later than planned
  EXPECT_FALSE(robot.delay_front(6000, 5500));  // not after now
  ASSERT_TRUE(robot.delay_front(2000, 7000));
  EXPECT_NE(robot.plan_version(), version);
  EXPECT_EQ(robot.plan().front().begin, 0);  // the same leg, still under way
  EXPECT_EQ(robot.plan().front().end, 7000);
  EXPECT_EQ(robot.plan().back().end, 17000);
  EXPECT_EQ(robot.late_hard_requests(2000), std::vector<RequestId>{1});
  // Past its planned end the leg can still be re-timed: the body has not arrived.
  ASSERT_TRUE(robot.delay_front(8000, 9000));
  EXPECT_EQ(robot.plan().back().end, 19000);
}

// At the bound hard deadlines are accepted at, a request may be late before it is at the expected
// times: what monitoring releases at its last chance (AgentCore::monitor).
TEST_F(DrivenExecutionTest, AHardRequestCanBeLateAtTheBoundBeforeItIsAtTheExpectedTimes) {
  // Expected: 5 s to A, 10 s on to B; bound: twice as long. Due at 30 s: just in time at the bound.
  const RobotPlanner bounded(cls, 1.0, map, energy, {.travel = {{0.0, 1.0}, {0.0, 0.5}}});
  RobotExecution robot({0, 0}, bounded, dock1, 0, 10000);
  win(robot, 0, request(1, a, b, 1, 0, 30, TimeConstraint::hard));
  EXPECT_TRUE(robot.late_hard_requests(2000, true).empty());
  ASSERT_TRUE(robot.delay_front(2000, 11000));  // at A at 11 s: at B by 21 s expected, 31 s at the bound
  EXPECT_TRUE(robot.late_hard_requests(2000).empty());
  EXPECT_EQ(robot.late_hard_requests(2000, true), std::vector<RequestId>{1});
}

// A hard deadline is at risk once the plan would miss it at the bound, on board too: what the
// agent drives urgent legs for (AgentCore::command_body).
TEST_F(DrivenExecutionTest, AHardDeadlineIsAtRiskOnceItIsLateAtTheBoundOnBoardToo) {
  const RobotPlanner bounded(cls, 1.0, map, energy, {.travel = {{0.0, 1.0}, {0.0, 0.5}}});
  RobotExecution robot({0, 0}, bounded, dock1, 0, 10000);
  win(robot, 0, request(1, a, b, 1, 0, 30, TimeConstraint::hard));  // 10 s to A, 20 s on at the bound
  EXPECT_FALSE(robot.hard_deadline_at_risk(0));
  EXPECT_FALSE(robot.hard_deadline_at_risk(2000));
  robot.complete_front(11000, 9800);  // at A at 11 s, picked up: 20 s on at the bound misses 30 s
  EXPECT_TRUE(robot.late_hard_requests(11000, true).empty()) << "on board: not for release";
  EXPECT_TRUE(robot.hard_deadline_at_risk(11000));
}

// Soft requests put nothing at risk, however late.
TEST_F(DrivenExecutionTest, ALateSoftRequestIsNoHardDeadlineAtRisk) {
  RobotExecution robot = robot_with(request(1, a, b, 1, 0, 16));
  ASSERT_TRUE(robot.delay_front(2000, 30000));
  EXPECT_FALSE(robot.hard_deadline_at_risk(2000));
}

// A body that has not reported its arrival is still on the leg, past its planned end too: a bid
// then plans from the leg's end, no sooner than now, never from the place the robot left.
TEST_F(DrivenExecutionTest, AnOverdueLegIsStillUnderWay) {
  RobotExecution robot = robot_with(request(1, a, b, 1, 0, 100));  // dock1 -> A planned to end at 5 s
  const RobotExecution::PlanningView view = robot.planning_view(8000);
  EXPECT_EQ(view.state.location, a);
  EXPECT_EQ(view.state.time, 8000);
  EXPECT_EQ(robot.plan().front().from, dock1);
}

// A request already on board is not named: it goes where its robot goes.
TEST_F(DrivenExecutionTest, AHardRequestOnBoardIsNeverNamedForRelease) {
  RobotExecution robot = robot_with(request(1, a, b, 1, 0, 16, TimeConstraint::hard));
  robot.complete_front(5000, 9800);  // picked up on time
  ASSERT_TRUE(robot.delay_front(6000, 25000));
  EXPECT_TRUE(robot.late_hard_requests(6000).empty());
}

TEST_F(DrivenExecutionTest, ABatteryLowerThanPlannedSendsTheRobotToChargeFirst) {
  RobotExecution robot = robot_with(request(1, a, c, 1, 0, 1000));
  // At A the body reports 250 J: not enough for the 50 m to C (and back to a dock) as planned.
  const auto events = robot.complete_front(5000, 250);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, Kind::picked_up);
  ASSERT_GE(robot.plan().size(), 3u);
  EXPECT_EQ(robot.plan()[0].kind, Segment::Kind::travel);
  EXPECT_EQ(robot.plan()[0].to, dock1);
  EXPECT_EQ(robot.plan()[1].kind, Segment::Kind::charge);
  const auto at_dock = robot.complete_front(10000, 50);
  ASSERT_EQ(at_dock.size(), 1u);
  EXPECT_EQ(at_dock[0].kind, Kind::charge_start);
  const auto charged = robot.complete_front(310000, 10000);
  ASSERT_EQ(charged.size(), 1u);
  EXPECT_EQ(charged[0].kind, Kind::charge_end);
  const auto delivered = robot.complete_front(340000, 9300);
  ASSERT_EQ(delivered.size(), 1u);
  EXPECT_EQ(delivered[0].kind, Kind::delivered);
}

TEST_F(DrivenExecutionTest, OnTheWayTheReserveIsSpentRatherThanChargingWithARequestOnBoard) {
  PlanningOptions options;
  options.energy_reserve = 0.1;  // 1000 J kept beyond ME at every stop of a plan
  const RobotPlanner careful(cls, 1.0, map, energy, options);
  RobotExecution robot({0, 0}, careful, dock1, 0, 10000);
  const ServiceRequest r = request(1, a, c, 1, 0, 100, TimeConstraint::hard);
  const Bid bid = robot.bid(0, r);
  ASSERT_TRUE(bid.feasible());
  robot.assign(0, r, bid);
  // At A the body reports 2000 J: A -> C costs 612 J, which leaves less than ME + the reserve at
  // C, so keeping the reserve means a 300 s charge first and a late hard delivery.
  const auto events = robot.complete_front(5000, 2000);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, Kind::picked_up);
  ASSERT_EQ(robot.plan().size(), 1u);
  EXPECT_EQ(robot.plan()[0].kind, Segment::Kind::travel);
  EXPECT_EQ(robot.plan()[0].to, c);
  EXPECT_DOUBLE_EQ(robot.plan()[0].energy_end_j, 2000 - 612);
  const auto delivered = robot.complete_front(30000, 1388);
  ASSERT_EQ(delivered.size(), 1u);
  EXPECT_EQ(delivered[0].kind, Kind::delivered);
  EXPECT_EQ(delivered[0].penalty, 0);
}

// Spending the reserve stops at the floor: the leg to the dock costs more than planned too (a plan
// that spent it down to ME ran flat 0.9 m short of Dock3 on the live fleet).
TEST_F(DrivenExecutionTest, SpendingTheReserveKeepsTheEnergyFloor) {
  PlanningOptions options;
  options.energy_reserve = 0.1;
  const RobotPlanner careful(cls, 1.0, map, energy, options);
  const ServiceRequest r = request(1, a, c, 1, 0, 100, TimeConstraint::hard);
  // At A with what reaches C and then a dock with ME, plus 250 J: within a 500 J floor.
  const double at_a = 612 + energy.minimum_energy(cls, map, c, 0) + 250;
  const auto first_leg_after_a = [&](double floor) {
    RobotExecution robot({0, 0}, careful, dock1, 0, 10000, {.energy_floor = floor});
    robot.assign(0, r, robot.bid(0, r));
    robot.complete_front(5000, at_a);
    return robot.plan().at(0).to;
  };
  EXPECT_EQ(first_leg_after_a(0.0), c);       // down to ME: straight on
  EXPECT_NE(first_leg_after_a(0.05), c);      // keeps 500 J: charges first
}

TEST_F(DrivenExecutionTest, WaitsEndByTime) {
  RobotExecution robot = robot_with(request(1, a, b, 1, 20, 100));
  robot.complete_front(5000, 9800);  // at A at 5 s; the pickup is not before 20 s
  ASSERT_EQ(robot.plan().front().kind, Segment::Kind::wait);
  EXPECT_TRUE(robot.finish_waits(19999).empty());
  const auto events = robot.finish_waits(20000);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, Kind::picked_up);
  EXPECT_EQ(events[0].time, 20000);
  EXPECT_EQ(robot.plan().front().kind, Segment::Kind::travel);
  EXPECT_TRUE(robot.complete_front(20000, 9000).size() == 1);
}

// Short of energy on arrival at a drop-off, a robot delivers there before it goes to charge: the
// delivery costs no travel. (Before, a CL0 at ICU whose leg had used 1.3 x the energy planned
// drove off to charge with ICU's request on board, and its battery ran flat on the way.)
TEST_F(DrivenExecutionTest, ShortOfEnergyAtADropOffItDeliversBeforeGoingToCharge) {
  RobotExecution robot = robot_with(request(1, a, b, 5, 0, 100));
  robot.complete_front(5000, 9800);  // picked up at A
  robot.use_planner(6000, planner);  // re-planned on the way: the leg to B no longer serves the drop-off
  ASSERT_FALSE(robot.plan().front().serves);
  const auto events = robot.complete_front(15000, 50);  // at B with 50 J: no dock within reach of the plan
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().kind, Kind::delivered);
  EXPECT_EQ(events.front().time, 15000);
  EXPECT_EQ(events.front().location, b);
  EXPECT_TRUE(robot.srl().empty());
}

TEST_F(DrivenExecutionTest, AWaitAtAHeldPickupDoesNotEnd) {
  RobotExecution robot = robot_with(request(1, a, b, 1, 20, 100));
  robot.complete_front(5000, 9800);  // at A at 5 s; the pickup is not before 20 s
  robot.hold_pickup(1, true);
  EXPECT_TRUE(robot.finish_waits(60000).empty());
  EXPECT_EQ(robot.plan().front().kind, Segment::Kind::wait);
  EXPECT_TRUE(robot.cancel(60000, 1));  // let go: not the robot's after all
  EXPECT_FALSE(robot.pickup_held(1));
  EXPECT_TRUE(robot.srl().empty());
}

TEST_F(DrivenExecutionTest, CompleteFrontIgnoresWaits) {
  RobotExecution robot = robot_with(request(1, a, a, 1, 0, 100), a);  // served where it stands
  ASSERT_EQ(robot.plan().front().kind, Segment::Kind::wait);
  EXPECT_TRUE(robot.complete_front(100, 10000).empty());
  EXPECT_EQ(robot.finish_waits(0).size(), 2u);  // picked up and delivered at once
}

}  // namespace
}  // namespace hmr

namespace hmr {
namespace {

TEST_F(ExecutionTest, AFreeRobotAdoptsTheBatteryItsBodyReportsAndChargesBelowTheThreshold) {
  RobotExecution robot = robot_at(b, 5000);
  EXPECT_FALSE(robot.observe_idle_battery(1000, 4000));  // parked off: spent 1 kJ, still above 30 %
  EXPECT_DOUBLE_EQ(robot.energy_j(), 4000);
  EXPECT_EQ(robot.status(), RobotStatus::free);
  const Bid bid = robot.bid(1000, test::request(1, a, c, 1, 0, 1000));
  EXPECT_DOUBLE_EQ(bid.remaining_energy_j + bid.used_energy_j, 4000);  // bids start from the truth
  EXPECT_TRUE(robot.observe_idle_battery(2000, 2500));  // below 30 % of 10 kJ
  EXPECT_EQ(robot.status(), RobotStatus::charging);
  ASSERT_FALSE(robot.plan().empty());
  EXPECT_EQ(robot.plan().front().begin, 2000);
  EXPECT_DOUBLE_EQ(robot.plan().front().energy_begin_j, 2500);
}

TEST_F(ExecutionTest, AFreeRobotParkedOffItsPlacePlansFromTheNearestOne) {
  RobotExecution robot = robot_at(b);
  const auto version = robot.plan_version();
  EXPECT_FALSE(robot.observe_idle_place(1000, b, 0.0));  // on its own place
  EXPECT_TRUE(robot.observe_idle_place(1000, c, 3.0));   // parked 3 m from c
  EXPECT_EQ(robot.location(), c);
  EXPECT_NE(robot.plan_version(), version);  // bids anew, from there
  EXPECT_EQ(robot.off_place(), 1500);  // 3 m at 2 m/s, back onto c
  EXPECT_FALSE(robot.observe_idle_place(1500, c, 3.2));  // as good as the same
  const ServiceRequest from_c = test::request(1, c, a, 1, 0, 1000000);
  EXPECT_EQ(robot.bid(1000, from_c).completion, robot_at(c).bid(1000, from_c).completion + 1500);
}

TEST_F(ExecutionTest, ARobotWithAPlanIgnoresWhereItsBodyStands) {
  RobotExecution robot = robot_at(dock1);
  win(robot, 0, test::request(1, a, b, 5, 0, 100));
  EXPECT_FALSE(robot.observe_idle_place(1000, c, 3.0));
  EXPECT_EQ(robot.location(), dock1);
}

TEST_F(ExecutionTest, ARobotWithAPlanIgnoresTheIdleBattery) {
  RobotExecution robot = robot_at(dock1);
  win(robot, 0, test::request(1, a, b, 5, 0, 100));
  EXPECT_FALSE(robot.observe_idle_battery(1000, 100));
  EXPECT_DOUBLE_EQ(robot.energy_j(), 10000);
  EXPECT_EQ(robot.status(), RobotStatus::busy);
}

}  // namespace
}  // namespace hmr
