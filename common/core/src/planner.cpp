#include "hmr/planner.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "hmr/stn.hpp"

namespace hmr {

Millis combined_excess(BoundSum rule, Millis carried, Millis leg_excess) {
  if (rule == BoundSum::linear) return carried + leg_excess;
  const auto c = static_cast<double>(carried), e = static_cast<double>(leg_excess);
  return static_cast<Millis>(std::llround(std::sqrt(c * c + e * e)));
}

RobotPlanner::RobotPlanner(const RobotClass& robot_class, double efficiency, const DistanceTable& map,
                           const EnergyModel& energy, PlanningOptions options)
    : cls_(robot_class), efficiency_(efficiency), map_(map), energy_(energy), options_(options),
      charging_ms_(energy.charging_time()),
      reserve_j_(options.energy_reserve * robot_class.initial_energy_j) {
  if (!(options.energy_reserve >= 0.0 && options.energy_reserve < 1.0))
    throw std::invalid_argument("energy reserve must be a share of the battery in [0, 1)");
  if (!options.travel.valid()) throw std::invalid_argument("travel model: fixed part must be >= 0 and pace in (0, 1]");
  if (options.hard_deadline_margin < 0) throw std::invalid_argument("hard deadline margin must not be negative");
  if (options.charge_wait_bound < 0) throw std::invalid_argument("charge wait bound must not be negative");
  const std::size_t n = map.size();
  energy_per_kg_.resize(n * n);
  travel_ms_.resize(n * n);
  bound_ms_.resize(n * n);
  reserve_per_kg_.resize(n);
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = 0; b < n; ++b) {
      const double meters = map.meters(static_cast<LocationId>(a), static_cast<LocationId>(b));
      energy_per_kg_[a * n + b] = energy.energy_per_kg(cls_, meters);
      const bool from_dock = map.is_dock(static_cast<LocationId>(a));
      travel_ms_[a * n + b] = options.travel.expected.at(meters, cls_.speed_mps, from_dock);
      // A bound below the expected time (a cold start written so) would promise less than planned.
      bound_ms_[a * n + b] =
          std::max(travel_ms_[a * n + b], options.travel.bound.at(meters, cls_.speed_mps, from_dock));
    }
    const auto at = static_cast<LocationId>(a);
    reserve_per_kg_[a] = energy_per_kg_[a * n + map.nearest_dock(at)];
  }
  // Docks for a detour on each leg, quickest first (ties: lower id), so the first one that
  // the energy allows is the one to take.
  const std::vector<LocationId>& docks = map.docks();
  detour_docks_.reserve(n * n * docks.size());
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = 0; b < n; ++b) {
      std::vector<LocationId> order = docks;
      auto via = [&](LocationId dock) { return travel_ms_[a * n + dock] + travel_ms_[dock * n + b]; };
      std::stable_sort(order.begin(), order.end(), [&](LocationId x, LocationId y) { return via(x) < via(y); });
      detour_docks_.insert(detour_docks_.end(), order.begin(), order.end());
    }
  }
}

LegPlan RobotPlanner::plan_leg(LocationId from, LocationId to, double energy_j, double load_kg,
                               double load_after_kg) const {
  LegPlan leg;
  const double reserve = reserve_energy(to, load_after_kg);
  const double direct = leg_energy(from, to, load_kg);
  if (energy_j - direct >= reserve) {
    leg.feasible = true;
    leg.to_target = leg_time(from, to);
    leg.bound = leg_bound(from, to);
    leg.used_energy_j = direct;
    leg.energy_on_arrival_j = energy_j - direct;
    return leg;
  }
  // Detour through the quickest dock the energy allows, charging to full there (section 4.2's
  // pickup → dock → drop-off, applied to any leg).
  const std::size_t dock_count = map_.docks().size();
  const LocationId* order = &detour_docks_[(from * map_.size() + to) * dock_count];
  for (std::size_t k = 0; k < dock_count; ++k) {
    const LocationId dock = order[k];
    const double to_dock = leg_energy(from, dock, load_kg);
    if (energy_j - to_dock < 0) continue;
    const double from_dock = leg_energy(dock, to, load_kg);
    if (cls_.initial_energy_j - from_dock < reserve) continue;
    leg.feasible = true;
    leg.charge_dock = dock;
    leg.to_dock = leg_time(from, dock);
    leg.charging = charging_ms_;
    leg.to_target = leg_time(dock, to);
    leg.bound = leg_bound(from, dock) + options_.charge_wait_bound + leg.charging + leg_bound(dock, to);
    leg.used_energy_j = to_dock + from_dock;
    leg.energy_on_arrival_j = cls_.initial_energy_j - from_dock;
    break;
  }
  return leg;
}

RobotPlanner::Cursor RobotPlanner::start(const RobotPlanState& state, const std::vector<ScheduledRequest>& srl) const {
  Cursor c;
  c.location = state.location;
  c.time = state.time;
  c.bound_time = state.time;
  c.energy_j = state.energy_j;
  double listed = 0;
  for (const auto& entry : srl) {
    if (entry.picked_up) c.load_kg += entry.request.demand_kg;
    listed += entry.request.demand_kg;
  }
  if (options_.capacity == CapacityRule::whole_list && listed > cls_.capacity_kg) c.failure = Infeasibility::capacity;
  return c;
}

void RobotPlanner::advance(Cursor& c, const ScheduledRequest& entry, StopKind kind, PlannedStop* record) const {
  if (c.failure != Infeasibility::none) return;
  const ServiceRequest& req = entry.request;
  const bool pickup = kind == StopKind::pickup;
  const LocationId target = pickup ? req.pickup : req.dropoff;
  const double load_after = pickup ? c.load_kg + req.demand_kg : c.load_kg - req.demand_kg;
  if (pickup && options_.capacity == CapacityRule::on_board && load_after > cls_.capacity_kg) {
    c.failure = Infeasibility::capacity;
    return;
  }
  const LegPlan leg = plan_leg(c.location, target, c.energy_j, c.load_kg, load_after);
  if (!leg.feasible) {
    c.failure = Infeasibility::energy;
    return;
  }
  const Millis departure = c.time;
  const Millis arrival = departure + leg.duration();
  const Millis begin = pickup ? std::max(arrival, req.earliest) : arrival;
  // c.bound_time - c.time: the excess over the expected times carried so far (hmr/schedule.hpp).
  const Millis bound_arrival =
      arrival + combined_excess(options_.bound_sum, c.bound_time - c.time, leg.bound - leg.duration());
  if (!pickup) {
    if (req.hard() && bound_arrival > req.deadline - options_.hard_deadline_margin) c.deadline_missed = true;
    c.penalty += weighted_penalty(req, arrival);
  }
  c.location = target;
  c.time = begin;
  c.bound_time = pickup ? std::max(bound_arrival, req.earliest) : bound_arrival;
  c.energy_j = leg.energy_on_arrival_j;
  c.load_kg = load_after;
  c.used_energy_j += leg.used_energy_j;
  if (record) {
    record->location = target;
    record->charge_dock = leg.charge_dock;
    record->departure = departure;
    record->charge_start = leg.charge_dock == kNoLocation ? 0 : departure + leg.to_dock;
    record->charge_end = leg.charge_dock == kNoLocation ? 0 : departure + leg.to_dock + leg.charging;
    record->arrival = arrival;
    record->start = begin;
    record->energy_j = c.energy_j;
    record->load_kg = c.load_kg;
  }
}

namespace {
Timeline infeasible(Infeasibility reason) {
  Timeline t;
  t.status = reason;
  return t;
}
}  // namespace

Timeline RobotPlanner::evaluate(const RobotPlanState& state, const std::vector<ScheduledRequest>& srl,
                                const std::vector<Stop>& sequence, bool hard_deadlines) const {
  Timeline out;
  Cursor c = start(state, srl);
  out.stops.reserve(sequence.size());
  for (const Stop& stop : sequence) {
    PlannedStop planned;
    planned.stop = stop;
    advance(c, srl.at(stop.request), stop.kind, &planned);
    if (c.failure != Infeasibility::none) break;
    out.stops.push_back(planned);
  }
  if (c.failure != Infeasibility::none || (hard_deadlines && c.deadline_missed)) return infeasible(c.status());
  out.total_penalty = c.penalty;
  out.used_energy_j = c.used_energy_j;
  out.final_energy_j = c.energy_j;
  return out;
}

SimpleTemporalNetwork RobotPlanner::temporal_network(const RobotPlanState& state,
                                                     const std::vector<ScheduledRequest>& srl,
                                                     const std::vector<Stop>& sequence, const std::vector<LegPlan>& legs,
                                                     bool bounded) const {
  const std::size_t n = sequence.size();
  SimpleTemporalNetwork stn(n + 1);
  for (std::size_t i = 1; i <= n; ++i) {
    const ServiceRequest& req = srl[sequence[i - 1].request].request;
    // travel (and charging) takes this long
    stn.constrain(i - 1, i, bounded ? legs[i - 1].bound : legs[i - 1].duration(), kNever);
    if (sequence[i - 1].kind == StopKind::pickup)
      stn.constrain(0, i, req.earliest - state.time, kNever);  // not before the earliest pickup time
    else if (req.hard() && bounded)
      stn.constrain(0, i, -kNever, req.deadline - options_.hard_deadline_margin - state.time);  // hard deadline
  }
  return stn;
}

bool RobotPlanner::hard_deadlines_hold(const RobotPlanState& state, const std::vector<ScheduledRequest>& srl,
                                      const std::vector<Stop>& sequence, const std::vector<LegPlan>& legs,
                                      const SimpleTemporalNetwork& expected) const {
  Millis previous = state.time, carried = 0;
  for (std::size_t i = 1; i <= sequence.size(); ++i) {
    const ServiceRequest& req = srl[sequence[i - 1].request].request;
    const Millis start = state.time + expected.earliest(i);
    const Millis arrival = previous + legs[i - 1].duration();
    const Millis bound_arrival =
        arrival + combined_excess(options_.bound_sum, carried, legs[i - 1].bound - legs[i - 1].duration());
    const bool pickup = sequence[i - 1].kind == StopKind::pickup;
    if (!pickup && req.hard() && bound_arrival > req.deadline - options_.hard_deadline_margin) return false;
    carried = (pickup ? std::max(bound_arrival, req.earliest) : bound_arrival) - start;
    previous = start;
  }
  return true;
}

Timeline RobotPlanner::evaluate_stn(const RobotPlanState& state, const std::vector<ScheduledRequest>& srl,
                                    const std::vector<Stop>& sequence) const {
  // 1. Legs. Energy and load depend on the order of stops only (idling costs nothing), so the
  //    charging detours are fixed before any time is decided.
  double listed = 0, load = 0;
  for (const auto& entry : srl) {
    listed += entry.request.demand_kg;
    if (entry.picked_up) load += entry.request.demand_kg;
  }
  if (options_.capacity == CapacityRule::whole_list && listed > cls_.capacity_kg)
    return infeasible(Infeasibility::capacity);
  std::vector<LegPlan> legs;
  std::vector<double> loads;
  legs.reserve(sequence.size());
  LocationId at = state.location;
  double energy = state.energy_j, used = 0;
  for (const Stop& stop : sequence) {
    const ServiceRequest& req = srl.at(stop.request).request;
    const bool pickup = stop.kind == StopKind::pickup;
    const double load_after = pickup ? load + req.demand_kg : load - req.demand_kg;
    if (pickup && options_.capacity == CapacityRule::on_board && load_after > cls_.capacity_kg)
      return infeasible(Infeasibility::capacity);
    const LocationId target = pickup ? req.pickup : req.dropoff;
    LegPlan leg = plan_leg(at, target, energy, load, load_after);
    if (!leg.feasible) return infeasible(Infeasibility::energy);
    energy = leg.energy_on_arrival_j;
    used += leg.used_energy_j;
    load = load_after;
    at = target;
    legs.push_back(leg);
    loads.push_back(load);
  }

  // 2. The STN: point 0 is the start state's time, point i the start of service at stop i.
  //    Hard deadlines must hold with every leg at its bound; the plan's times are the earliest
  //    with every leg at its expected time (the same network when the two agree, as the paper's).
  //    Excesses added in quadrature are no difference constraint: then the times come from the
  //    expected network and the hard deadlines are checked on them, carrying the excess stop by
  //    stop as the forward pass does (the earliest times are the forward pass's times).
  const std::size_t n = sequence.size();
  const bool same_legs = options_.travel.expected == options_.travel.bound && options_.charge_wait_bound == 0;
  std::optional<SimpleTemporalNetwork> bounded, expected;
  if (options_.bound_sum == BoundSum::linear || same_legs) {
    bounded = temporal_network(state, srl, sequence, legs, true);
    if (!bounded->solve()) return infeasible(Infeasibility::deadline);
  }
  if (!same_legs) {
    expected = temporal_network(state, srl, sequence, legs, false);
    expected->solve();  // lower bounds alone: always consistent
  }
  const SimpleTemporalNetwork& stn = expected ? *expected : *bounded;
  if (!bounded && !hard_deadlines_hold(state, srl, sequence, legs, stn)) return infeasible(Infeasibility::deadline);

  // 3. The earliest solution minimises every completion time at once, hence the penalty.
  Timeline out;
  out.stops.reserve(n);
  Millis previous_start = state.time;
  for (std::size_t i = 1; i <= n; ++i) {
    const Stop stop = sequence[i - 1];
    const ServiceRequest& req = srl[stop.request].request;
    const LegPlan& leg = legs[i - 1];
    PlannedStop p;
    p.stop = stop;
    p.location = stop.kind == StopKind::pickup ? req.pickup : req.dropoff;
    p.charge_dock = leg.charge_dock;
    p.departure = previous_start;
    p.charge_start = leg.charge_dock == kNoLocation ? 0 : previous_start + leg.to_dock;
    p.charge_end = leg.charge_dock == kNoLocation ? 0 : previous_start + leg.to_dock + leg.charging;
    p.arrival = previous_start + leg.duration();
    p.start = state.time + stn.earliest(i);
    p.energy_j = leg.energy_on_arrival_j;
    p.load_kg = loads[i - 1];
    if (stop.kind == StopKind::dropoff) out.total_penalty += weighted_penalty(req, p.start);
    previous_start = p.start;
    out.stops.push_back(p);
  }
  out.used_energy_j = used;
  out.final_energy_j = energy;
  return out;
}

}  // namespace hmr
