// Fleet simulation tests: generated request streams, and what every allocation must keep,
// whatever the policy.
#pragma once

#include <gtest/gtest.h>

#include <map>
#include <vector>

#include "hmr/eval/fleet_simulator.hpp"
#include "hmr/eval/scenario.hpp"

namespace hmr::test {

// Section 5.2's generator with ids 1..n.
inline std::vector<ServiceRequest> generated_requests(const Fleet& fleet, const DistanceTable& map, std::size_t n,
                                                      DeadlineConfig config, std::uint64_t seed) {
  ScenarioParams p;
  p.requests = n;
  p.deadlines = config;
  p.seed = seed;
  return generate_scenario(p, fleet, map).requests;
}

// Each request once, by a capable robot, within capacity, no hard deadline missed (unless
// execution is not ideal: on a floor model a slow leg makes a hard request late, as on the
// floor), no robot run flat, and the penalties add up. `requests` have ids 1..n in order, as
// generated ones do. The load on board is checked under either capacity rule (the whole-list
// rule bounds more).
enum class HardDeadlines { kept, may_be_late };
inline void check_invariants(const Fleet& fleet, const std::vector<ServiceRequest>& requests,
                             const SimulationResult& r, HardDeadlines hard = HardDeadlines::kept) {
  ASSERT_EQ(r.outcomes.size(), requests.size());
  EXPECT_EQ(r.completed + r.rejected, requests.size());
  std::map<RequestId, int> deliveries, pickups;
  std::map<RobotId, double> load;
  Millis total = 0;
  for (const RobotEvent& e : r.events) {
    if (e.event.kind == ExecutionEvent::Kind::picked_up) {
      ++pickups[e.event.request];
      const ServiceRequest& req = requests[static_cast<std::size_t>(e.event.request - 1)];
      load[e.robot] += req.demand_kg;
      EXPECT_LE(load[e.robot], fleet.robot_class(e.robot.cls).capacity_kg + 1e-9) << e.robot.str() << " overloaded";
      EXPECT_GE(e.event.time, req.earliest);
      EXPECT_TRUE(fleet.robot_class(e.robot.cls).serves(req.type));
    }
    if (e.event.kind == ExecutionEvent::Kind::delivered) {
      ++deliveries[e.event.request];
      const ServiceRequest& req = requests[static_cast<std::size_t>(e.event.request - 1)];
      load[e.robot] -= req.demand_kg;
      if (req.hard() && hard == HardDeadlines::kept) {
        EXPECT_LE(e.event.time, req.deadline) << "hard request " << req.id << " late";
      }
      total += e.event.penalty;
    }
    EXPECT_GE(e.event.energy_j, 0.0) << e.robot.str() << " ran flat";
  }
  for (const RequestOutcome& o : r.outcomes) {
    if (o.state == RequestOutcome::State::completed) {
      EXPECT_TRUE(fleet.robot_class(o.robot.cls).serves(requests[static_cast<std::size_t>(o.id - 1)].type));
      EXPECT_EQ(deliveries[o.id], 1) << "request " << o.id;
      EXPECT_EQ(pickups[o.id], 1) << "request " << o.id;
    } else {
      EXPECT_EQ(deliveries[o.id], 0);
      EXPECT_NE(o.reason, Infeasibility::none);
    }
  }
  EXPECT_EQ(total, r.total_penalty);
}

}  // namespace hmr::test
