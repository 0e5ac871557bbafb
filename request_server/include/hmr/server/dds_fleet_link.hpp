// The request server's link to the robots over Cyclone DDS: publishes requests and
// cancellations, follows the world's clock, and feeds what the fleet reports (awards, task
// events, robot states) into the RequestService from a thread of its own. Topics and QoS:
// docs/protocol.md.
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "hmr/dds/entities.hpp"
#include "hmr/dds/fleet_clock.hpp"
#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/server/fleet_link.hpp"

namespace hmr::server {

class RequestService;

class DdsFleetLink : public FleetLink {
 public:
  // `start`: the fleet time to count from until the world's clock is heard (the latest time in
  // the database, so arrival times never go backwards across a restart).
  // `dds_security`: the credentials folder of DDS Security (empty: plain DDS).
  DdsFleetLink(std::uint32_t domain, const Fleet& fleet, const DistanceTable& map, Millis start,
               const std::filesystem::path& dds_security = {});
  ~DdsFleetLink() override;

  // Starts delivering the fleet's messages to `service` (call once, after it exists).
  void attach(RequestService& service);

  void publish_request(const ServiceRequest& request) override;
  // A notice to the request's first bidders and its auctioneer now; hmr/requests for the whole
  // fleet once its award is heard, or after `kAnnounceDelay` (a successor auctioneer, which
  // the notice did not reach, learns it then).
  void announce_request(const ServiceRequest& request) override;
  static constexpr std::chrono::milliseconds kAnnounceDelay{200};
  void publish_cancel(RequestId id, Millis t) override;
  void retract(RequestId id) override;
  Millis now() const override;
  // Until the world's clock is heard (after attach), or the timeout: true if it was. A server
  // that answered before would stamp arrivals with the time it counts on from its database.
  bool wait_for_world(std::chrono::milliseconds timeout) const;
  double real_time_factor() const override;

 private:
  // What it takes, without the messages no fleet could send (hmr/msg/checks.hpp), each logged.
  template <class M>
  std::vector<M> plausible(std::vector<M> taken) const;
  void receive(RequestService& service);
  // Writes what announce_request held back: `id`'s now (its award came), the rest when due.
  void publish_held(std::optional<RequestId> id);

  struct Held {
    msg::ServiceRequest message;
    std::chrono::steady_clock::time_point due;
  };

  const Fleet& fleet_;
  const DistanceTable& map_;
  dds::Participant participant_;
  dds::Writer<msg::ServiceRequest> requests_;
  std::map<std::string, dds::Writer<msg::RequestNotice>> notices_;  // by partition
  dds::Writer<msg::RequestCancel> cancels_;
  dds::Reader<msg::Award> awards_;
  dds::Reader<msg::TaskEvent> events_;
  dds::Reader<msg::RobotState> states_;
  dds::Reader<msg::Clock> clocks_;
  dds::GuardCondition stop_;
  std::mutex held_mutex_;  // a leaf: nothing else is locked or called while it is held
  std::map<RequestId, Held> held_;
  mutable std::mutex clock_mutex_;
  FleetClock clock_;
  Millis start_;
  std::thread receiver_;
};

}  // namespace hmr::server
