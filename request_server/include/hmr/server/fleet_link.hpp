// The boundary between the request server and the robots: what the server needs from the
// fleet's side, nothing DDS-specific. The DDS implementation publishes hmr_msg::ServiceRequest
// and hmr_msg::RequestCancel (idl/hmr_fleet.idl) and reads the simulation clock; what the
// fleet reports comes back through RequestService's on_* entry points.
//
// The server calls a link with its change lock held, in commit order (so a cancel is never
// published before the request it cancels). A link must therefore not call back into the
// RequestService from inside these functions, and should not block for long.
#pragma once

#include <chrono>

#include "hmr/request.hpp"
#include "hmr/time.hpp"

namespace hmr::server {

class FleetLink {
 public:
  virtual ~FleetLink() = default;
  // Offer a request to the robots: new, re-published after a restart, or back in the queue
  // after its robot dropped it. The same request may be published more than once.
  virtual void publish_request(const ServiceRequest& request) = 0;
  // A request just accepted, offered for the first time. A link may hurry it to the robots that
  // act on it first and tell the rest later (the DDS link does: docs/protocol.md).
  virtual void announce_request(const ServiceRequest& request) { publish_request(request); }
  // A user cancelled it at `t`; its robot drops it if not yet picked up.
  virtual void publish_cancel(RequestId id, Millis t) = 0;
  // The request is resolved (completed, rejected or cancelled): stop offering it.
  virtual void retract(RequestId id) = 0;
  // The fleet's current simulation time: arrival times are stamped with it.
  virtual Millis now() const = 0;
  // Simulated seconds per wall second (clients pace themselves by it).
  virtual double real_time_factor() const { return 1.0; }
};

// The link of `request_server --standalone` and of the server's tests: no robots, so publishing
// goes nowhere, and the clock is a steady clock that starts at `start` (the latest time in the
// database, so simulation time never runs backwards across a restart).
class StandaloneLink : public FleetLink {
 public:
  explicit StandaloneLink(Millis start = 0);
  void publish_request(const ServiceRequest&) override {}
  void publish_cancel(RequestId, Millis) override {}
  void retract(RequestId) override {}
  Millis now() const override;

 private:
  Millis start_;
  std::chrono::steady_clock::time_point origin_;
};

}  // namespace hmr::server
