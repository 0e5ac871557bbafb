#include "hmr/bid.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>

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
class RandomCase {
 public:
  explicit RandomCase(std::uint64_t seed) : rng_(seed) {}

  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  std::size_t index(std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_); }
  bool chance(double p) { return uniform(0, 1) < p; }

  DistanceTable world() {
    const std::size_t n = 3 + index(6);
    std::vector<std::string> names;
    std::vector<bool> docks;
    std::vector<std::pair<double, double>> xy;
    for (std::size_t i = 0; i < n; ++i) {
      names.push_back("P" + std::to_string(i));
      docks.push_back(i == 0 || chance(0.2));
      xy.push_back({uniform(0, 52), uniform(0, 25)});
    }
    std::vector<double> meters;
    for (auto [x1, y1] : xy)
      for (auto [x2, y2] : xy) meters.push_back(std::hypot(x1 - x2, y1 - y2));
    return DistanceTable(names, docks, meters);
  }

  RobotClass robot_class() {
    RobotClass c;
    c.name = "R";
    c.start_dock = "P0";
    c.speed_mps = uniform(0.5, 1.5);
    c.capacity_kg = uniform(10, 95);
    c.initial_energy_j = uniform(800, 7000);
    c.weight_kg = uniform(60, 90);
    c.robot_count = 1;
    c.type_mask = chance(0.9) ? 0b1 : 0b10;
    return c;
  }

  ServiceRequest random_request(RequestId id, const DistanceTable& map, Millis now, double capacity) {
    ServiceRequest r;
    r.id = id;
    r.pickup = static_cast<LocationId>(index(map.size()));
    r.dropoff = static_cast<LocationId>(index(map.size()));
    r.type = 0;
    r.demand_kg = uniform(0, capacity * 0.6);
    r.earliest = now + seconds_to_millis(chance(0.5) ? 0 : uniform(0, 120));
    r.deadline = r.earliest + seconds_to_millis(uniform(10, 400));
    r.constraint = chance(0.5) ? TimeConstraint::hard : TimeConstraint::soft;
    return r;
  }

  // A random order of the SRL's stops with every pickup before its drop-off.
  std::vector<Stop> random_sequence(const std::vector<ScheduledRequest>& srl) {
    std::vector<Stop> pending;
    for (std::size_t i = 0; i < srl.size(); ++i)
      pending.push_back({static_cast<std::uint16_t>(i), srl[i].picked_up ? StopKind::dropoff : StopKind::pickup});
    std::vector<Stop> out;
    while (!pending.empty()) {
      const std::size_t k = index(pending.size());
      out.push_back(pending[k]);
      if (pending[k].kind == StopKind::pickup)
        pending[k].kind = StopKind::dropoff;
      else
        pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(k));
    }
    return out;
  }

 private:
  std::mt19937_64 rng_;
};

TEST(Bid, FastPathAgreesWithFloydWarshallOnRandomCases) {
  constexpr int kCases = 12000;
  std::map<Infeasibility, int> outcomes;
  int with_detours = 0, timelines_compared = 0;
  for (int i = 0; i < kCases; ++i) {
    RandomCase rc(static_cast<std::uint64_t>(i) * 7919 + 17);
    const DistanceTable map = rc.world();
    const RobotClass cls = rc.robot_class();
    EnergyParams params;
    const EnergyModel energy(params);
    const PlanningOptions options{rc.chance(0.5) ? CapacityRule::whole_list : CapacityRule::on_board};
    const RobotPlanner planner(cls, 0.5, map, energy, options);
    const Millis now = seconds_to_millis(rc.uniform(0, 100));
    const RobotPlanState state{static_cast<LocationId>(rc.index(map.size())), now,
                               cls.initial_energy_j * rc.uniform(0.05, 1.0)};
    std::vector<ScheduledRequest> srl;
    const std::size_t listed = rc.index(6);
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
  }
  // The cases must exercise every kind of outcome, or agreement proves little.
  EXPECT_GT(outcomes[Infeasibility::none], kCases / 4);
  EXPECT_GT(outcomes[Infeasibility::deadline], 200);
  EXPECT_GT(outcomes[Infeasibility::energy], 100);
  EXPECT_GT(outcomes[Infeasibility::capacity], 100);
  EXPECT_GT(outcomes[Infeasibility::type], 100);
  EXPECT_GT(with_detours, 500);
  EXPECT_EQ(timelines_compared, kCases);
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
