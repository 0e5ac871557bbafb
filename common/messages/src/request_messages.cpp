#include "hmr/msg/request_messages.hpp"

namespace hmr {

msg::ServiceRequest to_message(const ServiceRequest& r, const Fleet& fleet, const DistanceTable& map) {
  return {r.id,        map.name(r.pickup), map.name(r.dropoff), fleet.types.at(r.type).name,
          r.demand_kg, r.arrival,          r.earliest,          r.deadline,
          r.hard() ? msg::TimeConstraint::HARD : msg::TimeConstraint::SOFT};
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
  r.constraint = m.constraint == msg::TimeConstraint::HARD ? TimeConstraint::hard : TimeConstraint::soft;
  return r;
}

msg::Infeasibility to_message(Infeasibility reason) {
  switch (reason) {
    case Infeasibility::none: return msg::Infeasibility::FEASIBLE;
    case Infeasibility::type: return msg::Infeasibility::TYPE_NOT_SERVED;
    case Infeasibility::capacity: return msg::Infeasibility::CAPACITY;
    case Infeasibility::energy: return msg::Infeasibility::ENERGY;
    case Infeasibility::deadline: return msg::Infeasibility::DEADLINE;
  }
  return msg::Infeasibility::TYPE_NOT_SERVED;
}

Infeasibility from_message(msg::Infeasibility reason) {
  switch (reason) {
    case msg::Infeasibility::FEASIBLE: return Infeasibility::none;
    case msg::Infeasibility::TYPE_NOT_SERVED: return Infeasibility::type;
    case msg::Infeasibility::CAPACITY: return Infeasibility::capacity;
    case msg::Infeasibility::ENERGY: return Infeasibility::energy;
    case msg::Infeasibility::DEADLINE: return Infeasibility::deadline;
  }
  return Infeasibility::type;
}

}  // namespace hmr
