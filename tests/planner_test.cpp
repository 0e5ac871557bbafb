#include "hmr/planner.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"

namespace hmr {
namespace {

using test::request;

class PlannerTest : public ::testing::Test {
 protected:
  DistanceTable map = test::line_world();
  LocationId dock1 = map.find("Dock1"), a = map.find("A"), b = map.find("B"), c = map.find("C");
  RobotClass cls = test::simple_class();
  EnergyModel energy{test::simple_energy()};

  Timeline both(const RobotPlanner& planner, const RobotPlanState& s, const std::vector<ScheduledRequest>& srl,
                const std::vector<Stop>& seq) {
    const Timeline fast = planner.evaluate(s, srl, seq);
    const Timeline reference = planner.evaluate_stn(s, srl, seq);
    EXPECT_EQ(fast, reference) << "forward pass and Floyd-Warshall disagree";
    return fast;
  }
};

TEST_F(PlannerTest, OneRequestTimelineByHand) {
  const RobotPlanner planner(cls, 1.0, map, energy);
  const std::vector<ScheduledRequest> srl = {{request(1, a, b, 5, 0, 100), false}};
  const Timeline t = both(planner, {dock1, 0, 10000}, srl, stops_in_list_order(srl));
  ASSERT_TRUE(t.feasible());
  ASSERT_EQ(t.stops.size(), 2u);
  EXPECT_EQ(t.stops[0].arrival, 5000);  // 10 m at 2 m/s
  EXPECT_EQ(t.stops[0].start, 5000);
  EXPECT_DOUBLE_EQ(t.stops[0].energy_j, 10000 - 200);  // ½·50·4 + 0.2·50·10
  EXPECT_DOUBLE_EQ(t.stops[0].load_kg, 5);
  EXPECT_EQ(t.stops[1].arrival, 15000);
  EXPECT_DOUBLE_EQ(t.stops[1].energy_j, 10000 - 200 - 330);  // ½·55·4 + 0.2·55·20
  EXPECT_DOUBLE_EQ(t.stops[1].load_kg, 0);
  EXPECT_EQ(t.total_penalty, 0);
  EXPECT_DOUBLE_EQ(t.used_energy_j, 530);
  EXPECT_DOUBLE_EQ(t.final_energy_j, 9470);
}

TEST_F(PlannerTest, WaitsForEarliestPickupAndChargesSoftLateness) {
  const RobotPlanner planner(cls, 1.0, map, energy);
  const std::vector<ScheduledRequest> srl = {{request(1, a, b, 5, 20, 25), false}};
  const Timeline t = both(planner, {dock1, 0, 10000}, srl, stops_in_list_order(srl));
  ASSERT_TRUE(t.feasible());
  EXPECT_EQ(t.stops[0].arrival, 5000);
  EXPECT_EQ(t.stops[0].start, 20000);
  EXPECT_EQ(t.stops[1].arrival, 30000);
  EXPECT_EQ(t.total_penalty, 5000);  // delivered at 30 s, due at 25 s
}

TEST_F(PlannerTest, HardDeadlineThatCannotBeMetIsInfeasible) {
  const RobotPlanner planner(cls, 1.0, map, energy);
  const std::vector<ScheduledRequest> srl = {{request(1, a, b, 5, 20, 29.999, TimeConstraint::hard), false}};
  EXPECT_EQ(both(planner, {dock1, 0, 10000}, srl, stops_in_list_order(srl)).status, Infeasibility::deadline);
  const std::vector<ScheduledRequest> on_time = {{request(1, a, b, 5, 20, 30, TimeConstraint::hard), false}};
  EXPECT_TRUE(both(planner, {dock1, 0, 10000}, on_time, stops_in_list_order(on_time)).feasible());
}

TEST_F(PlannerTest, CapacityWholeListVersusOnBoard) {
  const std::vector<ScheduledRequest> srl = {{request(1, a, b, 6, 0, 100), false}, {request(2, b, c, 6, 0, 100), false}};
  const std::vector<Stop> sequential = stops_in_list_order(srl);  // P1 D1 P2 D2: never 12 kg aboard
  const std::vector<Stop> together = {{0, StopKind::pickup}, {1, StopKind::pickup}, {0, StopKind::dropoff},
                                      {1, StopKind::dropoff}};
  const RobotPlanner whole(cls, 1.0, map, energy, {.capacity = CapacityRule::whole_list});
  EXPECT_EQ(both(whole, {dock1, 0, 10000}, srl, sequential).status, Infeasibility::capacity);  // eq. 7: 12 > 10
  const RobotPlanner on_board(cls, 1.0, map, energy, {.capacity = CapacityRule::on_board});
  EXPECT_TRUE(both(on_board, {dock1, 0, 10000}, srl, sequential).feasible());
  EXPECT_EQ(both(on_board, {dock1, 0, 10000}, srl, together).status, Infeasibility::capacity);
}

TEST_F(PlannerTest, ChargingDetourMakesARequestFeasible) {
  const RobotPlanner planner(cls, 1.0, map, energy);
  // At A with 400 J: driving A → C costs 600 J. Via Dock1 (10 m back, 200 J), charge 300 s to
  // full, then 60 m to C (700 J): arrives at 5 + 300 + 30 = 335 s with 9300 J.
  const std::vector<ScheduledRequest> srl = {{request(1, a, c, 0, 0, 335, TimeConstraint::hard), false}};
  const Timeline t = both(planner, {a, 0, 400}, srl, stops_in_list_order(srl));
  ASSERT_TRUE(t.feasible()) << to_string(t.status);
  EXPECT_EQ(t.stops[0].charge_dock, kNoLocation);
  EXPECT_EQ(t.stops[1].charge_dock, dock1);
  EXPECT_EQ(t.stops[1].charge_start, 5000);
  EXPECT_EQ(t.stops[1].charge_end, 305000);
  EXPECT_EQ(t.stops[1].arrival, 335000);
  EXPECT_DOUBLE_EQ(t.stops[1].energy_j, 9300);
  EXPECT_DOUBLE_EQ(t.used_energy_j, 200 + 700);

  // One millisecond less and the detour no longer fits the hard deadline.
  const std::vector<ScheduledRequest> tight = {{request(1, a, c, 0, 0, 334.999, TimeConstraint::hard), false}};
  EXPECT_EQ(both(planner, {a, 0, 400}, tight, stops_in_list_order(tight)).status, Infeasibility::deadline);
  // With too little energy to reach any dock, nothing is possible.
  EXPECT_EQ(both(planner, {a, 0, 150}, srl, stops_in_list_order(srl)).status, Infeasibility::energy);
}

TEST_F(PlannerTest, KeepsTheMinimumEnergyToReachADockAtEveryStop) {
  const RobotPlanner planner(cls, 1.0, map, energy);
  // From Dock1 with 1000 J, C costs 700 J and leaves 300 J; Dock2 is 40 m from C and needs
  // 500 J: the robot must charge first (at Dock1, where it is) although it could reach C.
  const std::vector<ScheduledRequest> srl = {{request(1, c, c, 0, 0, 1000), false}};
  const Timeline t = both(planner, {dock1, 0, 1000}, srl, stops_in_list_order(srl));
  ASSERT_TRUE(t.feasible());
  EXPECT_EQ(t.stops[0].charge_dock, dock1);
  EXPECT_EQ(t.stops[0].arrival, 330000);
}

TEST_F(PlannerTest, AnEnergyReserveIsKeptBeyondTheMinimumEnergy) {
  // From Dock1 with 1000 J of a 2000 J battery, B (30 m) costs 400 J and leaves 600 J, where ME
  // at B is 400 J (30 m back to Dock1). A reserve of 15 % (300 J) more is not there: the robot
  // charges first.
  const std::vector<ScheduledRequest> srl = {{request(1, b, b, 0, 0, 1000), false}};
  const RobotClass small = test::simple_class(2000);
  const RobotPlanner plain(small, 1.0, map, energy);
  const Timeline direct = both(plain, {dock1, 0, 1000}, srl, stops_in_list_order(srl));
  ASSERT_TRUE(direct.feasible());
  EXPECT_EQ(direct.stops[0].charge_dock, kNoLocation);
  const RobotPlanner careful(small, 1.0, map, energy, {.energy_reserve = 0.15});
  const Timeline charged = both(careful, {dock1, 0, 1000}, srl, stops_in_list_order(srl));
  ASSERT_TRUE(charged.feasible());
  EXPECT_EQ(charged.stops[0].charge_dock, dock1);
  EXPECT_THROW(RobotPlanner(small, 1.0, map, energy, {.energy_reserve = 1.0}), std::invalid_argument);
}

TEST_F(PlannerTest, AHardDeadlineMarginMovesOnlyTheHardCheck) {
  // Delivered at 30 s (pickup waits for 20 s, then 10 s to B).
  const RobotPlanner margin(cls, 1.0, map, energy, {.hard_deadline_margin = 5000});
  const std::vector<ScheduledRequest> tight = {{request(1, a, b, 5, 20, 34.999, TimeConstraint::hard), false}};
  EXPECT_EQ(both(margin, {dock1, 0, 10000}, tight, stops_in_list_order(tight)).status, Infeasibility::deadline);
  const std::vector<ScheduledRequest> room = {{request(1, a, b, 5, 20, 35, TimeConstraint::hard), false}};
  EXPECT_TRUE(both(margin, {dock1, 0, 10000}, room, stops_in_list_order(room)).feasible());
  // A soft request's penalty still counts from its deadline.
  const std::vector<ScheduledRequest> soft = {{request(1, a, b, 5, 20, 25), false}};
  EXPECT_EQ(both(margin, {dock1, 0, 10000}, soft, stops_in_list_order(soft)).total_penalty, 5000);
  EXPECT_THROW(RobotPlanner(cls, 1.0, map, energy, {.hard_deadline_margin = -1}), std::invalid_argument);
}

TEST_F(PlannerTest, ATravelModelLengthensEveryLeg) {
  const std::vector<ScheduledRequest> srl = {{request(1, a, b, 5, 0, 100), false}};
  const RobotPlanner slow(cls, 1.0, map, energy, {.travel = {{1.5, 0.8}, {1.5, 0.8}}});
  const Timeline t = both(slow, {dock1, 0, 10000}, srl, stops_in_list_order(srl));
  ASSERT_TRUE(t.feasible());
  EXPECT_EQ(t.stops[0].arrival, 7750);   // 1.5 s + 10 m at 0.8 × 2 m/s
  EXPECT_EQ(t.stops[1].arrival, 21750);  // and 1.5 s + 20 m more
  EXPECT_DOUBLE_EQ(t.used_energy_j, 530);  // the energy is the same
  EXPECT_EQ(slow.leg_time(a, a), 0);       // staying put takes no time
  EXPECT_THROW(RobotPlanner(cls, 1.0, map, energy, {.travel = {{0.0, 0.0}, {0.0, 0.0}}}), std::invalid_argument);
  EXPECT_THROW(RobotPlanner(cls, 1.0, map, energy, {.travel = {{-1.0, 1.0}, {0.0, 1.0}}}), std::invalid_argument);
}

TEST_F(PlannerTest, LeavingADockTakesItsExitTimeMore) {
  const RobotPlanner planner(cls, 1.0, map, energy, {.travel = {{0.0, 1.0, 3.0}, {0.0, 1.0, 3.0}}});
  EXPECT_EQ(planner.leg_time(dock1, a), 5000 + 3000);  // 10 m at 2 m/s, out of the dock
  EXPECT_EQ(planner.leg_time(a, dock1), 5000);
  EXPECT_EQ(planner.leg_time(a, b), 10000);
}

TEST_F(PlannerTest, HardDeadlinesHoldAtTheBoundWhileTimesAndPenaltiesAreExpected) {
  // Expected: 10 m to A in 5 s, 20 m to B in 10 s. Bound: twice as long, 15 s and 30 s.
  const RobotPlanner planner(cls, 1.0, map, energy, {.travel = {{0.0, 1.0}, {0.0, 0.5}}});
  const auto deliver_by = [&](double deadline_s, TimeConstraint constraint) {
    const std::vector<ScheduledRequest> srl = {{request(1, a, b, 5, 0, deadline_s, constraint), false}};
    return both(planner, {dock1, 0, 10000}, srl, stops_in_list_order(srl));
  };
  EXPECT_EQ(deliver_by(29.999, TimeConstraint::hard).status, Infeasibility::deadline);  // bound arrival 30 s
  const Timeline hard = deliver_by(30, TimeConstraint::hard);
  ASSERT_TRUE(hard.feasible());
  EXPECT_EQ(hard.stops[1].arrival, 15000);  // planned at the expected time
  // A soft request's penalty counts from the expected arrival.
  EXPECT_EQ(deliver_by(12, TimeConstraint::soft).total_penalty, 3000);
}

TEST_F(PlannerTest, LatenessWeighsByPriority) {
  // Dock1 → A → B delivers at 15 s; due at 12 s, 3 s late: 3 s routine, 9 s urgent, 30 s stat.
  const RobotPlanner planner(cls, 1.0, map, energy);
  for (auto [priority, weighted_ms] : {std::pair{Priority::routine, 3000}, {Priority::urgent, 9000}, {Priority::stat, 30000}}) {
    std::vector<ScheduledRequest> srl = {{request(1, a, b, 5, 0, 12), false}};
    srl[0].request.priority = priority;
    const Timeline t = both(planner, {dock1, 0, 10000}, srl, stops_in_list_order(srl));
    EXPECT_EQ(t.total_penalty, weighted_ms) << to_string(priority);
    EXPECT_EQ(t.stops[1].start, 15000) << "the times do not depend on it";
  }
}

TEST_F(PlannerTest, AWaitAtAPickupAbsorbsTheBound) {
  // The pickup at A opens at 20 s: arriving at 5 s expected or 10 s at the bound, the robot
  // waits either way, so from A the bound counts from 20 s: 20 s more to B, due by 40 s.
  const RobotPlanner planner(cls, 1.0, map, energy, {.travel = {{0.0, 1.0}, {0.0, 0.5}}});
  const std::vector<ScheduledRequest> srl = {{request(1, a, b, 5, 20, 40, TimeConstraint::hard), false}};
  EXPECT_TRUE(both(planner, {dock1, 0, 10000}, srl, stops_in_list_order(srl)).feasible());
  const std::vector<ScheduledRequest> late = {{request(1, a, b, 5, 20, 39.999, TimeConstraint::hard), false}};
  EXPECT_EQ(both(planner, {dock1, 0, 10000}, late, stops_in_list_order(late)).status, Infeasibility::deadline);
}

TEST_F(PlannerTest, BoundsOfConsecutiveLegsAddUpInQuadrature) {
  // Expected 5 s to A and 10 s to B; bounds 10 s and 20 s: excesses of 5 s and 10 s. Every leg at
  // its bound at once, B is reached by 30 s; in quadrature by 15 + sqrt(5² + 10²) = 26.180 s.
  const auto deliver_by = [&](BoundSum sum, double earliest_s, double deadline_s) {
    const RobotPlanner planner(cls, 1.0, map, energy, {.travel = {{0.0, 1.0}, {0.0, 0.5}}, .bound_sum = sum});
    const std::vector<ScheduledRequest> srl = {{request(1, a, b, 5, earliest_s, deadline_s, TimeConstraint::hard), false}};
    return both(planner, {dock1, 0, 10000}, srl, stops_in_list_order(srl));
  };
  EXPECT_EQ(deliver_by(BoundSum::linear, 0, 29.999).status, Infeasibility::deadline);
  EXPECT_TRUE(deliver_by(BoundSum::quadrature, 0, 26.180).feasible());
  EXPECT_EQ(deliver_by(BoundSum::quadrature, 0, 26.179).status, Infeasibility::deadline);
  const Timeline t = deliver_by(BoundSum::quadrature, 0, 26.180);
  EXPECT_EQ(t.stops[1].arrival, 15000) << "planned at the expected times all the same";
  // A wait at A (opening at 7 s) absorbs 2 of the 5 s: 3 s carried, then sqrt(3² + 10²) =
  // 10.440 s past B's expected 17 s.
  EXPECT_TRUE(deliver_by(BoundSum::quadrature, 7, 27.440).feasible());
  EXPECT_EQ(deliver_by(BoundSum::quadrature, 7, 27.439).status, Infeasibility::deadline);
  EXPECT_EQ(combined_excess(BoundSum::quadrature, 3000, 4000), 5000);
  EXPECT_EQ(combined_excess(BoundSum::linear, 3000, 4000), 7000);
}

TEST_F(PlannerTest, AHardDeadlineAfterAChargeHoldsWithTheWaitForASlot) {
  // ChargingDetourMakesARequestFeasible's leg: at C at 335 s via a charge at Dock1. A charge that
  // may wait a minute for a slot needs a minute more before a hard deadline.
  const RobotPlanner queued(cls, 1.0, map, energy, {.charge_wait_bound = 60000});
  const auto deliver_by = [&](double deadline_s) {
    const std::vector<ScheduledRequest> srl = {{request(1, a, c, 0, 0, deadline_s, TimeConstraint::hard), false}};
    return both(queued, {a, 0, 400}, srl, stops_in_list_order(srl));
  };
  EXPECT_EQ(deliver_by(394.999).status, Infeasibility::deadline);
  const Timeline t = deliver_by(395);
  ASSERT_TRUE(t.feasible());
  EXPECT_EQ(t.stops[1].charge_dock, dock1);
  EXPECT_EQ(t.stops[1].arrival, 335000) << "planned to charge on arrival all the same";
  EXPECT_THROW(RobotPlanner(cls, 1.0, map, energy, {.charge_wait_bound = -1}), std::invalid_argument);
}

TEST_F(PlannerTest, OnBoardLoadCountsFromTheStart) {
  const RobotPlanner planner(cls, 1.0, map, energy);
  std::vector<ScheduledRequest> srl = {{request(1, a, b, 10, 0, 100), true}};  // already picked up
  const Timeline t = both(planner, {a, 0, 10000}, srl, stops_in_list_order(srl));
  ASSERT_EQ(t.stops.size(), 1u);
  EXPECT_DOUBLE_EQ(t.stops[0].energy_j, 10000 - (0.5 * 60 * 4 + 0.2 * 60 * 20));
}

}  // namespace
}  // namespace hmr
