#include "hmr/eval/scenario.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <random>
#include <type_traits>

#include <nlohmann/json.hpp>

#include "hmr/validation.hpp"

namespace hmr {

using nlohmann::json;

const char* to_string(DeadlineConfig config) {
  switch (config) {
    case DeadlineConfig::e: return "E";
    case DeadlineConfig::two_e: return "2E";
    case DeadlineConfig::five_to_ten_e: return "5E-10E";
    case DeadlineConfig::mixed: return "E-10E";
  }
  return "?";
}

std::optional<DeadlineConfig> parse_deadline_config(std::string_view text) {
  for (auto c : {DeadlineConfig::e, DeadlineConfig::two_e, DeadlineConfig::five_to_ten_e, DeadlineConfig::mixed})
    if (text == to_string(c)) return c;
  return std::nullopt;
}

namespace {

// mt19937_64 is specified bit for bit by the standard; the std distributions are not, so the
// draws are made here to keep scenarios identical across standard libraries.
class Draw {
 public:
  explicit Draw(std::uint64_t seed) : rng_(seed) {}
  double uniform(double lo, double hi) { return lo + (hi - lo) * static_cast<double>(rng_() >> 11) * 0x1.0p-53; }
  std::size_t index(std::size_t n) { return static_cast<std::size_t>(rng_() % n); }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }

 private:
  std::mt19937_64 rng_;
};

// Dividing by a power of ten (exact in binary) gives the double nearest the decimal, so files
// read 22.7 rather than 22.700000000000003.
double round_to(double value, double decimals_scale) { return std::round(value * decimals_scale) / decimals_scale; }

}  // namespace

Scenario generate_scenario(const ScenarioParams& params, const Fleet& fleet, const DistanceTable& map) {
  std::vector<LocationId> places;
  for (std::size_t i = 0; i < map.size(); ++i)
    if (!map.is_dock(static_cast<LocationId>(i))) places.push_back(static_cast<LocationId>(i));
  if (places.size() < 2) throw std::invalid_argument("scenario: the map needs two service locations");
  double slowest = fleet.classes.front().speed_mps;
  for (const auto& c : fleet.classes) slowest = std::min(slowest, c.speed_mps);

  if (!(params.stat_fraction >= 0 && params.urgent_fraction >= 0 && params.stat_fraction + params.urgent_fraction <= 1))
    throw std::invalid_argument("scenario: the shares of stat and urgent requests must add up to at most 1");
  Draw draw(params.seed);
  Draw priority_draw(params.seed ^ 0x9e3779b97f4a7c15ULL);  // any fixed other stream
  Scenario s;
  s.name = std::string(to_string(params.deadlines)) + "-" + std::to_string(params.requests) + "-seed" +
           std::to_string(params.seed);
  s.params = params;
  double arrival = 0;
  for (std::size_t i = 0; i < params.requests; ++i) {
    arrival += round_to(draw.uniform(0.0, params.max_interarrival_s), 1000);
    ServiceRequest r;
    r.id = static_cast<RequestId>(i + 1);
    r.arrival = seconds_to_millis(arrival);
    r.pickup = places[draw.index(places.size())];
    do r.dropoff = places[draw.index(places.size())];
    while (r.dropoff == r.pickup);
    r.type = static_cast<TypeId>(draw.index(fleet.types.size()));
    double capacity = 0;
    for (const auto& c : fleet.classes)
      if (c.serves(r.type)) capacity = std::max(capacity, c.capacity_kg);
    r.demand_kg = round_to(draw.uniform(1.0, std::max(1.0, params.max_demand_share * capacity)), 10);
    r.earliest = r.arrival + seconds_to_millis(round_to(draw.uniform(0.0, params.max_earliest_delay_s), 1000));
    const double e = map.meters(r.pickup, r.dropoff) / slowest;
    DeadlineConfig config = params.deadlines;
    if (config == DeadlineConfig::mixed)
      config = std::array{DeadlineConfig::e, DeadlineConfig::two_e, DeadlineConfig::five_to_ten_e}[draw.index(3)];
    double factor = 1.0;
    if (config == DeadlineConfig::two_e) factor = 2.0;
    if (config == DeadlineConfig::five_to_ten_e) factor = draw.uniform(5.0, 10.0);
    r.deadline = r.earliest + seconds_to_millis(round_to(factor * e, 1000));
    r.constraint = draw.chance(params.hard_fraction) ? TimeConstraint::hard : TimeConstraint::soft;
    const double share = priority_draw.uniform(0.0, 1.0);
    if (share < params.stat_fraction)
      r.priority = Priority::stat;
    else if (share < params.stat_fraction + params.urgent_fraction)
      r.priority = Priority::urgent;
    s.requests.push_back(r);
  }
  return s;
}

json scenario_to_json(const Scenario& scenario, const Fleet& fleet, const DistanceTable& map) {
  json doc;
  doc["format"] = "hmr-scenario";
  doc["version"] = 1;
  doc["name"] = scenario.name;
  const ScenarioParams& p = scenario.params;
  doc["generator"] = {{"requests", p.requests},
                      {"seed", p.seed},
                      {"deadlines", to_string(p.deadlines)},
                      {"max_interarrival_s", p.max_interarrival_s},
                      {"max_earliest_delay_s", p.max_earliest_delay_s},
                      {"hard_fraction", p.hard_fraction},
                      {"max_demand_share", p.max_demand_share},
                      {"stat_fraction", p.stat_fraction},
                      {"urgent_fraction", p.urgent_fraction}};
  json requests = json::array();
  for (const auto& r : scenario.requests) {
    json j = request_to_json(r, fleet, map);
    j.erase("id");  // ids are given by the server (or the runner) on arrival
    requests.push_back(std::move(j));
  }
  doc["requests"] = std::move(requests);
  return doc;
}

namespace {

// obj[key] when it holds a T (a string, or a number), `fallback` when it is absent; anything else
// is a ValidationError naming the field (json::value would throw a type_error instead: a scenario
// with "version": "1" ended the process).
template <class T>
T optional_field(const json& obj, const std::string& key, T fallback, const std::string& source, const std::string& name) {
  const auto it = obj.find(key);
  if (it == obj.end()) return fallback;
  if constexpr (std::is_arithmetic_v<T>) {
    if (!it->is_number()) throw ValidationError(source, {{name, "must be a number"}});
  } else {
    if (!it->is_string()) throw ValidationError(source, {{name, "must be a string"}});
  }
  return it->get<T>();
}

}  // namespace

Scenario scenario_from_json(const json& doc, const Fleet& fleet, const DistanceTable& map, const std::string& source) {
  std::vector<FieldError> errors;
  if (!doc.is_object() || optional_field<std::string>(doc, "format", "", source, "format") != "hmr-scenario")
    throw ValidationError(source, {{"format", "must be \"hmr-scenario\""}});
  if (optional_field(doc, "version", 0, source, "version") != 1) throw ValidationError(source, {{"version", "must be 1"}});
  Scenario s;
  s.name = optional_field<std::string>(doc, "name", "", source, "name");
  if (auto g = doc.find("generator"); g != doc.end() && g->is_object()) {
    s.params.requests = optional_field(*g, "requests", s.params.requests, source, "generator.requests");
    s.params.seed = optional_field(*g, "seed", s.params.seed, source, "generator.seed");
    s.params.deadlines =
        parse_deadline_config(optional_field<std::string>(*g, "deadlines", "E-10E", source, "generator.deadlines"))
            .value_or(DeadlineConfig::mixed);
    s.params.stat_fraction = optional_field(*g, "stat_fraction", s.params.stat_fraction, source, "generator.stat_fraction");
    s.params.urgent_fraction =
        optional_field(*g, "urgent_fraction", s.params.urgent_fraction, source, "generator.urgent_fraction");
  }
  const auto it = doc.find("requests");
  if (it == doc.end() || !it->is_array()) throw ValidationError(source, {{"requests", "must be an array"}});
  Millis previous = 0;
  for (std::size_t i = 0; i < it->size(); ++i) {
    const std::string path = "requests[" + std::to_string(i) + "]";
    json body = (*it)[i];
    if (!body.is_object() || !body.contains("arrival_time") || !body["arrival_time"].is_number()) {
      errors.push_back({path + ".arrival_time", "is required and must be a number"});
      continue;
    }
    const Millis arrival = seconds_to_millis(body["arrival_time"].get<double>());
    body.erase("arrival_time");
    if (arrival < previous) errors.push_back({path + ".arrival_time", "must not be earlier than the one before"});
    previous = arrival;
    try {
      s.requests.push_back(parse_request(body, static_cast<RequestId>(i + 1), arrival, fleet, map));
    } catch (const ValidationError& e) {
      for (const auto& f : e.errors()) errors.push_back({path + "." + f.field, f.reason});
    }
  }
  if (!errors.empty()) throw ValidationError(source, std::move(errors));
  return s;
}

Scenario load_scenario(const std::filesystem::path& path, const Fleet& fleet, const DistanceTable& map) {
  return scenario_from_json(read_json_file(path), fleet, map, path.string());
}

void save_scenario(const std::filesystem::path& path, const Scenario& scenario, const Fleet& fleet,
                   const DistanceTable& map) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path.string());
  out << scenario_to_json(scenario, fleet, map).dump(1) << '\n';
}

}  // namespace hmr
