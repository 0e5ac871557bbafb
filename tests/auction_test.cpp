#include "hmr/auction.hpp"

#include <gtest/gtest.h>

#include <set>

#include "hmr/bid.hpp"
#include "test_support.hpp"

namespace hmr {
namespace {

Fleet paper_fleet(std::vector<int> counts) {
  Fleet f;
  f.types = {{"T1", ""}};
  for (std::size_t c = 0; c < counts.size(); ++c) {
    RobotClass rc;
    rc.name = "CL" + std::to_string(c);
    rc.robot_count = counts[c];
    rc.type_mask = 1;
    f.classes.push_back(rc);
  }
  return f;
}

Bid feasible(RobotId id, Millis penalty, double eta, double remaining) {
  Bid b;
  b.robot = id;
  b.status = Infeasibility::none;
  b.penalty = penalty;
  b.marginal_penalty = penalty;
  b.efficiency = eta;
  b.remaining_energy_j = remaining;
  return b;
}

TEST(Auctioneer, PaperWorkedExample) {
  // j = 1, m = 4, |R1| = 20: 1 mod 4 = 1, ⌊1/4⌋ mod 20 = 0 → R1^0.
  EXPECT_EQ(auctioneer(1, paper_fleet({20, 20, 20, 20})), (RobotId{1, 0}));
}

TEST(Auctioneer, RoundRobinOverClassesThenRobots) {
  const Fleet f = paper_fleet({13, 20, 22, 25});
  EXPECT_EQ(auctioneer(0, f), (RobotId{0, 0}));
  EXPECT_EQ(auctioneer(4, f), (RobotId{0, 1}));
  EXPECT_EQ(auctioneer(7, f), (RobotId{3, 1}));
  EXPECT_EQ(auctioneer(4 * 13, f), (RobotId{0, 0}));   // class 0 wraps after 13 rounds
  EXPECT_EQ(auctioneer(4 * 13 + 1, f), (RobotId{1, 13}));
  // Over many requests every robot gets to be auctioneer.
  std::set<RobotId> seen;
  for (RequestId j = 0; j < 4 * 25; ++j) seen.insert(auctioneer(j, f));
  EXPECT_EQ(seen.size(), 80u);
  EXPECT_THROW(auctioneer(-1, f), std::invalid_argument);
}

TEST(Auctioneer, SuccessionStartsWithTheDesignatedAndCoversEveryone) {
  const Fleet f = paper_fleet({3, 2});
  const auto order = auctioneer_succession(3, f);  // 3 mod 2 = 1, ⌊3/2⌋ mod 2 = 1 → R1_1
  EXPECT_EQ(order, (std::vector<RobotId>{{1, 1}, {1, 0}, {0, 1}, {0, 2}, {0, 0}}));
}

TEST(Winner, LexicographicOrderOfAlgorithmFour) {
  // Lower penalty first, whatever else.
  EXPECT_TRUE(outbids(feasible({3, 0}, 10, 1.0, 9000), feasible({0, 0}, 11, 0.1, 1)));
  // Equal penalty: lower η.
  EXPECT_TRUE(outbids(feasible({3, 0}, 10, 2.0 / 7, 9000), feasible({0, 0}, 10, 1.0, 1)));
  // Equal penalty and η: lower remaining energy.
  EXPECT_TRUE(outbids(feasible({3, 5}, 10, 0.5, 100), feasible({3, 1}, 10, 0.5, 200)));
  // All equal: the lower robot id, so every agent picks the same.
  EXPECT_TRUE(outbids(feasible({1, 2}, 10, 0.5, 100), feasible({1, 3}, 10, 0.5, 100)));
  EXPECT_FALSE(outbids(feasible({1, 3}, 10, 0.5, 100), feasible({1, 3}, 10, 0.5, 100)));  // strict
  // Any feasible bid beats an infinite one.
  Bid infinite;
  infinite.robot = {0, 0};
  EXPECT_TRUE(outbids(feasible({3, 3}, 1000000, 1, 1), infinite));
  EXPECT_FALSE(outbids(infinite, feasible({3, 3}, 1000000, 1, 1)));
}

TEST(Winner, MarginalRuleComparesWhatTheRequestAdds) {
  Bid late_robot = feasible({0, 0}, 50000, 1, 1);
  late_robot.marginal_penalty = 0;  // was already late by 50 s without this request
  const Bid fresh = feasible({0, 1}, 2000, 1, 1);
  EXPECT_FALSE(outbids(late_robot, fresh, {PenaltyBasis::total}));
  EXPECT_TRUE(outbids(late_robot, fresh, {PenaltyBasis::marginal}));
}

TEST(Winner, SelectsBestOrRejects) {
  std::vector<Bid> bids(3);
  bids[0].robot = {0, 0};
  bids[1].robot = {0, 1};
  bids[2].robot = {1, 0};
  EXPECT_FALSE(select_winner(bids).has_value());  // all infinite: reject (algorithm 1)
  bids[1] = feasible({0, 1}, 5, 1, 10);
  bids[2] = feasible({1, 0}, 5, 0.5, 10);
  EXPECT_EQ(select_winner(bids), 2u);
}

// Priorities in algorithm 4 (docs/model.md, "Priorities"). Robot 1 stands at A holding a
// routine request A → R due when it gets there (15 s); robot 2 is free at the dock. A new request
// A → L due at 10 s: robot 1 makes it on time only by serving it first, its own request then 20 s
// late; robot 2 delivers it 15 s late. Routine, the lower total penalty is robot 2's (15 < 20 s):
// the new request is late. Stat, being late costs it tenfold (150 s) and robot 1 wins, putting
// it first: the stat request takes the on-time slot and the routine one waits.
TEST(Auction, AStatRequestTakesTheOnTimeSlotFromARoutineOne) {
  const DistanceTable map = test::corridor({{"Dock1", 0}, {"L", 10}, {"A", 30}, {"R", 60}}, {"Dock1"});
  const LocationId dock = map.find("Dock1"), l = map.find("L"), a = map.find("A"), r = map.find("R");
  const RobotClass cls = test::simple_class();  // 2 m/s
  const EnergyModel energy(test::simple_energy());
  const RobotPlanner planner(cls, 1.0, map, energy);
  const std::vector<ScheduledRequest> held = {{test::request(1, a, r, 1, 0, 15), false}};
  const std::vector<Stop> held_order = stops_in_list_order(held);

  auto award = [&](Priority priority) {
    ServiceRequest fresh = test::request(2, a, l, 1, 0, 10);
    fresh.priority = priority;
    const std::vector<Bid> bids = {compute_bid(planner, {a, 0, 10000}, held, held_order, fresh, {0, 1}),
                                   compute_bid(planner, {dock, 0, 10000}, {}, {}, fresh, {0, 2})};
    const std::optional<std::size_t> winner = select_winner(bids);
    EXPECT_TRUE(winner.has_value());
    return bids.at(winner.value_or(0));
  };

  const Bid routine = award(Priority::routine);
  EXPECT_EQ(routine.robot, (RobotId{0, 2}));
  EXPECT_EQ(routine.penalty, 15000);
  EXPECT_EQ(routine.completion, 25000);  // 15 s late

  const Bid stat = award(Priority::stat);
  EXPECT_EQ(stat.robot, (RobotId{0, 1}));
  EXPECT_EQ(stat.completion, 10000);  // on time
  EXPECT_EQ(stat.penalty, 20000);     // the routine request, 20 s late, at weight 1
  EXPECT_EQ(stat.pickup_position, 0u);
}

}  // namespace
}  // namespace hmr
