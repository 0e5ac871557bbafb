// One client's GET /api/v1/events, as Server-Sent Events text (docs/http_api.md, "Events"):
// at each tick, the trace records after the last one sent, each after the request it changed
// (its whole JSON, as GET /api/v1/requests/{id} answers), then the robots whose state changed.
// Each trace record carries its seq as the event id, so a client reconnecting with
// Last-Event-ID misses nothing and sees nothing twice. Ticks are the caller's (the HTTP
// handler's loop): this class only reads the service.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "hmr/server/request_service.hpp"

namespace hmr::server {

class EventStream {
 public:
  // From trace seq `since` on (exclusive). A device's stream (`scope`, its name) carries only the
  // requests submitted under that name, and their trace records.
  EventStream(const RequestService& service, std::int64_t since, std::optional<std::string> scope);

  // The opening: the reconnect delay and a `hello` event with the fleet's clock and seq.
  std::string opening() const;
  // What happened since the last call; empty when nothing did. At most `max_records` trace
  // records at a time (`backlogged()` says more are waiting).
  std::string next(std::size_t max_records = 500);
  bool backlogged() const { return backlogged_; }

 private:
  bool visible(RequestId id);

  const RequestService& service_;
  std::int64_t since_;
  std::optional<std::string> scope_;
  std::uint64_t robots_version_ = 0;
  bool backlogged_ = false;
  std::map<RequestId, bool> visible_;  // device streams: whose requests are its own
};

}  // namespace hmr::server
