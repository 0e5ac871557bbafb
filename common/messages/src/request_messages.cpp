#include "hmr/msg/request_messages.hpp"

namespace hmr {

msg::ServiceRequest to_message(const ServiceRequest& r, const Fleet& fleet, const DistanceTable& map) {
  return {r.id,        map.name(r.pickup), map.name(r.dropoff), fleet.types.at(r.type).name,
          r.demand_kg, r.arrival,          r.earliest,          r.deadline,  r.constraint, r.priority};
}

std::optional<ServiceRequest> from_message(const msg::ServiceRequest& m, const Fleet& fleet, const DistanceTable& map) {
  const auto type = fleet.find_type(m.type);
  ServiceRequest r;
  r.id = m.id;
  r.pickup = map.find(m.pickup);
  r.dropoff = map.find(m.dropoff);
  if (!type || r.pickup == kNoLocation || r.dropoff == kNoLocation) return std::nullopt;
  r.type = *type;
  r.demand_kg = m.demand_kg;
  r.arrival = m.arrival_ms;
  r.earliest = m.earliest_ms;
  r.deadline = m.deadline_ms;
  r.constraint = m.constraint;
  r.priority = m.priority;
  return r;
}

}  // namespace hmr
