// Receivers distrust what they receive: whether a message of the fleet's topics can be true of
// this fleet and map. Every process checks each message it takes before acting on it and drops
// an implausible one with one log line (docs/protocol.md, "Receivers distrust messages"):
// robots and places it names exist, ids and times are in range, numbers are finite, energies
// and loads fit the robot's class. What only a receiver's state can judge (an award from the
// auctioneer of a round that exists, a reply to an offer it made) stays with the receiver.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "hmr/distance_table.hpp"
#include "hmr/fleet.hpp"
#include "hmr/msg/messages.hpp"

namespace hmr::msg {

// The latest time a message may carry: ten years of fleet time, in ms. Later is a forgery or
// a corruption, and would overflow sums of times.
inline constexpr std::int64_t kLatestPlausibleMs = 10LL * 365 * 24 * 3600 * 1000;

// Why the message cannot be true of `fleet` and `map`; empty when it may be.
std::string implausible(const ServiceRequest& m, const Fleet& fleet, const DistanceTable& map);
std::string implausible(const RequestNotice& m, const Fleet& fleet, const DistanceTable& map);
std::string implausible(const RequestCancel& m, const Fleet& fleet, const DistanceTable& map);
std::string implausible(const AuctionCall& m, const Fleet& fleet, const DistanceTable& map);
std::string implausible(const Bid& m, const Fleet& fleet, const DistanceTable& map);
std::string implausible(const Offer& m, const Fleet& fleet, const DistanceTable& map);
std::string implausible(const Award& m, const Fleet& fleet, const DistanceTable& map);
std::string implausible(const AwardReply& m, const Fleet& fleet, const DistanceTable& map);
std::string implausible(const TaskEvent& m, const Fleet& fleet, const DistanceTable& map);
std::string implausible(const LegRecord& m, const Fleet& fleet, const DistanceTable& map);
std::string implausible(const RobotState& m, const Fleet& fleet, const DistanceTable& map);
std::string implausible(const MotionCommand& m, const Fleet& fleet, const DistanceTable& map);
std::string implausible(const RobotPresence& m, const Fleet& fleet, const DistanceTable& map);
std::string implausible(const WorldRobot& m, const Fleet& fleet, const DistanceTable& map);
std::string implausible(const Clock& m, const Fleet& fleet, const DistanceTable& map);

// The plausible ones of `taken`, in order; each other one is logged ("dropped <what>: <why>").
template <class M>
std::vector<M> plausible(std::vector<M> taken, const Fleet& fleet, const DistanceTable& map,
                         const std::function<void(const std::string&)>& log) {
  std::vector<M> kept;
  kept.reserve(taken.size());
  for (M& m : taken) {
    if (const std::string why = implausible(m, fleet, map); !why.empty())
      log("dropped " + why);
    else
      kept.push_back(std::move(m));
  }
  return kept;
}

}  // namespace hmr::msg
