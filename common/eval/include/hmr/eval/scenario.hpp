// Request streams: the seeded generator of the paper's section 5.2 and the scenario file that
// the load generator and the experiment runner play (docs/scenario.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string_view>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hmr/distance_table.hpp"
#include "hmr/fleet.hpp"
#include "hmr/request.hpp"

namespace hmr {

// Section 5.2's deadline configurations, with E = octile distance pickup → drop-off divided by
// the slowest class speed. The deadline is earliest_time + DD.
enum class DeadlineConfig { e, two_e, five_to_ten_e, mixed };
const char* to_string(DeadlineConfig config);
std::optional<DeadlineConfig> parse_deadline_config(std::string_view text);  // "E", "2E", "5E-10E", "E-10E"

struct ScenarioParams {
  std::size_t requests = 120;
  std::uint64_t seed = 1;
  DeadlineConfig deadlines = DeadlineConfig::mixed;
  double max_interarrival_s = 10.0;   // arrivals: uniform gaps in [0, this]
  double max_earliest_delay_s = 0.0;   // earliest pickup: arrival + uniform [0, this]
  double hard_fraction = 0.5;          // share of hard time constraints
  double max_demand_share = 0.5;       // demand: uniform [1 kg, this × largest capable capacity]
  // Priorities (docs/model.md, "Priorities"), the rest routine. Drawn from a generator of their
  // own (seeded from `seed`), so the stream is the same at any share but for its priorities.
  double stat_fraction = 0.0;
  double urgent_fraction = 0.0;
};

struct Scenario {
  std::string name;
  ScenarioParams params;  // how it was generated (informational for hand-written files)
  std::vector<ServiceRequest> requests;  // ids 1..n in arrival order
};

Scenario generate_scenario(const ScenarioParams& params, const Fleet& fleet, const DistanceTable& map);

nlohmann::json scenario_to_json(const Scenario& scenario, const Fleet& fleet, const DistanceTable& map);
// Validates every request as the request server would; throws ValidationError naming
// "requests[i].field" for each problem.
Scenario scenario_from_json(const nlohmann::json& doc, const Fleet& fleet, const DistanceTable& map,
                            const std::string& source = "scenario");
Scenario load_scenario(const std::filesystem::path& path, const Fleet& fleet, const DistanceTable& map);
void save_scenario(const std::filesystem::path& path, const Scenario& scenario, const Fleet& fleet,
                   const DistanceTable& map);

}  // namespace hmr
