#include "hmr/auction.hpp"

#include <algorithm>
#include <stdexcept>
#include <tuple>

namespace hmr {

bool outbids(const Bid& a, const Bid& b, const WinnerRule& rule) {
  if (a.feasible() != b.feasible()) return a.feasible();
  if (!a.feasible()) return a.robot < b.robot;
  const Millis pa = rule.penalty == PenaltyBasis::total ? a.penalty : a.marginal_penalty;
  const Millis pb = rule.penalty == PenaltyBasis::total ? b.penalty : b.marginal_penalty;
  return std::tie(pa, a.efficiency, a.remaining_energy_j, a.robot) <
         std::tie(pb, b.efficiency, b.remaining_energy_j, b.robot);
}

std::optional<std::size_t> select_winner(const std::vector<Bid>& bids, const WinnerRule& rule) {
  std::optional<std::size_t> best;
  for (std::size_t i = 0; i < bids.size(); ++i) {
    if (!bids[i].feasible()) continue;
    if (!best || outbids(bids[i], bids[*best], rule)) best = i;
  }
  return best;
}

std::vector<int> bidding_classes(const Fleet& fleet, TypeId type, unsigned stage) {
  std::optional<double> least;
  for (int c = 0; c < static_cast<int>(fleet.classes.size()); ++c)
    if (fleet.robot_class(c).serves(type)) least = std::min(least.value_or(fleet.efficiency(c)), fleet.efficiency(c));
  std::vector<int> classes;
  for (int c = 0; c < static_cast<int>(fleet.classes.size()); ++c)
    if (fleet.robot_class(c).serves(type) && (fleet.efficiency(c) == *least) == (stage == 0)) classes.push_back(c);
  return classes;
}

bool bids_in_stage(const Fleet& fleet, TypeId type, int robot_class, unsigned stage) {
  const auto classes = bidding_classes(fleet, type, stage);
  return std::find(classes.begin(), classes.end(), robot_class) != classes.end();
}

bool settles_first_stage(const Bid& best, const Fleet& fleet, TypeId type, const WinnerRule& rule) {
  // What a request adds to a schedule has no such floor shown: marginal auctions ask everyone.
  if (rule.penalty != PenaltyBasis::total || !best.feasible() || best.penalty > 0) return false;
  return bids_in_stage(fleet, type, best.robot.cls, 0);
}

RobotId auctioneer(RequestId j, const Fleet& fleet) {
  if (j < 0) throw std::invalid_argument("request ids are not negative");
  const auto m = static_cast<RequestId>(fleet.classes.size());
  const auto x = static_cast<int>(j % m);
  const auto z = j / m;
  const auto y = static_cast<int>(z % fleet.robot_class(x).robot_count);
  return {x, y};
}

std::vector<RobotId> auctioneer_succession(RequestId j, const Fleet& fleet) {
  const RobotId first = auctioneer(j, fleet);
  const int m = static_cast<int>(fleet.classes.size());
  std::vector<RobotId> order;
  order.reserve(fleet.robot_count());
  for (int k = 0; k < m; ++k) {
    const int cls = (first.cls + k) % m;
    const int count = fleet.robot_class(cls).robot_count;
    for (int r = 0; r < count; ++r) order.push_back({cls, (first.index + r) % count});
  }
  return order;
}

}  // namespace hmr
