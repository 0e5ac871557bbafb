// The clairvoyant reference allocator (issue 4, docs/offline.md): it is given the whole request
// stream at t = 0, plans every robot's route for the whole run (regret insertion, then a small
// adaptive large neighbourhood search), and then plays the plan through RobotExecution. It shows
// how much an online method leaves on the table. Seeded and deterministic: the search is bounded
// by an iteration count, never by wall time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

#include "hmr/eval/fleet_simulator.hpp"

namespace hmr {

struct OfflineOptions {
  std::uint64_t seed = 1;
  // Destroy-and-repair iterations of the search, per request of the stream.
  double iterations_per_request = 2.0;
  // Each iteration removes between these many requests (bounded by the stream) and reinserts them.
  std::size_t min_removed = 3, max_removed = 12;
  // Insertions are ranked by added penalty plus this many seconds per second of added driving
  // (added energy over the class's cruise power): penalty decides, driving breaks near-ties and
  // keeps robots free for later requests.
  double driving_weight = 0.2;
};

// One robot's route for the whole run, from its start dock at t = 0 with a full battery.
struct OfflineRoute {
  RobotId robot;
  std::vector<ScheduledRequest> srl;
  std::vector<Stop> sequence;  // indexes `srl`
};

struct OfflinePlan {
  std::vector<OfflineRoute> routes;  // one per robot, fleet order
  std::vector<RequestId> rejected;
  std::map<RequestId, Millis> deliveries;  // planned completion of every request served
  // As planned, lateness weighted by priority as every planner weighs it; with routine requests
  // only, the replay reproduces it (docs/offline.md).
  Millis total_penalty = 0;
  std::size_t iterations = 0;              // of the search
};

// Plans `requests` (sorted by arrival) knowing all of them. Capacity is the load on board
// whatever `options.planning.capacity` says: a clairvoyant robot is handed a request only as
// it sets off for it (docs/offline.md).
OfflinePlan plan_offline(const Fleet& fleet, const DistanceTable& map, const std::vector<ServiceRequest>& requests,
                         const SimulationOptions& options = {}, const OfflineOptions& offline = {});

// Plays `plan` through RobotExecution: each request is handed to its robot just before the robot
// sets off for its pickup, at the planned position in its route.
SimulationResult execute_offline(const Fleet& fleet, const DistanceTable& map,
                                 const std::vector<ServiceRequest>& requests, const OfflinePlan& plan,
                                 const SimulationOptions& options = {});

// plan_offline then execute_offline. When that plan still rejects or is late, hmr-odta's own
// outcome is taken if it is better on (rejected, total penalty): a clairvoyant can always do what
// the auction does, so the reference is never worse than it.
SimulationResult simulate_offline(const Fleet& fleet, const DistanceTable& map,
                                  const std::vector<ServiceRequest>& requests, const SimulationOptions& options = {},
                                  const OfflineOptions& offline = {});

}  // namespace hmr
