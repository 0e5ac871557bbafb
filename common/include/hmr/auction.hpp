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

// Algorithm 2: class X = j mod m, robot Y = ⌊j / m⌋ mod |R_X|.
RobotId auctioneer(RequestId j, const Fleet& fleet);

// The designated auctioneer first, then who takes over when it is not alive: the following
// robots of its class (wrapping), then those of the next classes, each starting at the same
// index. Every agent derives the same order, so the first live robot in it runs the auction.
std::vector<RobotId> auctioneer_succession(RequestId j, const Fleet& fleet);

}  // namespace hmr
