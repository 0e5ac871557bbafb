#include "hmr/agent/routing.hpp"

#include "hmr/auction.hpp"

namespace hmr::agent {

const std::string& addressee(const msg::Bid& bid) { return bid.auctioneer; }
const std::string& addressee(const msg::Offer& offer) { return offer.robot; }
const std::string& addressee(const msg::AwardReply& reply) { return reply.auctioneer; }

bool Routing::bids_in_stage(const std::string& type_name, unsigned stage) const {
  const auto type = fleet_.find_type(type_name);
  return type && hmr::bids_in_stage(fleet_, *type, self_.cls, stage);
}

bool Routing::wakes_for(const msg::ServiceRequest& request) const {
  return request.id >= 0 && (auctioneer(request.id, fleet_) == self_ || bids_in_stage(request.type, 0));
}

bool Routing::asked(const msg::AuctionCall& call) const {
  return call.auctioneer != self_.str() && bids_in_stage(call.request.type, call.stage);
}

std::optional<Route> Routing::to_fleet_robot(const std::string& name, Reach reach) const {
  const auto robot = RobotId::parse(name);
  if (!robot || !fleet_.contains(*robot)) return std::nullopt;
  return Route{*robot, reach};
}

std::optional<Route> Routing::route(const msg::Bid& bid) const {
  return to_fleet_robot(addressee(bid), Reach::bid_group);
}
std::optional<Route> Routing::route(const msg::Offer& offer) const {
  return to_fleet_robot(addressee(offer), Reach::class_partition);
}
std::optional<Route> Routing::route(const msg::AwardReply& reply) const {
  return to_fleet_robot(addressee(reply), Reach::class_partition);
}

}  // namespace hmr::agent
