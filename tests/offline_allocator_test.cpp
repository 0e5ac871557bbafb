#include "hmr/eval/offline_allocator.hpp"

#include <gtest/gtest.h>

#include <map>
#include <tuple>

#include "hmr/eval/allocators.hpp"
#include "hmr/eval/scenario.hpp"
#include "hmr/map.hpp"
#include "test_support.hpp"

namespace hmr {
namespace {

using Kind = ExecutionEvent::Kind;
using State = RequestOutcome::State;

std::vector<ServiceRequest> stream(const Fleet& fleet, const DistanceTable& map, std::size_t n, DeadlineConfig config,
                                   std::uint64_t seed) {
  ScenarioParams p;
  p.requests = n;
  p.deadlines = config;
  p.seed = seed;
  return generate_scenario(p, fleet, map).requests;
}

// What any allocation must keep, seen from the events the robots report: each request served
// once or rejected, by a robot of a class that serves its type, picked up no earlier than its
// earliest time, never more on board than the class carries, no hard request late, no flat battery.
void expect_sound(const Fleet& fleet, const std::vector<ServiceRequest>& requests, const SimulationResult& r) {
  ASSERT_EQ(r.outcomes.size(), requests.size());
  EXPECT_EQ(r.completed + r.rejected, requests.size());
  std::map<RequestId, const ServiceRequest*> by_id;
  for (const ServiceRequest& req : requests) by_id[req.id] = &req;
  std::map<RobotId, double> on_board;
  std::map<RequestId, int> served;
  Millis total = 0;
  for (const RobotEvent& e : r.events) {
    EXPECT_GE(e.event.energy_j, 0.0) << e.robot.str() << " ran flat";
    if (e.event.request < 0) continue;
    const ServiceRequest& req = *by_id.at(e.event.request);
    const RobotClass& cls = fleet.robot_class(e.robot.cls);
    EXPECT_TRUE(cls.serves(req.type)) << e.robot.str() << " cannot serve request " << req.id;
    if (e.event.kind == Kind::picked_up) {
      EXPECT_GE(e.event.time, req.earliest) << "request " << req.id << " picked up early";
      on_board[e.robot] += req.demand_kg;
      EXPECT_LE(on_board[e.robot], cls.capacity_kg + 1e-9) << e.robot.str() << " overloaded";
    } else if (e.event.kind == Kind::delivered) {
      on_board[e.robot] -= req.demand_kg;
      ++served[req.id];
      total += e.event.penalty;
      EXPECT_EQ(e.event.penalty, penalty(e.event.time, req.deadline));
      if (req.hard()) {
        EXPECT_LE(e.event.time, req.deadline) << "hard request " << req.id << " late";
      }
    }
  }
  for (const RequestOutcome& o : r.outcomes) {
    EXPECT_EQ(served[o.id], o.state == State::completed ? 1 : 0) << "request " << o.id;
    if (o.state == State::rejected) {
      EXPECT_NE(o.reason, Infeasibility::none) << "request " << o.id;
    }
  }
  EXPECT_EQ(total, r.total_penalty);
}

// The replay delivers every request when and as the plan said.
void expect_as_planned(const OfflinePlan& plan, const SimulationResult& executed) {
  EXPECT_EQ(executed.rejected, plan.rejected.size());
  EXPECT_EQ(executed.total_penalty, plan.total_penalty);
  for (const RequestOutcome& o : executed.outcomes) {
    if (o.state != State::completed) continue;
    ASSERT_TRUE(plan.deliveries.contains(o.id)) << "request " << o.id << " was not planned";
    EXPECT_EQ(o.delivered, plan.deliveries.at(o.id)) << "request " << o.id;
  }
}

bool no_worse(const SimulationResult& a, const SimulationResult& b) {
  return std::tie(a.rejected, a.total_penalty) <= std::tie(b.rejected, b.total_penalty);
}

class OfflineAllocatorTest : public ::testing::Test {
 protected:
  Fleet fleet = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  Map hospital = Map::load(std::string(HMR_DATA_DIR) + "/maps/hospital.map");
  const DistanceTable& map = hospital.distances();
};

TEST_F(OfflineAllocatorTest, PlaysItsPlanSoundlyAndExactly) {
  for (const DeadlineConfig config : {DeadlineConfig::e, DeadlineConfig::mixed}) {
    const auto requests = stream(fleet, map, 120, config, 7);
    const OfflinePlan plan = plan_offline(fleet, map, requests);
    const SimulationResult r = execute_offline(fleet, map, requests, plan);
    expect_sound(fleet, requests, r);
    expect_as_planned(plan, r);
  }
}

TEST_F(OfflineAllocatorTest, IsDeterministic) {
  const auto requests = stream(fleet, map, 120, DeadlineConfig::e, 4);
  const SimulationResult a = simulate_offline(fleet, map, requests);
  const SimulationResult b = simulate("offline", fleet, map, requests);
  EXPECT_EQ(a.total_penalty, b.total_penalty);
  ASSERT_EQ(a.events.size(), b.events.size());
  for (std::size_t i = 0; i < a.events.size(); ++i) {
    EXPECT_EQ(a.events[i].robot, b.events[i].robot);
    EXPECT_EQ(a.events[i].event, b.events[i].event);
  }
}

TEST_F(OfflineAllocatorTest, NeverWorseThanHmrOdta) {
  for (const std::size_t n : {40, 120}) {
    for (const DeadlineConfig config : {DeadlineConfig::e, DeadlineConfig::mixed}) {
      for (const std::uint64_t seed : {1, 2, 3}) {
        const auto requests = stream(fleet, map, n, config, seed);
        const SimulationResult offline = simulate_offline(fleet, map, requests);
        const SimulationResult online = simulate("hmr-odta", fleet, map, requests);
        expect_sound(fleet, requests, offline);
        EXPECT_TRUE(no_worse(offline, online)) << n << " requests, " << to_string(config) << ", seed " << seed;
      }
    }
  }
}

// Two robots per class: robots are short, so the plan itself must be better than the auction (no
// help from falling back on it), and the search must improve on where it starts.
TEST_F(OfflineAllocatorTest, ItsSearchBeatsTheAuctionWhenRobotsAreShort) {
  for (auto& c : fleet.classes) c.robot_count = 2;
  const auto requests = stream(fleet, map, 60, DeadlineConfig::mixed, 5);
  OfflineOptions no_search;
  no_search.iterations_per_request = 0;
  const OfflinePlan start = plan_offline(fleet, map, requests, {}, no_search);
  const OfflinePlan plan = plan_offline(fleet, map, requests);
  EXPECT_GT(plan.iterations, 0u);
  EXPECT_LT(std::make_tuple(plan.rejected.size(), plan.total_penalty),
            std::make_tuple(start.rejected.size(), start.total_penalty));
  const SimulationResult offline = execute_offline(fleet, map, requests, plan);
  expect_sound(fleet, requests, offline);
  expect_as_planned(plan, offline);
  const SimulationResult online = simulate("hmr-odta", fleet, map, requests);
  EXPECT_LT(offline.rejected, online.rejected);
}

// Eq. 7 as written bounds the whole SRL; a clairvoyant robot's SRL is only what it has set off for,
// so its plan bounds the load on board and keeps it under either option.
TEST_F(OfflineAllocatorTest, KeepsTheLoadOnBoardUnderEitherCapacityRule) {
  for (const CapacityRule rule : {CapacityRule::whole_list, CapacityRule::on_board}) {
    SimulationOptions options;
    options.planning.capacity = rule;
    const auto requests = stream(fleet, map, 80, DeadlineConfig::two_e, 9);
    const SimulationResult r = simulate_offline(fleet, map, requests, options);
    expect_sound(fleet, requests, r);
  }
}

// Robot X waits at Dock1 (0 m), Y at Dock2 (100 m), alike but for their dock. Request 1 (C at
// 60 m to B at 30 m, hard by 60 s) either can do; request 2 (from A at 10 m, from 30 s on, to
// Dock1, hard by 40 s) only X can, and X cannot do both. The auction gives request 1 to X (equal
// penalty and η; X would have less energy left) and must reject request 2; knowing both, Y takes
// request 1 and X request 2. Request 3 (B to C, soft) fits anywhere.
TEST(OfflineAllocatorHandMade, FindsTheKnownOptimumTheAuctionMisses) {
  const DistanceTable map = test::line_world();
  Fleet fleet;
  fleet.name = "two robots";
  fleet.types = {{"T1", ""}, {"T2", ""}};
  fleet.energy = test::simple_energy();
  for (const char* dock : {"Dock1", "Dock2"}) {
    RobotClass c = test::simple_class();
    c.name = std::string("at ") + dock;
    c.start_dock = dock;
    fleet.classes.push_back(c);
  }
  const LocationId dock1 = map.find("Dock1"), a = map.find("A"), b = map.find("B"), c = map.find("C");
  std::vector<ServiceRequest> requests{test::request(1, c, b, 5, 0, 60, TimeConstraint::hard),
                                       test::request(2, a, dock1, 5, 30, 40, TimeConstraint::hard),
                                       test::request(3, b, c, 5, 50, 1000)};
  requests[1].arrival = seconds_to_millis(30);
  requests[2].arrival = seconds_to_millis(50);

  const SimulationResult online = simulate("hmr-odta", fleet, map, requests);
  ASSERT_EQ(online.rejected, 1u);
  EXPECT_EQ(online.outcomes[1].state, State::rejected);

  const SimulationResult offline = simulate_offline(fleet, map, requests);
  expect_sound(fleet, requests, offline);
  EXPECT_EQ(offline.rejected, 0u);
  EXPECT_EQ(offline.total_penalty, 0);
  EXPECT_EQ(offline.outcomes[0].robot, (RobotId{1, 0}));
  EXPECT_EQ(offline.outcomes[1].robot, (RobotId{0, 0}));
}

}  // namespace
}  // namespace hmr
