// What the agent's DDS node decides about messages, without DDS: which incoming samples wake
// this robot at once (its readers' filters) and where each answer it writes goes. Partitions are
// named by hmr/dds/topics.hpp; here only whose partition and which of its two kinds
// (docs/protocol.md, "Who wakes for what" and "hmr/bids").
#pragma once

#include <optional>
#include <string>

#include "hmr/fleet.hpp"
#include "hmr/msg/messages.hpp"

namespace hmr::agent {

// The partition of its addressee a message travels in: the addressee's class partition
// ("auctioneers/CL1"), or its bid group's within the class ("auctioneers/CL1/G2").
enum class Reach { class_partition, bid_group };

struct Route {
  RobotId to;
  Reach reach = Reach::class_partition;
  bool operator==(const Route&) const = default;
};

// Whom a message is for: a bid's and a reply's auctioneer, an offer's winner.
const std::string& addressee(const msg::Bid& bid);
const std::string& addressee(const msg::Offer& offer);
const std::string& addressee(const msg::AwardReply& reply);

class Routing {
 public:
  Routing(const Fleet& fleet, RobotId self) : fleet_(fleet), self_(self) {}

  // A request this robot is algorithm 2's auctioneer of, or bids on in the first stage.
  bool wakes_for(const msg::ServiceRequest& request) const;
  bool wakes_for(const msg::RequestNotice& notice) const { return wakes_for(notice.request); }
  // Another robot's call for bids that asks this robot's class (in the call's stage).
  bool asked(const msg::AuctionCall& call) const;

  // Bids, the one message of an auction every robot sends, go to their auctioneer's bid group;
  // offers and replies, one of each per auction, to their addressee's class. None when the
  // addressee is not a robot of the fleet (a misconfigured peer has no partition to be answered in).
  std::optional<Route> route(const msg::Bid& bid) const;
  std::optional<Route> route(const msg::Offer& offer) const;
  std::optional<Route> route(const msg::AwardReply& reply) const;

  RobotId self() const { return self_; }

 private:
  bool bids_in_stage(const std::string& type_name, unsigned stage) const;
  std::optional<Route> to_fleet_robot(const std::string& name, Reach reach) const;

  const Fleet& fleet_;
  RobotId self_;
};

}  // namespace hmr::agent
