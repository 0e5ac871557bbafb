#include "hmr/bid.hpp"

#include <gtest/gtest.h>

#include <array>
#include <map>

#include "random_case.hpp"
#include "test_support.hpp"

namespace hmr {
namespace {

using test::request;

TEST(Bid, BestInsertionByHand) {
  const DistanceTable map = test::line_world();
  const LocationId dock1 = map.find("Dock1"), a = map.find("A"), b = map.find("B"), c = map.find("C");
  const RobotClass cls = test::simple_class();
  const EnergyModel energy(test::simple_energy());
  const RobotPlanner planner(cls, 2.0 / 7.0, map, energy);
  const std::vector<ScheduledRequest> srl = {{request(1, a, c, 2, 0, 1000), false}};
  const std::vector<Stop> seq = stops_in_list_order(srl);
  // New request B → C: picking it up on the way (P1 P2 D2 D1) delivers it at 5 + 10 + 15 = 30 s.
  const ServiceRequest extra = request(2, b, c, 3, 0, 1000);
  for (auto method : {BidMethod::fast, BidMethod::stn_reference}) {
    const Bid bid = compute_bid(planner, {dock1, 0, 10000}, srl, seq, extra, {2, 5}, method);
    ASSERT_TRUE(bid.feasible());
    EXPECT_EQ(bid.robot, (RobotId{2, 5}));
    EXPECT_EQ(bid.pickup_position, 1u);
    EXPECT_EQ(bid.dropoff_position, 2u);  // ties with P1 P2 D1 D2; the earlier position wins
    EXPECT_EQ(bid.completion, 30000);
    EXPECT_EQ(bid.penalty, 0);
    EXPECT_EQ(bid.marginal_penalty, 0);
    EXPECT_DOUBLE_EQ(bid.efficiency, 2.0 / 7.0);
    // 10 m empty (200) + 20 m with 2 kg (104 + 208) + 30 m with 5 kg (110 + 330) + 0 m.
    EXPECT_DOUBLE_EQ(bid.used_energy_j, 952);
    EXPECT_DOUBLE_EQ(bid.remaining_energy_j, 10000 - 952);
  }
}

TEST(Bid, InfeasibleBidsSayWhy) {
  const DistanceTable map = test::line_world();
  const LocationId dock1 = map.find("Dock1"), a = map.find("A"), b = map.find("B");
  const RobotClass cls = test::simple_class();
  const EnergyModel energy(test::simple_energy());
  const RobotPlanner planner(cls, 1, map, energy);
  const RobotPlanState at_dock{dock1, 0, 10000};
  EXPECT_EQ(compute_bid(planner, at_dock, {}, {}, request(1, a, b, 1, 0, 100, TimeConstraint::soft, 5)).status,
            Infeasibility::type);
  EXPECT_EQ(compute_bid(planner, at_dock, {}, {}, request(1, a, b, 11, 0, 100)).status, Infeasibility::capacity);
  EXPECT_EQ(compute_bid(planner, at_dock, {}, {}, request(1, a, b, 1, 0, 14.9, TimeConstraint::hard)).status,
            Infeasibility::deadline);
  EXPECT_EQ(compute_bid(planner, {a, 0, 100}, {}, {}, request(1, a, b, 1, 0, 100)).status, Infeasibility::energy);
  const Bid soft = compute_bid(planner, at_dock, {}, {}, request(1, a, b, 1, 0, 14.9));
  EXPECT_TRUE(soft.feasible());
  EXPECT_EQ(soft.penalty, 100);  // 15 s − 14.9 s
}

TEST(Bid, MarginalPenaltyExcludesLatenessAlreadyThere) {
  const DistanceTable map = test::line_world();
  const LocationId dock1 = map.find("Dock1"), a = map.find("A"), b = map.find("B");
  const RobotClass cls = test::simple_class();
  const EnergyModel energy(test::simple_energy());
  const RobotPlanner planner(cls, 1, map, energy);
  const std::vector<ScheduledRequest> srl = {{request(1, a, b, 1, 0, 5), false}};  // due at 5 s, delivered at 15 s
  const Bid bid = compute_bid(planner, {dock1, 0, 10000}, srl, stops_in_list_order(srl), request(2, b, b, 1, 0, 100));
  ASSERT_TRUE(bid.feasible());
  EXPECT_EQ(bid.penalty, 10000);
  EXPECT_EQ(bid.marginal_penalty, 0);
}

// Random worlds, robots and schedules: the fast path must return exactly the reference bid.
TEST(Bid, FastPathAgreesWithFloydWarshallOnRandomCases) {
  constexpr int kCases = 12000;
  std::map<Infeasibility, int> outcomes;
  int with_detours = 0, timelines_compared = 0, appended_feasible = 0;
  for (int i = 0; i < kCases; ++i) {
    test::RandomCase rc(static_cast<std::uint64_t>(i) * 7919 + 17);
    const DistanceTable map = rc.world();
    const RobotClass cls = rc.robot_class();
    EnergyParams params;
    const EnergyModel energy(params);
    PlanningOptions options{.capacity = rc.chance(0.5) ? CapacityRule::whole_list : CapacityRule::on_board,
                            .energy_reserve = rc.chance(0.3) ? rc.uniform(0.0, 0.2) : 0.0};
    if (rc.chance(0.3)) {  // a travel model: a fixed part per leg, a pace, and a bound above them
      const LegTime expected{rc.uniform(0.0, 3.0), rc.uniform(0.5, 1.0)};
      const double spread = rc.chance(0.5) ? 1.0 : rc.uniform(1.0, 2.0);
      options.travel = {expected, {expected.fixed_s * spread, expected.pace / spread}};
      options.bound_sum = rc.chance(0.5) ? BoundSum::linear : BoundSum::quadrature;
      if (rc.chance(0.5)) options.charge_wait_bound = seconds_to_millis(rc.uniform(0.0, 300.0));
    }
    const RobotPlanner planner(cls, 0.5, map, energy, options);
    const Millis now = seconds_to_millis(rc.uniform(0, 100));
    const RobotPlanState state{static_cast<LocationId>(rc.index(map.size())), now,
                               cls.initial_energy_j * rc.uniform(0.05, 1.0)};
    std::vector<ScheduledRequest> srl;
    const std::size_t listed = rc.index(9);  // up to 8 requests: 16 stops
    for (std::size_t k = 0; k < listed; ++k)
      srl.push_back({rc.random_request(static_cast<RequestId>(k + 1), map, now - 60000, cls.capacity_kg / 3),
                     rc.chance(0.3)});
    const std::vector<Stop> seq = rc.random_sequence(srl);
    const ServiceRequest extra = rc.random_request(99, map, now, cls.capacity_kg);

    const Timeline current = planner.evaluate(state, srl, seq);
    ASSERT_EQ(current, planner.evaluate_stn(state, srl, seq)) << "case " << i;
    ++timelines_compared;
    for (const auto& s : current.stops) with_detours += s.charge_dock != kNoLocation;

    const Bid fast = compute_bid(planner, state, srl, seq, extra, {0, i}, BidMethod::fast);
    const Bid reference = compute_bid(planner, state, srl, seq, extra, {0, i}, BidMethod::stn_reference);
    ASSERT_EQ(fast, reference) << "case " << i << ": fast " << to_string(fast.status) << " penalty " << fast.penalty
                               << " at (" << fast.pickup_position << "," << fast.dropoff_position << "), reference "
                               << to_string(reference.status) << " penalty " << reference.penalty << " at ("
                               << reference.pickup_position << "," << reference.dropoff_position << ")";
    ++outcomes[fast.status];

    // Appending is one candidate of the same search: the same on both paths, and the pass over
    // the appended order itself.
    const Bid appended = compute_bid(planner, state, srl, seq, extra, {0, i}, BidMethod::fast, InsertionRule::append);
    ASSERT_EQ(appended,
              compute_bid(planner, state, srl, seq, extra, {0, i}, BidMethod::stn_reference, InsertionRule::append))
        << "case " << i;
    if (appended.feasible()) {
      ASSERT_EQ(appended.pickup_position, seq.size());
      ASSERT_EQ(appended.dropoff_position, seq.size() + 1);
      ASSERT_TRUE(fast.feasible());
      EXPECT_LE(fast.penalty, appended.penalty);  // the best insertion is never worse
      std::vector<ScheduledRequest> with_extra = srl;
      with_extra.push_back({extra, false});
      std::vector<Stop> appended_seq = seq;
      appended_seq.push_back({static_cast<std::uint16_t>(srl.size()), StopKind::pickup});
      appended_seq.push_back({static_cast<std::uint16_t>(srl.size()), StopKind::dropoff});
      const Timeline t = planner.evaluate(state, with_extra, appended_seq);
      ASSERT_TRUE(t.feasible());
      EXPECT_EQ(appended.penalty, t.total_penalty);
      EXPECT_EQ(appended.completion, t.stops.back().start);
      ++appended_feasible;
    }
  }
  EXPECT_GT(appended_feasible, kCases / 5);
  // The cases must exercise every kind of outcome, or agreement proves little.
  EXPECT_GT(outcomes[Infeasibility::none], kCases / 4);
  EXPECT_GT(outcomes[Infeasibility::deadline], 200);
  EXPECT_GT(outcomes[Infeasibility::energy], 100);
  EXPECT_GT(outcomes[Infeasibility::capacity], 100);
  EXPECT_GT(outcomes[Infeasibility::type], 100);
  EXPECT_GT(with_detours, 500);
  EXPECT_EQ(timelines_compared, kCases);
}

// Schedules grown the way robots grow them, by winning bids one after another: long, feasible
// and charge-heavy, which is where the fast path prunes most. Every step must agree.
TEST(Bid, FastPathAgreesOnGrownSchedules) {
  const DistanceTable map = test::hospital_corridor();
  int compared = 0, with_penalty = 0, with_charges = 0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    test::RandomCase rc(seed);
    RobotClass cls = rc.robot_class();
    if (seed % 2 == 0) {  // the paper's CL0: fast, heavy, small battery, so it charges often
      cls.speed_mps = 1.5;
      cls.weight_kg = 90;
      cls.capacity_kg = 60;
      cls.initial_energy_j = 4000;
    }
    cls.type_mask = 1;
    const EnergyModel energy{EnergyParams{}};
    const RobotPlanner planner(cls, 0.5, map, energy);
    const RobotPlanState state{map.docks()[rc.index(3)], 0, cls.initial_energy_j};
    std::vector<ScheduledRequest> srl;
    std::vector<Stop> seq;
    for (int k = 0; k < 24 && srl.size() < 10; ++k) {
      ServiceRequest r = rc.random_request(k + 1, map, 0, cls.capacity_kg / 5);
      if (seed % 2 == 0) r.constraint = rc.chance(0.25) ? TimeConstraint::hard : TimeConstraint::soft;
      const Bid fast = compute_bid(planner, state, srl, seq, r, {}, BidMethod::fast);
      ASSERT_EQ(fast, compute_bid(planner, state, srl, seq, r, {}, BidMethod::stn_reference))
          << "seed " << seed << " step " << k;
      ++compared;
      with_penalty += fast.feasible() && fast.penalty > 0;
      if (fast.feasible()) apply_bid(srl, seq, r, fast);
    }
    for (const auto& s : planner.evaluate(state, srl, seq).stops) with_charges += s.charge_dock != kNoLocation;
  }
  EXPECT_GT(compared, 2000);
  EXPECT_GT(with_penalty, 500);  // lateness and charging are what the bounds work on
  EXPECT_GT(with_charges, 150) << compared << " bids, " << with_penalty << " with penalty";
}

// Priorities weigh lateness in the penalty the search compares and bounds: the fast path must
// still return exactly the reference bid. Priorities are drawn from a generator of their own so
// that the cases are those of the test above.
TEST(Bid, FastPathAgreesWithFloydWarshallWithPriorities) {
  constexpr int kCases = 4000;
  int late = 0;
  for (int i = 0; i < kCases; ++i) {
    test::RandomCase rc(static_cast<std::uint64_t>(i) * 7919 + 17);
    test::RandomCase priorities(static_cast<std::uint64_t>(i) + 1);
    auto prioritised = [&](ServiceRequest r) {
      r.priority = std::array{Priority::routine, Priority::urgent, Priority::stat}[priorities.index(3)];
      return r;
    };
    const DistanceTable map = rc.world();
    const RobotClass cls = rc.robot_class();
    const EnergyModel energy{EnergyParams{}};
    const RobotPlanner planner(cls, 0.5, map, energy);
    const Millis now = seconds_to_millis(rc.uniform(0, 100));
    const RobotPlanState state{static_cast<LocationId>(rc.index(map.size())), now,
                               cls.initial_energy_j * rc.uniform(0.05, 1.0)};
    std::vector<ScheduledRequest> srl;
    const std::size_t listed = rc.index(9);
    for (std::size_t k = 0; k < listed; ++k)
      srl.push_back(
          {prioritised(rc.random_request(static_cast<RequestId>(k + 1), map, now - 60000, cls.capacity_kg / 3)),
           rc.chance(0.3)});
    const std::vector<Stop> seq = rc.random_sequence(srl);
    const ServiceRequest extra = prioritised(rc.random_request(99, map, now, cls.capacity_kg));
    ASSERT_EQ(planner.evaluate(state, srl, seq), planner.evaluate_stn(state, srl, seq)) << "case " << i;
    const Bid fast = compute_bid(planner, state, srl, seq, extra, {0, i}, BidMethod::fast);
    ASSERT_EQ(fast, compute_bid(planner, state, srl, seq, extra, {0, i}, BidMethod::stn_reference)) << "case " << i;
    late += fast.feasible() && fast.penalty > 0;
  }
  EXPECT_GT(late, kCases / 10);  // weighted lateness is what the bounds must get right
}

TEST(Bid, ApplyBidInsertsAtTheChosenPositions) {
  const DistanceTable map = test::line_world();
  std::vector<ScheduledRequest> srl = {{request(1, 1, 2, 1, 0, 100), false}};
  std::vector<Stop> seq = stops_in_list_order(srl);
  Bid bid;
  bid.status = Infeasibility::none;
  bid.pickup_position = 0;
  bid.dropoff_position = 3;
  apply_bid(srl, seq, request(2, 2, 3, 1, 0, 100), bid);
  ASSERT_EQ(srl.size(), 2u);
  EXPECT_EQ(seq, (std::vector<Stop>{{1, StopKind::pickup}, {0, StopKind::pickup}, {0, StopKind::dropoff},
                                    {1, StopKind::dropoff}}));
  bid.status = Infeasibility::deadline;
  EXPECT_THROW(apply_bid(srl, seq, request(3, 2, 3, 1, 0, 100), bid), std::invalid_argument);
}

}  // namespace
}  // namespace hmr
