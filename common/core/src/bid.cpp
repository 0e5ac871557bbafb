#include "hmr/bid.hpp"

#include <algorithm>
#include <limits>
#include <optional>
#include <stdexcept>
#include <tuple>

#include "hmr/bid_bounds.hpp"

namespace hmr {

namespace {

// Candidate outcome, compared in the order of the best local bid.
struct Candidate {
  Millis penalty;
  Millis completion;
  double used_energy_j;
  double final_energy_j;
  std::size_t p, d;
  bool better_than(const Candidate& o) const {
    return std::tie(penalty, completion, used_energy_j, p, d) <
           std::tie(o.penalty, o.completion, o.used_energy_j, o.p, o.d);
  }
};

class BestCandidate {
 public:
  void offer(const Candidate& c) {
    if (!best_ || c.better_than(*best_)) best_ = c;
  }
  void fail(Infeasibility reason) { worst_reason_ = std::max(worst_reason_, reason); }
  const std::optional<Candidate>& best() const { return best_; }
  Infeasibility reason() const { return worst_reason_; }

 private:
  std::optional<Candidate> best_;
  Infeasibility worst_reason_ = Infeasibility::type;
};

// Each search returns the penalty of the current schedule, or nothing when it is infeasible.
// Both try pickup positions from `first_pickup` to n.
std::optional<Millis> reference_search(const RobotPlanner& planner, const RobotPlanState& state,
                                       const std::vector<ScheduledRequest>& srl, const std::vector<Stop>& sequence,
                                       std::size_t first_pickup, BestCandidate& out) {
  const auto added = static_cast<std::uint16_t>(srl.size() - 1);
  const std::size_t n = sequence.size();
  for (std::size_t p = first_pickup; p <= n; ++p) {
    for (std::size_t d = p + 1; d <= n + 1; ++d) {
      const Timeline t = planner.evaluate_stn(state, srl, with_insertion(sequence, added, p, d));
      if (!t.feasible()) {
        out.fail(t.status);
        continue;
      }
      out.offer({t.total_penalty, t.stops[d].start, t.used_energy_j, t.final_energy_j, p, d});
    }
  }
  const std::vector<ScheduledRequest> current(srl.begin(), srl.end() - 1);
  const Timeline t = planner.evaluate_stn(state, current, sequence);
  return t.feasible() ? std::optional<Millis>(t.total_penalty) : std::nullopt;
}

// For each pickup position p, one pass carries the new payload through the old stops; at each
// old stop the drop-off is branched off and the rest of the schedule finished from there.
std::optional<Millis> fast_search(const RobotPlanner& planner, const RobotPlanState& state,
                                  const std::vector<ScheduledRequest>& srl, const std::vector<Stop>& sequence,
                                  std::size_t first_pickup, BestCandidate& out) {
  using Cursor = RobotPlanner::Cursor;
  const ScheduledRequest& added = srl.back();
  const std::size_t n = sequence.size();

  // Prefix cursors over the current schedule: identical operations to a pass from scratch, so
  // the numbers match the reference exactly. A prefix that already fails on capacity or energy
  // fails every candidate built on it.
  std::vector<Cursor> prefix;
  prefix.reserve(n + 1);
  prefix.push_back(planner.start(state, srl));
  for (std::size_t i = 0; i < n && prefix.back().failure == Infeasibility::none; ++i) {
    Cursor next = prefix.back();
    planner.advance(next, srl[sequence[i].request], sequence[i].kind);
    prefix.push_back(next);
  }

  // Candidates are compared by (penalty, completion, used energy, p, d). Along a pass each of
  // those only grows, so a pass whose lower bounds already compare worse than the best found
  // cannot win: it is dropped without finishing the schedule. Exact, whatever the order.
  auto cannot_win = [&](Millis penalty_bound, Millis completion_bound, double used_bound, std::size_t p,
                        std::size_t d) {
    const auto& best = out.best();
    return best && std::tie(best->penalty, best->completion, best->used_energy_j, best->p, best->d) <
                       std::tie(penalty_bound, completion_bound, used_bound, p, d);
  };
  // A late hard drop-off cannot be undone: the candidate is infeasible, and once some candidate
  // is feasible or another already failed on a deadline, its exact reason no longer matters.
  auto settled_late = [&](const Cursor& c) {
    return c.deadline_missed && (out.best() || out.reason() == Infeasibility::deadline);
  };
  const InsertionBounds bounds(planner, srl, sequence, prefix.front().load_kg);
  const Millis rounding_slack = bounds.rounding_slack();
  // Bounds only decide whether a candidate can still beat the best: summing them can stop once
  // past the best penalty.
  auto remaining_penalty_bound = [&](const Cursor& c, std::size_t from, Millis extra) {
    return bounds.remaining_penalty(c, from, extra, out.best()->penalty);
  };

  auto search_from = [&](std::size_t p) {
    if (p >= prefix.size()) {  // the old prefix itself fails before p
      out.fail(prefix.back().status());
      return;
    }
    Cursor carrying = prefix[p];
    planner.advance(carrying, added, StopKind::pickup);
    if (out.best() && carrying.failure == Infeasibility::none) {
      // One test for every drop-off position of this pickup position.
      const Millis completion_bound =
          carrying.time + planner.leg_time(carrying.location, added.request.dropoff) - rounding_slack;
      const Millis penalty_bound =
          remaining_penalty_bound(carrying, p, weighted_penalty(added.request, completion_bound));
      if (cannot_win(penalty_bound, completion_bound, carrying.used_energy_j, p, p + 1)) return;
    }
    for (std::size_t d = p + 1; d <= n + 1; ++d) {
      // `carrying` has served the new pickup and old stops p .. d-2; every later drop-off
      // position shares that prefix.
      if (carrying.failure != Infeasibility::none || settled_late(carrying)) {
        out.fail(carrying.status());
        return;
      }
      const Millis earliest_completion =
          carrying.time + planner.leg_time(carrying.location, added.request.dropoff) - rounding_slack;
      if (cannot_win(carrying.penalty, earliest_completion, carrying.used_energy_j, p, d)) return;

      Cursor branch = carrying;
      planner.advance(branch, added, StopKind::dropoff);
      const Millis completion = branch.time;
      bool dropped = branch.failure == Infeasibility::none && out.best() &&
                     cannot_win(remaining_penalty_bound(branch, d - 1, 0), completion, branch.used_energy_j, p, d);
      for (std::size_t i = d - 1; i <= n && !dropped; ++i) {
        if (branch.failure != Infeasibility::none || settled_late(branch)) break;
        if (cannot_win(branch.penalty, completion, branch.used_energy_j, p, d)) {
          dropped = true;
          break;
        }
        if (i == n) break;
        planner.advance(branch, srl[sequence[i].request], sequence[i].kind);
      }
      if (branch.status() != Infeasibility::none)
        out.fail(branch.status());
      else if (!dropped)
        out.offer({branch.penalty, completion, branch.used_energy_j, branch.energy_j, p, d});
      if (d <= n) planner.advance(carrying, srl[sequence[d - 1].request], sequence[d - 1].kind);
    }
  };
  // Late pickup positions first: they disturb the fewest old stops and cost the shortest passes,
  // so they give a tight bound early (appending leaves the current schedule untouched).
  for (std::size_t p = n + 1; p-- > first_pickup;) search_from(p);

  // The prefix pass is a pass over the current schedule: the new request is listed but not yet
  // visited, which changes nothing there whenever some candidate is feasible.
  const Cursor& whole = prefix.back();
  if (prefix.size() != n + 1 || whole.status() != Infeasibility::none) return std::nullopt;
  return whole.penalty;
}

}  // namespace

Bid compute_bid(const RobotPlanner& planner, const RobotPlanState& state, const std::vector<ScheduledRequest>& srl,
                const std::vector<Stop>& sequence, const ServiceRequest& request, RobotId robot, BidMethod method,
                InsertionRule insertion) {
  Bid bid;
  bid.robot = robot;
  bid.efficiency = planner.efficiency();
  if (!planner.robot_class().serves(request.type)) return bid;  // status stays `type`
  if (srl.size() + 1 >= std::numeric_limits<std::uint16_t>::max()) throw std::length_error("SRL too long");

  std::vector<ScheduledRequest> with_new = srl;
  with_new.push_back({request, false});
  BestCandidate best;
  const std::size_t first_pickup = insertion == InsertionRule::append ? sequence.size() : 0;
  const std::optional<Millis> current_penalty =
      method == BidMethod::fast ? fast_search(planner, state, with_new, sequence, first_pickup, best)
                                : reference_search(planner, state, with_new, sequence, first_pickup, best);

  if (!best.best()) {
    bid.status = best.reason();
    return bid;
  }
  const Candidate& c = *best.best();
  bid.status = Infeasibility::none;
  bid.penalty = c.penalty;
  bid.marginal_penalty = c.penalty - current_penalty.value_or(0);
  bid.completion = c.completion;
  bid.used_energy_j = c.used_energy_j;
  bid.remaining_energy_j = c.final_energy_j;
  bid.pickup_position = c.p;
  bid.dropoff_position = c.d;
  return bid;
}

void apply_bid(std::vector<ScheduledRequest>& srl, std::vector<Stop>& sequence, const ServiceRequest& request,
               const Bid& bid) {
  if (!bid.feasible()) throw std::invalid_argument("apply_bid: the bid is infeasible");
  srl.push_back({request, false});
  sequence = with_insertion(sequence, static_cast<std::uint16_t>(srl.size() - 1), bid.pickup_position,
                            bid.dropoff_position);
}

}  // namespace hmr
