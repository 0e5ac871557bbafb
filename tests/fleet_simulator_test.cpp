#include "hmr/eval/fleet_simulator.hpp"

#include <gtest/gtest.h>

#include <map>

#include "hmr/eval/scenario.hpp"
#include "simulation_support.hpp"
#include "test_support.hpp"

namespace hmr {
namespace {

class FleetSimulatorTest : public ::testing::Test {
 protected:
  Fleet fleet = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  DistanceTable map = test::hospital_corridor();

  std::vector<ServiceRequest> stream(std::size_t n, DeadlineConfig config, std::uint64_t seed = 3) {
    return test::generated_requests(fleet, map, n, config, seed);
  }
};

TEST_F(FleetSimulatorTest, ServesAStreamKeepingEveryInvariant) {
  for (auto rule : {CapacityRule::whole_list, CapacityRule::on_board}) {
    SimulationOptions options;
    options.planning.capacity = rule;
    const FleetSimulator sim(fleet, map, options);
    const auto requests = stream(120, DeadlineConfig::mixed);
    const SimulationResult r = sim.run(requests);
    test::check_invariants(fleet, requests, r);
    EXPECT_GT(r.completed, 60u);
  }
}

TEST_F(FleetSimulatorTest, TightDeadlinesRejectMoreThanLooseOnes) {
  const FleetSimulator sim(fleet, map);
  const auto tight = sim.run(stream(120, DeadlineConfig::e));
  const auto loose = sim.run(stream(120, DeadlineConfig::five_to_ten_e));
  EXPECT_GT(tight.rejected, loose.rejected);
  EXPECT_GT(tight.total_penalty, loose.total_penalty);
}

TEST_F(FleetSimulatorTest, DeterministicAndIndependentOfBidMethod) {
  const auto requests = stream(40, DeadlineConfig::two_e, 11);
  SimulationOptions reference;
  reference.bid_method = BidMethod::stn_reference;
  const FleetSimulator fast_sim(fleet, map);
  const FleetSimulator stn_sim(fleet, map, reference);
  const SimulationResult a = fast_sim.run(requests);
  const SimulationResult b = stn_sim.run(requests);
  EXPECT_EQ(a.completed, b.completed);
  EXPECT_EQ(a.total_penalty, b.total_penalty);
  ASSERT_EQ(a.events.size(), b.events.size());
  for (std::size_t i = 0; i < a.events.size(); ++i) {
    EXPECT_EQ(a.events[i].robot, b.events[i].robot);
    EXPECT_EQ(a.events[i].event, b.events[i].event);
  }
  const SimulationResult again = fast_sim.run(requests);
  EXPECT_EQ(again.total_penalty, a.total_penalty);
  EXPECT_EQ(again.events.size(), a.events.size());
}

TEST_F(FleetSimulatorTest, OnlyCapableClassesServeEachType) {
  // T2 and T5 only CL0 can do; T6 and T7 CL0 or CL3.
  const FleetSimulator sim(fleet, map);
  const auto requests = stream(80, DeadlineConfig::five_to_ten_e, 5);
  const SimulationResult r = sim.run(requests);
  for (const RequestOutcome& o : r.outcomes) {
    if (o.state != RequestOutcome::State::completed) continue;
    const ServiceRequest& req = requests[static_cast<std::size_t>(o.id - 1)];
    EXPECT_TRUE(fleet.robot_class(o.robot.cls).serves(req.type));
  }
}

}  // namespace
}  // namespace hmr
