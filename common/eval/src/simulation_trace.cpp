#include "hmr/eval/simulation_trace.hpp"

#include <algorithm>

namespace hmr {

std::vector<TraceRecord> simulation_trace(const std::vector<ServiceRequest>& requests, const SimulationResult& result,
                                          const DistanceTable& map) {
  std::vector<TraceRecord> out;
  for (std::size_t i = 0; i < requests.size() && i < result.outcomes.size(); ++i) {
    const ServiceRequest& req = requests[i];
    const RequestOutcome& o = result.outcomes[i];
    out.push_back({req.arrival, "received", req.id, {}, map.name(req.pickup), {}, {}, {}, {}});
    if (o.state == RequestOutcome::State::rejected)
      out.push_back({req.arrival, "rejected", req.id, {}, {}, {}, {}, {}, std::string(to_string(o.reason))});
    else
      out.push_back({o.awarded, "awarded", req.id, o.robot, {}, {}, {}, {}, {}});
  }
  for (const RobotEvent& e : result.events) {
    TraceRecord r{e.event.time, to_string(e.event.kind), {}, e.robot, map.name(e.event.location),
                  e.event.energy_j, e.event.load_kg, {}, {}};
    if (e.event.request >= 0) r.request = e.event.request;
    if (e.event.kind == ExecutionEvent::Kind::delivered) r.penalty = e.event.penalty;
    out.push_back(std::move(r));
  }
  std::stable_sort(out.begin(), out.end(), [](const TraceRecord& a, const TraceRecord& b) { return a.t < b.t; });
  return out;
}

}  // namespace hmr
