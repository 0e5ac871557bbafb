// The experiment grid of the paper's section 6 (fleets × deadline configurations × |J| × runs ×
// allocators) and one run of it. Every allocator of a (fleet, deadlines, |J|, run) cell plays
// the same generated requests, so the report can pair them (Wilcoxon signed-rank).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "hmr/distance_table.hpp"
#include "hmr/eval/fleet_simulator.hpp"
#include "hmr/eval/scenario.hpp"
#include "hmr/fleet.hpp"
#include "results_csv.hpp"

namespace hmr {

struct ExperimentGrid {
  std::vector<std::string> fleets{"er-ua", "ur-ua"};  // deploy/config/fleet-<name>.json
  std::vector<DeadlineConfig> deadlines{DeadlineConfig::e, DeadlineConfig::two_e, DeadlineConfig::five_to_ten_e,
                                        DeadlineConfig::mixed};
  std::vector<std::size_t> sizes{40, 80, 120, 160, 200, 240, 280};
  std::uint64_t runs = 50;
  std::vector<std::string> allocators;  // every allocator_names() when empty
};

// Command-line lists, comma-separated. Each throws std::invalid_argument saying what is wrong
// (empty item, duplicate, not a number, unknown allocator, ...).
std::vector<std::string> parse_fleet_names(std::string_view text);
std::vector<DeadlineConfig> parse_deadline_list(std::string_view text);
std::vector<std::size_t> parse_size_list(std::string_view text);
std::vector<std::string> parse_allocator_list(std::string_view text);  // "all": allocator_names()

// Every run of the grid: fleet, deadlines, |J|, run, then allocator (innermost, so the paired
// runs of one scenario are done close together).
std::vector<RunKey> grid_runs(const ExperimentGrid& grid);

// The generator seed of run `run` at |J| = requests: 1000·|J| + run, readable and different for
// every size, so sizes do not share request prefixes; the same for every fleet, deadline
// configuration and allocator. `hmr_sim --requests N --seed S --deadlines D` replays it.
std::uint64_t scenario_seed(std::size_t requests, std::uint64_t run);
inline constexpr std::uint64_t max_runs = 999;

ScenarioParams scenario_params(const RunKey& key);

// Generates the run's requests and simulates them under its allocator; wall_ms times simulate().
// `options` as given (ideal execution by default), with the run's scenario seed.
RunRecord run_experiment(const RunKey& key, const Fleet& fleet, const DistanceTable& map,
                         SimulationOptions options = {});

}  // namespace hmr
