#include "experiment_grid.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cmath>
#include <set>
#include <stdexcept>

#include "hmr/eval/allocators.hpp"
#include "text_lists.hpp"

namespace hmr {

namespace {

// Splits a list and refuses empty and repeated items: a repeated size would run its cell twice.
std::vector<std::string> distinct_items(std::string_view text, const char* what) {
  std::vector<std::string> items = split_list(text, ',');
  std::set<std::string> seen;
  for (const auto& item : items) {
    if (item.empty()) throw std::invalid_argument(std::string(what) + ": empty item in '" + std::string(text) + "'");
    if (!seen.insert(item).second) throw std::invalid_argument(std::string(what) + ": '" + item + "' given twice");
  }
  return items;
}

}  // namespace

std::vector<std::string> parse_fleet_names(std::string_view text) {
  std::vector<std::string> names = distinct_items(text, "--fleets");
  // The name becomes part of a file name: no '/' or '.' to leave the config folder.
  const auto name_char = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_'; };
  for (const auto& name : names)
    if (!std::all_of(name.begin(), name.end(), name_char))
      throw std::invalid_argument("--fleets: '" + name + "' is not a fleet name (letters, digits, '-', '_')");
  return names;
}

std::vector<DeadlineConfig> parse_deadline_list(std::string_view text) {
  std::vector<DeadlineConfig> configs;
  for (const auto& item : distinct_items(text, "--deadlines")) {
    const auto config = parse_deadline_config(item);
    if (!config) throw std::invalid_argument("--deadlines: '" + item + "' is not one of E, 2E, 5E-10E, E-10E");
    configs.push_back(*config);
  }
  return configs;
}

std::vector<std::size_t> parse_size_list(std::string_view text) {
  std::vector<std::size_t> sizes;
  for (const auto& item : distinct_items(text, "--sizes")) {
    std::size_t size = 0;
    const auto [end, error] = std::from_chars(item.data(), item.data() + item.size(), size);
    if (error != std::errc() || end != item.data() + item.size() || size == 0)
      throw std::invalid_argument("--sizes: '" + item + "' is not a positive number of requests");
    sizes.push_back(size);
  }
  return sizes;
}

std::vector<std::string> parse_allocator_list(std::string_view text) {
  if (text == "all") return allocator_names();
  std::vector<std::string> names = distinct_items(text, "--allocators");
  for (const auto& name : names)
    if (!is_allocator(name)) {
      std::string known;
      for (const auto& a : allocator_names()) known += (known.empty() ? "" : ", ") + a;
      throw std::invalid_argument("--allocators: unknown allocator '" + name + "' (known: " + known + ")");
    }
  return names;
}

std::vector<RunKey> grid_runs(const ExperimentGrid& grid) {
  const std::vector<std::string>& allocators = grid.allocators.empty() ? allocator_names() : grid.allocators;
  std::vector<RunKey> runs;
  for (const auto& fleet : grid.fleets)
    for (const auto deadlines : grid.deadlines)
      for (const auto size : grid.sizes)
        for (std::uint64_t run = 1; run <= grid.runs; ++run)
          for (const auto& allocator : allocators) runs.push_back({allocator, fleet, to_string(deadlines), size, run});
  return runs;
}

std::uint64_t scenario_seed(std::size_t requests, std::uint64_t run) { return 1000 * requests + run; }

ScenarioParams scenario_params(const RunKey& key) {
  ScenarioParams p;
  p.requests = key.requests;
  p.seed = scenario_seed(key.requests, key.run);
  const auto deadlines = parse_deadline_config(key.deadlines);
  if (!deadlines) throw std::invalid_argument("unknown deadline configuration '" + key.deadlines + "'");
  p.deadlines = *deadlines;
  return p;
}

RunRecord run_experiment(const RunKey& key, const Fleet& fleet, const DistanceTable& map, SimulationOptions options) {
  const ScenarioParams params = scenario_params(key);
  const Scenario scenario = generate_scenario(params, fleet, map);
  options.seed = params.seed;
  const auto started = std::chrono::steady_clock::now();
  const SimulationResult result = simulate(key.allocator, fleet, map, scenario.requests, options);
  const auto elapsed = std::chrono::steady_clock::now() - started;
  RunRecord r;
  r.key = key;
  r.seed = params.seed;
  r.completed = result.completed;
  r.rejected = result.rejected;
  r.total_penalty_s = millis_to_seconds(result.total_penalty);
  r.mean_penalty_s = result.mean_penalty_s();
  // Microseconds are all a timing says; more digits would only lengthen the CSV.
  r.wall_ms = std::round(std::chrono::duration<double, std::micro>(elapsed).count()) / 1000;
  return r;
}

}  // namespace hmr
