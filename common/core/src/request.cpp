#include "hmr/request.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include <nlohmann/json.hpp>

#include "hmr/validation.hpp"

namespace hmr {

using nlohmann::json;

const char* to_string(TimeConstraint constraint) { return constraint == TimeConstraint::hard ? "hard" : "soft"; }

const char* to_string(Priority priority) {
  switch (priority) {
    case Priority::routine: return "routine";
    case Priority::urgent: return "urgent";
    case Priority::stat: return "stat";
  }
  return "?";
}

std::optional<Priority> parse_priority(std::string_view text) {
  for (auto p : {Priority::routine, Priority::urgent, Priority::stat})
    if (text == to_string(p)) return p;
  return std::nullopt;
}

int priority_weight(Priority priority) {
  switch (priority) {
    case Priority::routine: return 1;
    case Priority::urgent: return 3;
    case Priority::stat: return 10;
  }
  return 1;
}

namespace {

std::string format_number(double value) {
  std::string s = std::to_string(value);
  s.erase(s.find_last_not_of('0') + 1);
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

}  // namespace

ServiceRequest parse_request(const json& body, RequestId id, Millis arrival, const Fleet& fleet,
                             const DistanceTable& map) {
  if (!body.is_object()) throw ValidationError("request", {{"(body)", "must be a JSON object"}});
  std::vector<FieldError> errors;
  ServiceRequest req;
  req.id = id;
  req.arrival = arrival;

  static const std::set<std::string> known = {"pickup",        "dropoff",  "type",      "demand_kg",
                                              "earliest_time", "deadline", "constraint", "priority"};
  for (const auto& [key, value] : body.items())
    if (!known.contains(key)) errors.push_back({key, "is not a field of a service request"});

  if (auto it = body.find("priority"); it != body.end()) {
    const std::optional<Priority> priority = it->is_string() ? parse_priority(it->get<std::string>()) : std::nullopt;
    if (priority)
      req.priority = *priority;
    else
      errors.push_back({"priority", "must be \"stat\", \"urgent\" or \"routine\""});
  }

  auto location = [&](const char* field) {
    auto it = body.find(field);
    if (it == body.end()) {
      errors.push_back({field, "is required"});
    } else if (!it->is_string()) {
      errors.push_back({field, "must be the name of a map location"});
    } else if (const LocationId loc = map.find(it->get<std::string>()); loc == kNoLocation) {
      errors.push_back({field, "'" + it->get<std::string>() + "' is not a location of the map"});
    } else {
      return loc;
    }
    return kNoLocation;
  };
  req.pickup = location("pickup");
  req.dropoff = location("dropoff");

  std::optional<TypeId> type;
  if (auto it = body.find("type"); it == body.end()) {
    errors.push_back({"type", "is required"});
  } else if (!it->is_string() || !(type = fleet.find_type(it->get<std::string>()))) {
    std::string names;
    for (const auto& t : fleet.types) names += (names.empty() ? "" : ", ") + t.name;
    errors.push_back({"type", "must be one of " + names});
  } else {
    req.type = *type;
  }

  auto number = [&](const char* field) -> std::optional<double> {
    auto it = body.find(field);
    if (it == body.end()) return std::nullopt;
    if (!it->is_number() || !std::isfinite(it->get<double>())) {
      errors.push_back({field, "must be a number"});
      return std::nullopt;
    }
    return it->get<double>();
  };

  const auto demand = number("demand_kg");
  if (!body.contains("demand_kg")) {
    errors.push_back({"demand_kg", "is required"});
  } else if (demand) {
    if (*demand < 0) {
      errors.push_back({"demand_kg", "must not be negative"});
    } else if (type) {
      // Eqs. 6 and 9 together: some class must both serve the type and carry the demand.
      double largest = 0;
      for (const auto& c : fleet.classes)
        if (c.serves(*type)) largest = std::max(largest, c.capacity_kg);
      if (largest == 0)
        errors.push_back({"type", "no robot class serves " + fleet.types[*type].name});
      else if (*demand > largest)
        errors.push_back({"demand_kg", format_number(*demand) + " kg exceeds the capacity of every class serving " +
                                           fleet.types[*type].name + " (largest " + format_number(largest) + " kg)"});
    }
    req.demand_kg = demand.value_or(0);
  }

  const auto earliest = number("earliest_time");
  if (earliest && *earliest < 0) errors.push_back({"earliest_time", "must not be negative"});
  req.earliest = earliest ? seconds_to_millis(*earliest) : arrival;

  const auto deadline = number("deadline");
  if (!body.contains("deadline")) {
    errors.push_back({"deadline", "is required"});
  } else if (deadline) {
    req.deadline = seconds_to_millis(*deadline);
    if (req.deadline <= arrival)
      errors.push_back({"deadline", "must be later than the arrival time (" + format_number(millis_to_seconds(arrival)) + " s)"});
    else if (req.deadline <= req.earliest)
      errors.push_back({"deadline", "must be later than earliest_time (" + format_number(millis_to_seconds(req.earliest)) + " s)"});
  }

  if (auto it = body.find("constraint"); it == body.end()) {
    errors.push_back({"constraint", "is required"});
  } else if (*it == "hard") {
    req.constraint = TimeConstraint::hard;
  } else if (*it == "soft") {
    req.constraint = TimeConstraint::soft;
  } else {
    errors.push_back({"constraint", "must be \"hard\" or \"soft\""});
  }

  if (!errors.empty()) throw ValidationError("request", std::move(errors));
  return req;
}

json request_to_json(const ServiceRequest& request, const Fleet& fleet, const DistanceTable& map) {
  return {{"id", request.id},
          {"pickup", map.name(request.pickup)},
          {"dropoff", map.name(request.dropoff)},
          {"type", fleet.types.at(request.type).name},
          {"demand_kg", request.demand_kg},
          {"arrival_time", millis_to_seconds(request.arrival)},
          {"earliest_time", millis_to_seconds(request.earliest)},
          {"deadline", millis_to_seconds(request.deadline)},
          {"constraint", to_string(request.constraint)},
          {"priority", to_string(request.priority)}};
}

}  // namespace hmr
