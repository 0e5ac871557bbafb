#include "hmr/eval/allocation_policies.hpp"

#include <algorithm>
#include <limits>
#include <random>
#include <tuple>
#include <vector>

namespace hmr {

namespace {

bool capable(const RobotExecution& robot, const ServiceRequest& request) {
  return robot.planner().robot_class().serves(request.type);
}

// Capacity once the request is appended: the whole list (eq. 7 as written), or on board, where
// an appended request travels alone.
bool fits_capacity(const RobotExecution& robot, const ServiceRequest& request) {
  const RobotPlanner& planner = robot.planner();
  double load = request.demand_kg;
  if (planner.options().capacity == CapacityRule::whole_list)
    for (const ScheduledRequest& e : robot.srl()) load += e.request.demand_kg;
  return load <= planner.robot_class().capacity_kg;
}

// A rejection names the largest reason any robot gave (type < capacity < energy < deadline).
Infeasibility worst_reason(Infeasibility so_far, const Bid& bid) { return std::max(so_far, bid.status); }

}  // namespace

Allocation AuctionPolicy::allocate(Millis now, const ServiceRequest& request,
                                   std::span<const RobotExecution> robots) const {
  std::vector<Bid> bids(robots.size());
  for (std::size_t i = 0; i < robots.size(); ++i) bids[i] = robots[i].bid(now, request, method_);
  if (const auto winner = select_winner(bids, winner_)) return Allocation::to(*winner, bids[*winner]);
  Infeasibility reason = Infeasibility::type;
  for (const Bid& b : bids) reason = worst_reason(reason, b);
  return Allocation::rejected(reason);
}

Allocation PlusPolicy::allocate(Millis now, const ServiceRequest& request,
                                std::span<const RobotExecution> robots) const {
  const WinnerRule rule{options_.penalty};
  std::vector<Bid> bids(robots.size());
  for (std::size_t i = 0; i < robots.size(); ++i) bids[i] = robots[i].bid(now, request, method_);
  const auto winner = select_winner(bids, rule);
  if (winner && (!options_.relocate || bids[*winner].marginal_penalty == 0))
    return Allocation::to(*winner, bids[*winner]);
  if (!winner && !options_.rescue) {
    Infeasibility reason = Infeasibility::type;
    for (const Bid& b : bids) reason = worst_reason(reason, b);
    return Allocation::rejected(reason);
  }

  // The move must add less penalty to the fleet than awarding the request directly.
  const Millis budget = winner ? bids[*winner].marginal_penalty : kNever;
  struct Move {
    Millis cost = kNever;  // fleet penalty added: the new request's, the moved one's, less what r saves
    std::size_t r = 0, s = 0;
    RequestId moved = 0;
    Bid new_bid, moved_bid;
  };
  std::optional<Move> best;
  std::vector<Bid> moved_bids(robots.size());
  for (std::size_t r = 0; r < robots.size(); ++r) {
    const RobotExecution& robot = robots[r];
    if (!capable(robot, request)) continue;
    for (const ScheduledRequest& entry : robot.srl()) {
      const auto swap = robot.bid_without(now, request, entry.request.id, method_);
      if (!swap) continue;  // on board, or cancel() could not re-plan without it
      // The moved request adds at least 0 where it goes.
      const Millis floor = swap->floor();
      if (floor >= budget || (best && floor >= best->cost)) continue;
      const ServiceRequest& moved = entry.request;
      for (std::size_t s = 0; s < robots.size(); ++s)
        moved_bids[s] = s == r ? Bid{} : robots[s].bid(now, moved, method_);
      const auto home = select_winner(moved_bids, rule);
      if (!home) continue;
      const Millis cost = floor + moved_bids[*home].marginal_penalty;
      if (cost >= budget || (best && cost >= best->cost)) continue;
      best = Move{cost, r, *home, moved.id, swap->bid, moved_bids[*home]};
    }
  }
  if (best) {
    Allocation a = Allocation::to(best->r, best->new_bid);
    a.transfers.push_back({best->moved, best->r, best->s, best->moved_bid});
    return a;
  }
  if (winner) return Allocation::to(*winner, bids[*winner]);
  Infeasibility reason = Infeasibility::type;
  for (const Bid& b : bids) reason = worst_reason(reason, b);
  return Allocation::rejected(reason);
}

Allocation EepiPolicy::allocate(Millis now, const ServiceRequest& request,
                                std::span<const RobotExecution> robots) const {
  // EEPI's cost key: estimated on time first; then, on time, the least slack to the deadline
  // (start aligned with the deadline: robots free early stay free for tighter requests), late,
  // the earliest completion; then the shortest travel to the pickup; then the robot order.
  using Key = std::tuple<bool, Millis, Millis, std::size_t>;
  std::optional<Key> best;
  Infeasibility nobody = Infeasibility::type;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const RobotExecution& robot = robots[i];
    if (!capable(robot, request)) continue;
    if (!fits_capacity(robot, request)) {
      nobody = Infeasibility::capacity;
      continue;
    }
    const RobotPlanner& planner = robot.planner();
    const LocationId from = robot.plan().empty() ? robot.location() : robot.plan().back().to;
    const Millis ready = std::max(now, robot.plan_end());
    const Millis travel = planner.leg_time(from, request.pickup);
    const Millis start = std::max(ready + travel, request.earliest);
    const Millis completion = start + planner.leg_time(request.pickup, request.dropoff);
    const Millis due = request.deadline - (request.hard() ? planner.options().hard_deadline_margin : 0);
    const bool late = completion > due;
    const Key key{late, late ? completion : due - completion, travel, i};
    if (!best || key < *best) best = key;
  }
  if (!best) return Allocation::rejected(nobody);
  const auto [late, unused_time, unused_travel, chosen] = *best;
  if (late && request.hard()) return Allocation::rejected(Infeasibility::deadline);
  // The assignment is final: the chosen robot either fits the request at the end of its plan
  // (real legs, charging, capacity, deadline) or the request is rejected.
  const Bid bid = robots[chosen].bid(now, request, method_, InsertionRule::append);
  return bid.feasible() ? Allocation::to(chosen, bid) : Allocation::rejected(bid.status);
}

namespace {

// Own draws from the standard's fully specified engine: the same stream with any library.
class Draws {
 public:
  explicit Draws(std::uint64_t seed) : engine_(seed) {}
  std::uint64_t below(std::uint64_t n) { return engine_() % n; }
  double unit() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

 private:
  std::mt19937_64 engine_;
};

// splitmix64's finaliser: nearby request ids give unrelated streams.
std::uint64_t mix(std::uint64_t seed, std::uint64_t id) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (id + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace

Allocation GeneticPolicy::allocate(Millis now, const ServiceRequest& request,
                                   std::span<const RobotExecution> robots) const {
  std::vector<std::size_t> candidates;
  for (std::size_t i = 0; i < robots.size(); ++i)
    if (capable(robots[i], request)) candidates.push_back(i);
  if (candidates.empty()) return Allocation::rejected(Infeasibility::type);

  // Binary chromosome: the index of a candidate robot (taken modulo their number).
  const std::size_t n = candidates.size();
  std::size_t bits = 1;
  while ((std::size_t{1} << bits) < n) ++bits;
  using Chromosome = std::uint32_t;
  const Chromosome all_bits = static_cast<Chromosome>((std::uint64_t{1} << bits) - 1);

  // Fitness of each candidate evaluated at most once: the GA's cost is its distinct bids.
  constexpr double kInfeasible = std::numeric_limits<double>::infinity();
  std::vector<std::optional<Bid>> bids(n);
  Infeasibility reason = Infeasibility::type;
  auto fitness = [&](Chromosome c) {
    const std::size_t k = c % n;
    if (!bids[k]) {
      bids[k] = robots[candidates[k]].bid(now, request, method_, InsertionRule::append);
      reason = worst_reason(reason, *bids[k]);
    }
    const Bid& bid = *bids[k];
    if (!bid.feasible()) return kInfeasible;
    const double full = robots[candidates[k]].planner().robot_class().initial_energy_j;
    return millis_to_seconds(bid.completion - now) + options_.energy_weight_s * (1.0 - bid.remaining_energy_j / full);
  };
  // Lower fitness, then the lower candidate: ties never depend on the order of evaluation.
  auto fitter = [&](Chromosome a, Chromosome b) {
    const double fa = fitness(a), fb = fitness(b);
    return fa != fb ? fa < fb : a % n < b % n;
  };

  Draws draw(mix(options_.seed, static_cast<std::uint64_t>(request.id)));
  const std::size_t size = std::max<std::size_t>(options_.population, 2);
  std::vector<Chromosome> population(size);
  for (Chromosome& c : population) c = static_cast<Chromosome>(draw.below(std::uint64_t{all_bits} + 1));
  Chromosome best = *std::min_element(population.begin(), population.end(), fitter);
  auto tournament = [&] {
    const Chromosome a = population[draw.below(size)], b = population[draw.below(size)];
    return fitter(a, b) ? a : b;
  };
  for (std::size_t g = 0; g < options_.generations; ++g) {
    std::vector<Chromosome> next{best};  // elitism: the best found is never lost
    while (next.size() < size) {
      Chromosome child = tournament();
      if (draw.unit() < options_.crossover_rate) {  // one-point crossover
        const Chromosome low_bits = static_cast<Chromosome>((Chromosome{1} << draw.below(bits)) - 1);
        child = (child & ~low_bits) | (tournament() & low_bits);
      }
      for (std::size_t b = 0; b < bits; ++b)  // bit-flip mutation, one bit per child on average
        if (draw.below(bits) == 0) child ^= Chromosome{1} << b;
      next.push_back(child & all_bits);
      if (fitter(next.back(), best)) best = next.back();
    }
    population = std::move(next);
  }
  if (fitness(best) == kInfeasible) return Allocation::rejected(reason);
  return Allocation::to(candidates[best % n], *bids[best % n]);
}

Allocation GreedyNearestPolicy::allocate(Millis now, const ServiceRequest& request,
                                         std::span<const RobotExecution> robots) const {
  std::vector<std::pair<double, std::size_t>> free_by_distance;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const RobotExecution& robot = robots[i];
    if (capable(robot, request) && robot.status() == RobotStatus::free)
      free_by_distance.emplace_back(robot.planner().map().meters(robot.location(), request.pickup), i);
  }
  std::sort(free_by_distance.begin(), free_by_distance.end());
  Infeasibility reason = Infeasibility::type;
  for (const auto& [meters, i] : free_by_distance) {
    const Bid bid = robots[i].bid(now, request, method_, InsertionRule::append);
    if (bid.feasible()) return Allocation::to(i, bid);
    reason = worst_reason(reason, bid);
  }
  // No free robot can: whoever finishes it first, queued after its own work.
  std::optional<std::size_t> best;
  Bid best_bid;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    if (!capable(robots[i], request) || robots[i].status() == RobotStatus::free) continue;
    const Bid bid = robots[i].bid(now, request, method_, InsertionRule::append);
    reason = worst_reason(reason, bid);
    if (bid.feasible() && (!best || bid.completion < best_bid.completion)) {
      best = i;
      best_bid = bid;
    }
  }
  return best ? Allocation::to(*best, best_bid) : Allocation::rejected(reason);
}

}  // namespace hmr
