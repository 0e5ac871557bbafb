#include "event_stream.hpp"

#include <vector>

#include "hmr/server/trace_file.hpp"

namespace hmr::server {

using nlohmann::json;

namespace {

// One event; `data` is a single line (compact JSON), as the format wants.
void event(std::string& out, const char* type, const json& data, std::optional<std::int64_t> id = std::nullopt) {
  if (id) out += "id: " + std::to_string(*id) + "\n";
  out += std::string("event: ") + type + "\ndata: ";
  out += data.dump(-1, ' ', false, json::error_handler_t::replace);
  out += "\n\n";
}

}  // namespace

EventStream::EventStream(const RequestService& service, std::int64_t since, std::optional<std::string> scope)
    : service_(service), since_(since), scope_(std::move(scope)) {}

std::string EventStream::opening() const {
  std::string out = "retry: 2000\n\n";
  event(out, "hello",
        {{"seq", since_}, {"time_s", millis_to_seconds(service_.now())}, {"real_time_factor", service_.real_time_factor()}});
  return out;
}

bool EventStream::visible(RequestId id) {
  if (!scope_) return true;
  const auto known = visible_.find(id);
  if (known != visible_.end()) return known->second;
  const auto r = service_.find(id);  // a request's submitter never changes
  return visible_[id] = r && r->submitted_by == scope_;
}

std::string EventStream::next(std::size_t max_records) {
  std::string out;
  const std::vector<TraceEntry> entries = service_.trace(since_, max_records);
  backlogged_ = entries.size() == max_records;
  // Each request changed in this batch is sent once, as it is now, before its last record.
  std::map<RequestId, std::size_t> last_of;
  for (std::size_t i = 0; i < entries.size(); ++i)
    if (entries[i].record.request) last_of[*entries[i].record.request] = i;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const TraceEntry& e = entries[i];
    since_ = e.seq;
    const auto request = e.record.request;
    if (request && !visible(*request)) {
      out += "id: " + std::to_string(e.seq) + "\n\n";  // moves Last-Event-ID on, dispatches nothing
      continue;
    }
    if (!request && scope_) {  // charging and failures: the fleet's, not a device's
      out += "id: " + std::to_string(e.seq) + "\n\n";
      continue;
    }
    if (request && last_of[*request] == i)
      if (const auto r = service_.find(*request)) event(out, "request", to_json(*r));
    event(out, "trace", to_json(e), e.seq);
  }
  const RequestService::RobotChanges changes = service_.robots_since(robots_version_);
  robots_version_ = changes.version;
  if (!changes.robots.empty()) event(out, "robots", changes.robots);
  return out;
}

}  // namespace hmr::server
