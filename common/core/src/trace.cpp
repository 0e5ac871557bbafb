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

namespace {

std::optional<TraceRecord> from_json(const json& j) {
  if (!j.is_object() || !j.contains("t") || !j["t"].is_number() || !j.contains("event") || !j["event"].is_string())
    return std::nullopt;
  TraceRecord r;
  r.t = seconds_to_millis(j["t"].get<double>());
  r.event = j["event"].get<std::string>();
  const auto number = [&](const char* key) -> const json* {
    const auto it = j.find(key);
    return it != j.end() && it->is_number() ? &*it : nullptr;
  };
  const auto text = [&](const char* key) -> std::optional<std::string> {
    const auto it = j.find(key);
    return it != j.end() && it->is_string() ? std::optional(it->get<std::string>()) : std::nullopt;
  };
  if (const json* v = number("request")) r.request = v->get<RequestId>();
  if (const auto robot = text("robot")) r.robot = RobotId::parse(*robot);
  r.location = text("location");
  if (const json* v = number("energy_j")) r.energy_j = v->get<double>();
  if (const json* v = number("load_kg")) r.load_kg = v->get<double>();
  if (const json* v = number("penalty_s")) r.penalty = seconds_to_millis(v->get<double>());
  r.reason = text("reason");
  return r;
}

}  // namespace

std::vector<TraceRecord> read_trace(std::istream& in) {
  std::vector<TraceRecord> records;
  std::string line;
  while (std::getline(in, line)) {
    const json j = json::parse(line, nullptr, false);
    if (j.is_discarded()) continue;
    if (auto r = from_json(j)) records.push_back(std::move(*r));
  }
  return records;
}

}  // namespace hmr
