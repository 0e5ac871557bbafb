// The lifecycle trace: one JSON object a line (docs/trace.md). The request server writes it for
// the live fleet and the simulators write the same records, so one tool reads both.
#pragma once

#include <optional>
#include <istream>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hmr/fleet.hpp"
#include "hmr/request.hpp"
#include "hmr/time.hpp"

namespace hmr {

struct TraceRecord {
  Millis t = 0;
  std::string event;  // received, awarded, rejected, picked_up, delivered, cancelled, charge_start, ...
  std::optional<RequestId> request;
  std::optional<RobotId> robot;
  std::optional<std::string> location;
  std::optional<double> energy_j, load_kg;
  std::optional<Millis> penalty;
  std::optional<std::string> reason;  // rejected: why no robot could take it
};

// Absent optionals are written as null so every line has every key.
nlohmann::json to_json(const TraceRecord& record);
void write_trace(std::ostream& out, const std::vector<TraceRecord>& records);
// The lines of a trace, as written; a line that is not a record (one a crash cut short) is
// skipped. Unknown keys (the server's `seq`) are ignored.
std::vector<TraceRecord> read_trace(std::istream& in);

}  // namespace hmr
