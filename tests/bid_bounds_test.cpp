#include "hmr/bid_bounds.hpp"

#include <gtest/gtest.h>


#include "hmr/bid.hpp"
#include "hmr/map.hpp"
#include "random_case.hpp"
#include "test_support.hpp"

namespace hmr {
namespace {

using Cursor = RobotPlanner::Cursor;

// For every insertion (p, d) of a random case, the bounds taken where the fast search takes
// them must not exceed what the Floyd-Warshall reference finds for that insertion.
TEST(InsertionBounds, NeverExceedTheReference) {
  const Map hospital = Map::load(std::string(HMR_DATA_DIR) + "/maps/hospital.map");
  int checked = 0, tight = 0, charging_bounds = 0;
  for (std::uint64_t seed = 1; seed <= 500; ++seed) {
    test::RandomCase rc(seed);
    const DistanceTable map = seed % 3 == 0 ? rc.world() : seed % 3 == 1 ? test::hospital_corridor() : hospital.distances();
    RobotClass cls = rc.robot_class();
    cls.type_mask = 1;
    if (seed % 3 == 0) cls.initial_energy_j = 4000;  // charges often
    const EnergyModel energy{EnergyParams{}};
    PlanningOptions options{.energy_reserve = seed % 4 == 0 ? 0.1 : 0.0};
    if (seed % 5 == 0) options.travel = {{2.0, 0.7}, {3.0, 0.5}};  // a fixed part per leg keeps the bounds
    const RobotPlanner planner(cls, 0.5, map, energy, options);
    const RobotPlanState state{static_cast<LocationId>(rc.index(map.size())), 0,
                               cls.initial_energy_j * rc.uniform(0.3, 1.0)};
    std::vector<ScheduledRequest> srl;
    std::vector<Stop> seq;
    // Grow a schedule by winning bids, then check the bounds for one more request.
    for (int k = 0; k < 10; ++k) {
      const ServiceRequest r = rc.random_request(k + 1, map, 0, cls.capacity_kg / 6);
      const Bid bid = compute_bid(planner, state, srl, seq, r, {}, BidMethod::stn_reference);
      if (bid.feasible()) apply_bid(srl, seq, r, bid);
    }
    std::vector<ScheduledRequest> with_new = srl;
    with_new.push_back({rc.random_request(99, map, 0, cls.capacity_kg / 6), false});
    const ScheduledRequest& added = with_new.back();
    const std::size_t n = seq.size();
    const Cursor origin = planner.start(state, with_new);
    const InsertionBounds bounds(planner, with_new, seq, origin.load_kg);

    for (std::size_t p = 0; p <= n; ++p) {
      Cursor carrying = origin;
      for (std::size_t i = 0; i < p; ++i) planner.advance(carrying, with_new[seq[i].request], seq[i].kind);
      planner.advance(carrying, added, StopKind::pickup);
      const Millis completion_bound =
          carrying.time + planner.leg_time(carrying.location, added.request.dropoff) - bounds.rounding_slack();
      const Millis family_bound =
          bounds.remaining_penalty(carrying, p, penalty(completion_bound, added.request.deadline), kNever);
      for (std::size_t d = p + 1; d <= n + 1; ++d) {
        const Timeline truth = planner.evaluate_stn(state, with_new, with_insertion(seq, static_cast<std::uint16_t>(srl.size()), p, d));
        // The cursor after the new drop-off at d, as the fast search branches it.
        Cursor branch = carrying;
        for (std::size_t i = p; i + 1 < d; ++i) planner.advance(branch, with_new[seq[i].request], seq[i].kind);
        const Cursor before_dropoff = branch;
        planner.advance(branch, added, StopKind::dropoff);
        if (!truth.feasible()) continue;
        ++checked;
        const Millis completion = truth.stops[d].start;
        EXPECT_LE(family_bound, truth.total_penalty) << "seed " << seed << " p " << p << " d " << d;
        EXPECT_LE(completion_bound, completion) << "seed " << seed << " p " << p << " d " << d;
        const Millis step_completion = before_dropoff.time +
                                       planner.leg_time(before_dropoff.location, added.request.dropoff) -
                                       bounds.rounding_slack();
        EXPECT_LE(step_completion, completion);
        const Millis branch_bound = bounds.remaining_penalty(branch, d - 1, 0, kNever);
        EXPECT_LE(branch_bound, truth.total_penalty) << "seed " << seed << " p " << p << " d " << d;
        tight += branch_bound == truth.total_penalty && truth.total_penalty > 0;
        Cursor drained = branch;  // the same bound with no energy to spare must count charges
        drained.energy_j = 0;
        charging_bounds += bounds.remaining_penalty(drained, d - 1, 0, kNever) > branch_bound;
      }
    }
  }
  EXPECT_GT(checked, 12000);
  EXPECT_GT(tight, 500);  // the bound is often exact, so an off-by-one would show
  EXPECT_GT(charging_bounds, 1000);
}

TEST(InsertionBounds, RoundingSlackCoversADirectLegLongerThanItsChain) {
  // At 1 m/s: X→Y and Y→Z round to 1000 ms each, X→Z to 2001 ms. A bound built on the direct
  // leg X→Z would claim 1 ms more than going through Y really takes.
  const DistanceTable map = test::corridor({{"Dock", 0}, {"X", 10}, {"Y", 11.0004}, {"Z", 12.0008}}, {"Dock"});
  RobotClass cls = test::simple_class();
  cls.speed_mps = 1.0;
  const EnergyModel energy(test::simple_energy());
  const RobotPlanner planner(cls, 1, map, energy);
  const LocationId x = 1, y = 2, z = 3;
  ASSERT_EQ(planner.leg_time(x, y) + planner.leg_time(y, z) + 1, planner.leg_time(x, z));
  // Old schedule: a request picked up already, due at Z by 1.5 s. New request: X → Y.
  std::vector<ScheduledRequest> srl = {{test::request(1, x, z, 1, 0, 1.5), true},
                                       {test::request(2, x, y, 1, 0, 100), false}};
  const std::vector<Stop> seq = {{0, StopKind::dropoff}};
  const InsertionBounds bounds(planner, srl, seq, 1);
  RobotPlanner::Cursor c = planner.start({x, 0, 10000}, srl);
  planner.advance(c, srl[1], StopKind::pickup);  // at X, nothing delivered yet
  const Timeline truth = planner.evaluate_stn({x, 0, 10000}, srl, with_insertion(seq, 1, 0, 1));
  ASSERT_TRUE(truth.feasible());
  ASSERT_EQ(truth.total_penalty, 500);  // Z reached at 2.000 s via Y
  EXPECT_LE(bounds.remaining_penalty(c, 0, 0, kNever), truth.total_penalty);
}

TEST(InsertionBounds, SummingStopsOncePastEnough) {
  const DistanceTable map = test::line_world();
  const RobotClass cls = test::simple_class();
  const EnergyModel energy(test::simple_energy());
  const RobotPlanner planner(cls, 1, map, energy);
  // Two requests due at 1 s, delivered at 15 s and 25 s: 14 s and 24 s late.
  const std::vector<ScheduledRequest> srl = {{test::request(1, 1, 2, 1, 0, 1), false},
                                             {test::request(2, 2, 1, 1, 0, 1), false}};
  const std::vector<Stop> seq = {{0, StopKind::pickup}, {0, StopKind::dropoff}, {1, StopKind::pickup},
                                 {1, StopKind::dropoff}};
  const InsertionBounds bounds(planner, srl, seq, 0);
  const Cursor origin = planner.start({0, 0, 10000}, srl);
  const Millis full = bounds.remaining_penalty(origin, 0, 0, kNever);
  EXPECT_EQ(full, planner.evaluate({0, 0, 10000}, srl, seq).total_penalty - 2 * bounds.rounding_slack());
  EXPECT_LT(bounds.remaining_penalty(origin, 0, 0, 1000), full);  // stopped after the first term
  EXPECT_GT(bounds.remaining_penalty(origin, 0, 0, 1000), 1000);
}

}  // namespace
}  // namespace hmr
