// The lifecycle trace (hmr/trace.hpp) of an in-process run, in the records the request server
// writes for the live fleet, so one tool reads both.
#pragma once

#include <vector>

#include "hmr/distance_table.hpp"
#include "hmr/eval/fleet_simulator.hpp"
#include "hmr/request.hpp"
#include "hmr/trace.hpp"

namespace hmr {

// received/awarded/rejected from the outcomes, the rest from the robots' events, in time order.
std::vector<TraceRecord> simulation_trace(const std::vector<ServiceRequest>& requests, const SimulationResult& result,
                                          const DistanceTable& map);

}  // namespace hmr
