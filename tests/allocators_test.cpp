#include "hmr/eval/allocators.hpp"

#include <gtest/gtest.h>

#include <map>
#include <stdexcept>

#include "hmr/eval/allocation_policies.hpp"
#include "hmr/eval/scenario.hpp"
#include "hmr/map.hpp"
#include "simulation_support.hpp"
#include "test_support.hpp"

namespace hmr {
namespace {

using Kind = ExecutionEvent::Kind;
using State = RequestOutcome::State;

// Per robot, the pickups and deliveries it made, in order: (request, picked up?).
std::map<RobotId, std::vector<std::pair<RequestId, bool>>> stops_by_robot(const SimulationResult& r) {
  std::map<RobotId, std::vector<std::pair<RequestId, bool>>> out;
  for (const RobotEvent& e : r.events)
    if (e.event.kind == Kind::picked_up || e.event.kind == Kind::delivered)
      out[e.robot].emplace_back(e.event.request, e.event.kind == Kind::picked_up);
  return out;
}

// One request after another: each pickup is followed by that request's own delivery.
bool serves_one_at_a_time(const std::vector<std::pair<RequestId, bool>>& stops) {
  for (std::size_t i = 0; i < stops.size(); i += 2)
    if (!stops[i].second || i + 1 == stops.size() || stops[i + 1] != std::pair{stops[i].first, false}) return false;
  return true;
}

// A robot picks its requests up in the order it was given them.
bool serves_in_award_order(const SimulationResult& r, RobotId robot,
                           const std::vector<std::pair<RequestId, bool>>& stops) {
  std::vector<RequestId> awarded, picked;
  for (const RequestOutcome& o : r.outcomes)  // in request order, which is award order
    if (o.state == State::completed && o.robot == robot) awarded.push_back(o.id);
  for (const auto& [id, pickup] : stops)
    if (pickup) picked.push_back(id);
  return awarded == picked;
}

class AllocatorsTest : public ::testing::Test {
 protected:
  Fleet fleet = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  DistanceTable map = test::hospital_corridor();

  std::vector<ServiceRequest> stream(std::size_t n, std::uint64_t seed, DeadlineConfig config = DeadlineConfig::mixed) {
    return test::generated_requests(fleet, map, n, config, seed);
  }
};

TEST_F(AllocatorsTest, NamesInTheRunnersOrder) {
  EXPECT_EQ(allocator_names(), (std::vector<std::string>{"hmr-odta", "hmr-odta+", "eepi", "ga-mr", "greedy-nearest", "offline"}));
  EXPECT_TRUE(is_allocator("ga-mr"));
  EXPECT_FALSE(is_allocator("GA-MR"));
  EXPECT_THROW(simulate("random", fleet, map, stream(5, 1)), std::invalid_argument);
}

TEST_F(AllocatorsTest, HmrOdtaIsTheFleetSimulatorsAuction) {
  const auto requests = stream(80, 4);
  const SimulationResult a = simulate("hmr-odta", fleet, map, requests);
  const SimulationResult b = FleetSimulator(fleet, map).run(requests);
  ASSERT_EQ(a.events.size(), b.events.size());
  for (std::size_t i = 0; i < a.events.size(); ++i) EXPECT_EQ(a.events[i].event, b.events[i].event);
  EXPECT_EQ(a.total_penalty, b.total_penalty);
}

TEST_F(AllocatorsTest, EveryAllocatorKeepsTheInvariantsAndIsDeterministic) {
  for (const CapacityRule rule : {CapacityRule::whole_list, CapacityRule::on_board}) {
    SimulationOptions options;
    options.planning.capacity = rule;
    options.seed = 9;
    for (const std::uint64_t seed : {7u, 8u}) {
      const auto requests = stream(120, seed);
      for (const std::string& name : allocator_names()) {
        SCOPED_TRACE(name + " on stream " + std::to_string(seed));
        const SimulationResult r = simulate(name, fleet, map, requests, options);
        test::check_invariants(fleet, requests, r);
        EXPECT_GT(r.completed, requests.size() / 2);
        const SimulationResult again = simulate(name, fleet, map, requests, options);
        ASSERT_EQ(again.events.size(), r.events.size());
        for (std::size_t i = 0; i < r.events.size(); ++i) {
          EXPECT_EQ(again.events[i].robot, r.events[i].robot);
          EXPECT_EQ(again.events[i].event, r.events[i].event);
        }
      }
    }
  }
}

// The baselines append: a robot's earlier requests keep their order (EEPI never reschedules) and
// each is delivered before the next is picked up (GA-MR, greedy). HMR-ODTA, which inserts
// anywhere, does interleave on the same stream: the checks can fail.
TEST_F(AllocatorsTest, BaselinesServeRequestsOneAfterAnotherInAwardOrder) {
  const auto requests = stream(200, 5, DeadlineConfig::five_to_ten_e);
  for (const std::string name : {"eepi", "ga-mr", "greedy-nearest"}) {
    SCOPED_TRACE(name);
    const SimulationResult r = simulate(name, fleet, map, requests);
    for (const auto& [robot, stops] : stops_by_robot(r)) {
      EXPECT_TRUE(serves_one_at_a_time(stops)) << robot.str();
      EXPECT_TRUE(serves_in_award_order(r, robot, stops)) << robot.str();
    }
  }
  const SimulationResult odta = simulate("hmr-odta", fleet, map, requests);
  int interleaving = 0, reordering = 0;
  for (const auto& [robot, stops] : stops_by_robot(odta)) {
    interleaving += !serves_one_at_a_time(stops);
    reordering += !serves_in_award_order(odta, robot, stops);
  }
  EXPECT_GT(interleaving, 0);
  EXPECT_GT(reordering, 0);
}

// hmr-odta+ with its re-auction switched off is the paper's auction, event for event.
TEST_F(AllocatorsTest, PlusWithoutReAuctionIsHmrOdta) {
  const auto requests = stream(120, 11, DeadlineConfig::e);
  const FleetSimulator sim(fleet, map);
  const SimulationResult faithful = sim.run(requests);
  const SimulationResult plain = sim.run(requests, PlusPolicy(PlusOptions{PenaltyBasis::total, false, false}));
  ASSERT_EQ(plain.events.size(), faithful.events.size());
  for (std::size_t i = 0; i < plain.events.size(); ++i) EXPECT_EQ(plain.events[i].event, faithful.events[i].event);
  EXPECT_EQ(plain.transfers, 0u);
}

// The experiment's own scenarios (seed 1000·n + run) on the hospital map: 10 runs of 200
// requests with DD = E on UR-UA, where the faithful auction rejects about 20 a run. hmr-odta+
// keeps every rule (transfers included) and rejects fewer in total, with less total penalty.
TEST(PlusAllocatorTest, RejectsFewerThanHmrOdtaOnSeededScenarios) {
  const Fleet ur_ua = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-ur-ua.json");
  const Map hospital = Map::load(std::string(HMR_DATA_DIR) + "/maps/hospital.map");
  const DistanceTable& distances = hospital.distances();
  std::size_t faithful_rejected = 0, plus_rejected = 0, transfers = 0, worse_runs = 0;
  Millis faithful_penalty = 0, plus_penalty = 0;
  for (std::uint64_t run = 1; run <= 10; ++run) {
    SCOPED_TRACE("run " + std::to_string(run));
    const auto requests = test::generated_requests(ur_ua, distances, 200, DeadlineConfig::e, 200000 + run);
    const SimulationResult faithful = simulate("hmr-odta", ur_ua, distances, requests);
    const SimulationResult plus = simulate("hmr-odta+", ur_ua, distances, requests);
    test::check_invariants(ur_ua, requests, plus);
    faithful_rejected += faithful.rejected;
    plus_rejected += plus.rejected;
    faithful_penalty += faithful.total_penalty;
    plus_penalty += plus.total_penalty;
    transfers += plus.transfers;
    worse_runs += plus.rejected > faithful.rejected;
  }
  EXPECT_LT(plus_rejected, faithful_rejected);
  EXPECT_LT(plus_penalty, faithful_penalty);
  EXPECT_LE(worse_runs, 2u);  // online: a run may lose one or two to a different history
  EXPECT_GT(transfers, 0u);
}

TEST_F(AllocatorsTest, GeneticSearchDependsOnItsSeedOnly) {
  const auto requests = stream(120, 6);
  SimulationOptions a, b;
  a.seed = b.seed = 3;
  EXPECT_EQ(simulate("ga-mr", fleet, map, requests, a).total_penalty,
            simulate("ga-mr", fleet, map, requests, b).total_penalty);
  // A population as large as the candidates sees every robot: the exhaustive choice, whatever
  // the seed.
  GeneticOptions exhaustive;
  exhaustive.population = 128;
  const FleetSimulator sim(fleet, map);
  const SimulationResult first = sim.run(requests, GeneticPolicy(exhaustive));
  exhaustive.seed = 77;
  EXPECT_EQ(sim.run(requests, GeneticPolicy(exhaustive)).total_penalty, first.total_penalty);
}

// Hand-made fleets on the line world: Dock1 at 0 m, A 10, B 30, C 60, Dock2 100.
class HandMadeFleetTest : public ::testing::Test {
 protected:
  DistanceTable map = test::line_world();
  static constexpr LocationId kB = 2, kC = 3;

  static RobotClass robot_class(const std::string& name, const std::string& dock, std::uint32_t types,
                                double speed_mps = 2.0, double energy_j = 10000) {
    RobotClass c = test::simple_class(energy_j);
    c.name = name;
    c.start_dock = dock;
    c.type_mask = types;
    c.speed_mps = speed_mps;
    return c;
  }
  static Fleet fleet_of(std::vector<RobotClass> classes) {
    Fleet f;
    f.name = "hand-made";
    f.types = {{"T1", ""}, {"T2", ""}};
    f.classes = std::move(classes);
    f.energy = test::simple_energy();
    return f;
  }
  static ServiceRequest arriving(ServiceRequest r, double at_s) {
    r.arrival = r.earliest = seconds_to_millis(at_s);
    return r;
  }
};

TEST_F(HandMadeFleetTest, GreedyTakesTheNearestFreeCapableRobot) {
  // CLa at Dock1 serves T1; CLb at Dock2 serves T1 and T2; CLc at Dock2 serves T2 only.
  const Fleet fleet = fleet_of({robot_class("CLa", "Dock1", 0b01), robot_class("CLb", "Dock2", 0b11),
                                robot_class("CLc", "Dock2", 0b10)});
  const std::vector<ServiceRequest> requests{
      arriving(test::request(1, kC, kB, 1, 0, 1000), 0),  // CLb is 40 m away, CLa 60 m
      arriving(test::request(2, kC, kB, 1, 0, 1000), 1),  // CLb is busy now: CLa is the free one
  };
  const SimulationResult greedy = simulate("greedy-nearest", fleet, map, requests);
  ASSERT_EQ(greedy.completed, 2u);
  EXPECT_EQ(greedy.outcomes[0].robot, (RobotId{1, 0}));
  EXPECT_EQ(greedy.outcomes[1].robot, (RobotId{0, 0}));
  // HMR-ODTA gives the first to the less versatile CLa (same penalty, lower η): a different rule.
  EXPECT_EQ(simulate("hmr-odta", fleet, map, requests).outcomes[0].robot, (RobotId{0, 0}));
}

TEST_F(HandMadeFleetTest, GreedyQueuesBehindTheEarliestFinisherWhenNobodyIsFree) {
  RobotClass fast = robot_class("Fast", "Dock1", 0b01, 4.0), slow = robot_class("Slow", "Dock2", 0b01, 1.0);
  const Fleet fleet = fleet_of({fast, slow});
  const std::vector<ServiceRequest> requests{
      arriving(test::request(1, kC, kB, 1, 0, 1000), 0),  // Slow is nearer (40 m vs 60 m)
      arriving(test::request(2, kB, kC, 1, 0, 1000), 0),  // Fast is the one free robot
      arriving(test::request(3, kC, kB, 1, 0, 1000), 1),  // both busy: Fast finishes it first
  };
  const SimulationResult r = simulate("greedy-nearest", fleet, map, requests);
  ASSERT_EQ(r.completed, 3u);
  EXPECT_EQ(r.outcomes[0].robot, (RobotId{1, 0}));
  EXPECT_EQ(r.outcomes[1].robot, (RobotId{0, 0}));
  EXPECT_EQ(r.outcomes[2].robot, (RobotId{0, 0}));
}

TEST_F(HandMadeFleetTest, EepiRejectsWhatItsChosenRobotCannotDoEvenIfAnotherCould) {
  // Slow (1 m/s) finishes closest to the deadline by EEPI's estimate, but its battery needs a
  // 300 s charge on the way; Fast (2 m/s) could deliver on time.
  const Fleet fleet = fleet_of({robot_class("Slow", "Dock1", 0b01, 1.0, 1070), robot_class("Fast", "Dock1", 0b01)});
  const std::vector<ServiceRequest> requests{
      arriving(test::request(1, kB, kC, 1, 0, 70, TimeConstraint::hard), 0)};
  const SimulationResult eepi = simulate("eepi", fleet, map, requests);
  ASSERT_EQ(eepi.rejected, 1u);
  EXPECT_NE(eepi.outcomes[0].reason, Infeasibility::type);
  const SimulationResult odta = simulate("hmr-odta", fleet, map, requests);
  ASSERT_EQ(odta.completed, 1u);
  EXPECT_EQ(odta.outcomes[0].robot, (RobotId{1, 0}));
  // With the battery to do it, Slow is EEPI's choice.
  const Fleet charged = fleet_of({robot_class("Slow", "Dock1", 0b01, 1.0), robot_class("Fast", "Dock1", 0b01)});
  const SimulationResult fits = simulate("eepi", charged, map, requests);
  ASSERT_EQ(fits.completed, 1u);
  EXPECT_EQ(fits.outcomes[0].robot, (RobotId{0, 0}));
}

}  // namespace
}  // namespace hmr
