#include "hmr/bid_bounds.hpp"

namespace hmr {

InsertionBounds::InsertionBounds(const RobotPlanner& planner, const std::vector<ScheduledRequest>& srl,
                                 const std::vector<Stop>& sequence, double onboard_kg)
    : planner_(planner), rounding_slack_(2 * static_cast<Millis>(sequence.size() + 2)) {
  old_.reserve(sequence.size());
  double load = onboard_kg;
  Millis chain_ms = 0;
  double chain_j = 0;
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    const ServiceRequest& req = srl[sequence[i].request].request;
    const bool pickup = sequence[i].kind == StopKind::pickup;
    const LocationId at = pickup ? req.pickup : req.dropoff;
    if (i > 0) {
      chain_ms += planner.leg_time(old_.back().location, at);
      chain_j += planner.leg_energy(old_.back().location, at, load);
    }
    const double load_in = load;
    load = pickup ? load + req.demand_kg : load - req.demand_kg;
    old_.push_back({at, chain_ms, chain_j, load_in, planner.reserve_energy(at, load), req.deadline,
                    priority_weight(req.priority), !pickup});
  }
}

Millis InsertionBounds::remaining_penalty(const RobotPlanner::Cursor& c, std::size_t from, Millis extra,
                                          Millis enough) const {
  Millis bound = c.penalty + extra;
  const std::size_t n = old_.size();
  if (from >= n || bound > enough) return bound;
  const Millis first_ms = planner_.leg_time(c.location, old_[from].location) - rounding_slack_;
  const double first_j = planner_.leg_energy(c.location, old_[from].location, old_[from].load_in);
  const double full = planner_.robot_class().initial_energy_j;
  // The latest drop-offs, likeliest to be late, come first so that summing can stop soon.
  for (std::size_t j = n; j-- > from && bound <= enough;) {
    if (!old_[j].dropoff) continue;
    Millis t = c.time + first_ms + (old_[j].chain_ms - old_[from].chain_ms);
    const double need = first_j + (old_[j].chain_j - old_[from].chain_j) + old_[j].reserve_j - c.energy_j;
    if (need > 1e-6) {  // charges needed: ⌈need / full⌉, without a libm call on this hot path
      const double charges = (need - 1e-6) / full;
      auto whole = static_cast<Millis>(charges);
      whole += static_cast<double>(whole) < charges;
      t += whole * planner_.charging_time();
    }
    bound += old_[j].weight * penalty(t, old_[j].deadline);
  }
  return bound;
}

}  // namespace hmr
