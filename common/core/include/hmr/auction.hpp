// Who runs the auction of a request (algorithm 2) and who wins it (algorithm 4).
#pragma once

#include <optional>
#include <vector>

#include "hmr/bid.hpp"
#include "hmr/fleet.hpp"
#include "hmr/request.hpp"

namespace hmr {

// The paper compares total schedule penalties; comparing what a request adds (marginal) does
// not punish a robot for lateness it already has. docs/model.md discusses both.
enum class PenaltyBasis { total, marginal };

struct WinnerRule {
  PenaltyBasis penalty = PenaltyBasis::total;
};

// Algorithm 4 as a strict lexicographic order: a feasible bid beats an infinite one; then lower
// penalty, then lower η (keep versatile robots for requests only they can serve), then lower
// remaining energy (keep charged robots for later), then the lower robot id (class, index) so
// every agent picks the same winner from the same bids.
bool outbids(const Bid& a, const Bid& b, const WinnerRule& rule = {});

// Index of the winning bid, or nothing when every bid is infinite (the request is rejected).
std::optional<std::size_t> select_winner(const std::vector<Bid>& bids, const WinnerRule& rule = {});

// Bidding stages, so that an auction hears from fewer robots without changing its winner.
// Algorithm 4 ranks feasible bids by penalty, then by eta, and no total penalty is below 0
// (docs/model.md). So when the best bid from the serving classes of least eta (stage 0) is
// feasible and has no penalty, no robot of another class can beat it; only otherwise are the
// other serving classes (stage 1) asked. With PenaltyBasis::marginal stage 1 is always asked.
inline constexpr unsigned kBiddingStages = 2;
std::vector<int> bidding_classes(const Fleet& fleet, TypeId type, unsigned stage);
bool bids_in_stage(const Fleet& fleet, TypeId type, int robot_class, unsigned stage);
// Whether `best`, the best bid of stage 0 and whatever else came in, beats every bid stage 1
// could bring.
bool settles_first_stage(const Bid& best, const Fleet& fleet, TypeId type, const WinnerRule& rule = {});

// Algorithm 2: class X = j mod m, robot Y = ⌊j / m⌋ mod |R_X|.
RobotId auctioneer(RequestId j, const Fleet& fleet);

// The designated auctioneer first, then who takes over when it is not alive: the following
// robots of its class (wrapping), then those of the next classes, each starting at the same
// index. Every agent derives the same order, so the first live robot in it runs the auction.
std::vector<RobotId> auctioneer_succession(RequestId j, const Fleet& fleet);

}  // namespace hmr
