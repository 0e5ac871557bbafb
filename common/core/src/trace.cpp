#include "hmr/trace.hpp"

#include <nlohmann/json.hpp>

namespace hmr {

using nlohmann::json;

json to_json(const TraceRecord& r) {
  auto or_null = [](const auto& v) { return v ? json(*v) : json(nullptr); };
  return {{"t", millis_to_seconds(r.t)},
          {"event", r.event},
          {"request", or_null(r.request)},
          {"robot", r.robot ? json(r.robot->str()) : json(nullptr)},
          {"location", or_null(r.location)},
          {"energy_j", or_null(r.energy_j)},
          {"load_kg", or_null(r.load_kg)},
          {"penalty_s", r.penalty ? json(millis_to_seconds(*r.penalty)) : json(nullptr)},
          {"reason", or_null(r.reason)}};
}

void write_trace(std::ostream& out, const std::vector<TraceRecord>& records) {
  for (const auto& r : records) out << to_json(r).dump() << '\n';
}

}  // namespace hmr
