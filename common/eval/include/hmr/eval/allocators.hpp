// The allocation policies the experiment runner compares (docs/baselines.md), by name. Every one
// runs through the same in-process fleet simulator, on the same bids, schedules and energy model.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "hmr/eval/fleet_simulator.hpp"

namespace hmr {

// "hmr-odta" (the paper's algorithm as written, the reference row) first.
const std::vector<std::string>& allocator_names();
bool is_allocator(std::string_view name);

// Runs `requests` (sorted by arrival) on `fleet` under allocator `name`; deterministic.
// Throws std::invalid_argument for an unknown name.
SimulationResult simulate(std::string_view allocator, const Fleet& fleet, const DistanceTable& map,
                          const std::vector<ServiceRequest>& requests, const SimulationOptions& options = {});

}  // namespace hmr
