// The server's view of the fleet as Prometheus metrics (text exposition format 0.0.4), served at
// /metrics: the queue by status, type and rejection reason, allocation latency and delivery
// lateness, the robots, and the HTTP API itself. Names and meanings: docs/operations.md, "Metrics".
//
// The queue's figures are read from the store at each scrape (one GROUP BY each), so they are
// the database's, across restarts; robots are the states last heard; HTTP counts are this
// process's since it started.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <tuple>

#include "hmr/server/request_service.hpp"

namespace hmr::server {

// Answered HTTP requests by route (its pattern as documented, e.g. /api/v1/requests/{id}), method
// and status code. Thread-safe.
class HttpMetrics {
 public:
  void count(const std::string& route, const std::string& method, int status);
  using Key = std::tuple<std::string, std::string, int>;
  std::map<Key, std::uint64_t> snapshot() const;

 private:
  mutable std::mutex mutex_;
  std::map<Key, std::uint64_t> counts_;
};

struct ServerGauges {
  std::size_t event_streams = 0;  // open /api/v1/events connections
  std::size_t in_flight = 0;      // requests being handled
};

// The whole exposition, ready to send as text/plain; version=0.0.4.
std::string render_metrics(const RequestService& service, const HttpMetrics& http, const ServerGauges& gauges);

}  // namespace hmr::server
