// The clairvoyant reference against hmr-odta on generated streams (docs/offline.md): for each
// size, deadline configuration and seed, the outcome of both, the CPU and wall time of planning
// and replaying (medians of --repeat runs; the search is bounded by iterations, so every run gives
// the same plan) and whether the replay delivered every request when the plan said ("same").
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <sstream>
#include <vector>

#include "hmr/eval/allocators.hpp"
#include "hmr/eval/offline_allocator.hpp"
#include "hmr/eval/scenario.hpp"
#include "hmr/map.hpp"
#include "hmr/process/command_line.hpp"

namespace {

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) out.push_back(item);
  return out;
}

void print_outcome(const char* name, const hmr::SimulationResult& r) {
  std::printf(" | %-8s %4zu %4zu %9.1f %7.2f", name, r.completed, r.rejected, hmr::millis_to_seconds(r.total_penalty),
              r.mean_penalty_s());
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void run_case(const hmr::Fleet& fleet, const hmr::DistanceTable& map, const hmr::ScenarioParams& params,
              const hmr::OfflineOptions& offline, std::uint64_t repeat) {
  const auto requests = hmr::generate_scenario(params, fleet, map).requests;
  const auto online = hmr::simulate("hmr-odta", fleet, map, requests);
  std::vector<double> cpu_ms, wall_ms;  // CPU time too: the machine may be shared
  hmr::OfflinePlan plan;
  hmr::SimulationResult executed;
  for (std::uint64_t i = 0; i < std::max<std::uint64_t>(repeat, 1); ++i) {
    const std::clock_t cpu_start = std::clock();
    const auto wall_start = std::chrono::steady_clock::now();
    plan = hmr::plan_offline(fleet, map, requests, {}, offline);
    executed = hmr::execute_offline(fleet, map, requests, plan);
    cpu_ms.push_back(1000.0 * static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC);
    wall_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall_start).count());
  }
  bool same = executed.rejected == plan.rejected.size() && executed.total_penalty == plan.total_penalty;
  for (const auto& o : executed.outcomes)
    if (o.state == hmr::RequestOutcome::State::completed)
      same = same && plan.deliveries.contains(o.id) && plan.deliveries.at(o.id) == o.delivered;
  std::printf("%-5zu %-6s %4llu", params.requests, hmr::to_string(params.deadlines),
              static_cast<unsigned long long>(params.seed));
  print_outcome("hmr-odta", online);
  print_outcome("offline", executed);
  std::printf(" | %8.1f %8.1f %5s %5zu\n", median(cpu_ms), median(wall_ms), same ? "yes" : "NO", plan.iterations);
}

}  // namespace

int main(int argc, char** argv) {
  std::string fleet_file = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
  std::string map_file = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  std::string sizes = "40,120,280", deadlines = "E-10E", seeds = "1";
  std::uint64_t repeat = 3, robots_per_class = 0;
  double iterations = hmr::OfflineOptions{}.iterations_per_request;
  double interarrival = hmr::ScenarioParams{}.max_interarrival_s;
  hmr::CommandLine cli("hmr_offline_benchmark", "Offline (clairvoyant) allocator against hmr-odta: outcome and time.");
  cli.option("fleet", "FILE", "Fleet file", fleet_file);
  cli.option("map", "FILE", "Map file", map_file);
  cli.option("requests", "N,N,...", "Stream sizes", sizes);
  cli.option("deadlines", "D,D,...", "Deadline configurations (E, 2E, 5E-10E, E-10E)", deadlines);
  cli.option("seeds", "N,N,...", "Scenario seeds", seeds);
  cli.option("repeat", "N", "Timed runs of the offline planner per case (median)", repeat);
  cli.option("iterations", "X", "Search iterations per request", iterations);
  cli.option("robots-per-class", "N", "A smaller fleet, to make the problem hard (0: the fleet file's)", robots_per_class);
  cli.option("interarrival", "S", "Largest gap between arrivals, seconds", interarrival);
  cli.parse_or_exit(argc, argv);

  try {
    const hmr::Map map = hmr::Map::load(map_file);
    hmr::Fleet fleet = hmr::Fleet::load(fleet_file);
    if (robots_per_class > 0)
      for (auto& c : fleet.classes) c.robot_count = static_cast<int>(robots_per_class);
    hmr::OfflineOptions offline;
    offline.iterations_per_request = iterations;
    std::printf("%-5s %-6s %4s | %-8s %4s %4s %9s %7s | %-8s %4s %4s %9s %7s | %8s %8s %5s %5s\n", "n", "DD", "seed",
                "alloc", "done", "rej", "pen (s)", "mean", "alloc", "done", "rej", "pen (s)", "mean", "cpu ms", "wall ms",
                "same", "iter");
    hmr::ScenarioParams params;
    params.max_interarrival_s = interarrival;
    for (const std::string& n : split(sizes)) {
      params.requests = std::stoul(n);
      for (const std::string& d : split(deadlines)) {
        const auto config = hmr::parse_deadline_config(d);
        if (!config) throw std::invalid_argument("unknown deadline configuration '" + d + "'");
        params.deadlines = *config;
        for (const std::string& seed : split(seeds)) {
          params.seed = std::stoull(seed);
          run_case(fleet, map.distances(), params, offline, repeat);
        }
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hmr_offline_benchmark: %s\n", e.what());
    return 1;
  }
  return 0;
}
