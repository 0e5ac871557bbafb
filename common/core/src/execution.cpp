#include "hmr/execution.hpp"

#include <algorithm>
#include <stdexcept>

namespace hmr {

const char* to_string(RobotStatus status) {
  switch (status) {
    case RobotStatus::free: return "free";
    case RobotStatus::busy: return "busy";
    case RobotStatus::charging: return "charging";
    case RobotStatus::failed: return "failed";
  }
  return "unknown";
}

const char* to_string(TaskEventKind kind) {
  switch (kind) {
    case TaskEventKind::picked_up: return "picked_up";
    case TaskEventKind::delivered: return "delivered";
    case TaskEventKind::charge_start: return "charge_start";
    case TaskEventKind::charge_end: return "charge_end";
    case TaskEventKind::dropped: return "dropped";
    case TaskEventKind::robot_failed: return "robot_failed";
  }
  return "unknown";
}

RobotExecution::RobotExecution(RobotId id, const RobotPlanner& planner, LocationId location, Millis now,
                               double energy_j, ExecutionOptions options)
    : id_(id), planner_(&planner), options_(options), location_(location), time_(now), energy_j_(energy_j) {
  plan_without_reserve();
}

void RobotExecution::plan_without_reserve() {
  PlanningOptions o = planner_->options();
  o.energy_reserve = std::min(options_.energy_floor, o.energy_reserve);
  without_reserve_.emplace(planner_->robot_class(), planner_->efficiency(), planner_->map(), planner_->energy(), o);
}

void RobotExecution::use_planner(Millis now, const RobotPlanner& planner) {
  planner_ = &planner;
  plan_without_reserve();
  if (plan_.empty() || srl_.empty()) return;
  // Only the times change (energy depends on distances alone): a plan that fits keeps fitting,
  // with or without the reserve as before.
  const PlanningView view = planning_view(now);
  if (const auto timeline = retimed(view)) {
    install(committed_segments(now), view, *timeline);
  }
}

std::optional<Timeline> RobotExecution::retimed(const PlanningView& view) const {
  Timeline keeping = planner_->evaluate(view.state, view.srl, view.sequence, false);
  Timeline spending = without_reserve_->evaluate(view.state, view.srl, view.sequence, false);
  if (spending.feasible() && (!keeping.feasible() || spending.total_penalty < keeping.total_penalty))
    return spending;
  if (keeping.feasible()) return keeping;
  return std::nullopt;
}

bool RobotExecution::delay_front(Millis now, Millis end) {
  // Under way, maybe past its planned end already (a body driven by the world reports arrivals).
  if (plan_.empty() || plan_.front().kind == Segment::Kind::wait || plan_.front().begin > now) return false;
  if (end <= plan_.front().end || end <= now) return false;
  const Millis shift = end - plan_.front().end;
  plan_.front().end = end;
  const PlanningView view = planning_view(now);
  if (const auto timeline = retimed(view)) {
    install(1, view, *timeline);
  } else {
    // Neither plan fits the later start any more (energy): shift what follows as it is; the
    // true battery on arrival re-plans it (complete_front).
    for (std::size_t i = 1; i < plan_.size(); ++i) {
      plan_[i].begin += shift;
      plan_[i].end += shift;
    }
  }
  ++plan_version_;
  return true;
}

Millis quickest_delivery(const Fleet& fleet, const DistanceTable& map, const ServiceRequest& request) {
  double fastest_mps = 0.0;
  for (const RobotClass& c : fleet.classes) fastest_mps = std::max(fastest_mps, c.speed_mps);
  return seconds_to_millis(map.meters(request.pickup, request.dropoff) / fastest_mps);
}

std::vector<RequestId> RobotExecution::late_hard_requests(Millis now, bool at_bound) const {
  return late_hard(planning_view(now), at_bound, false);
}

bool RobotExecution::hard_deadline_at_risk(Millis now) const {
  if (!late_hard(planning_view(now), true, true).empty()) return true;
  // From the start of the leg under way, that leg's own bound counted too (the view from its end
  // counts its expected time only).
  if (plan_.empty() || plan_.front().kind != Segment::Kind::travel) return false;
  return !late_hard(view_from_place(plan_.front().begin), true, true).empty();
}

std::vector<RequestId> RobotExecution::late_hard(const PlanningView& view, bool at_bound, bool on_board_too) const {
  std::vector<RequestId> late;
  RobotPlanner::Cursor c = planner_->start(view.state, view.srl);
  const Millis margin = planner_->options().hard_deadline_margin;
  for (const Stop& stop : view.sequence) {
    const ScheduledRequest& entry = view.srl[stop.request];
    planner_->advance(c, entry, stop.kind);
    if (c.failure != Infeasibility::none) break;
    if (stop.kind == StopKind::dropoff && entry.request.hard() && (on_board_too || !entry.picked_up) &&
        (at_bound ? c.bound_time : c.time) > entry.request.deadline - margin)
      late.push_back(entry.request.id);
  }
  return late;
}

std::size_t RobotExecution::committed_segments(Millis now) const {
  // A robot finishes the leg or the charge under way before it changes plan; waiting is free.
  if (plan_.empty()) return 0;
  // Past its planned end it is still under way: a body reports its arrival (complete_front), and
  // until then it is somewhere on that leg, not at the place it left (planning from there sent
  // live robots back to where they had been, from wherever they were).
  const Segment& front = plan_.front();
  return front.begin <= now && front.kind != Segment::Kind::wait ? 1 : 0;
}

std::vector<Stop> RobotExecution::remaining_sequence() const {
  auto index_of = [&](RequestId id) {
    for (std::size_t i = 0; i < srl_.size(); ++i)
      if (srl_[i].request.id == id) return static_cast<std::uint16_t>(i);
    throw std::logic_error("plan serves a request missing from the SRL");
  };
  std::vector<Stop> sequence;
  for (const Segment& s : plan_)
    if (s.serves) sequence.push_back({index_of(s.serves_request), *s.serves});
  return sequence;
}

RobotExecution::PlanningView RobotExecution::planning_view(Millis now) const {
  if (committed_segments(now) == 0) return view_from_place(now);
  const Segment& s = plan_.front();
  // Overdue: it ends now at the soonest.
  return {{s.to, std::max(s.end, now), s.energy_end_j}, srl_, remaining_sequence()};
}

RobotExecution::PlanningView RobotExecution::view_from_place(Millis now) const {
  return {{location_, std::max(now, time_) + (plan_.empty() ? off_place_ : 0), energy_j_}, srl_, remaining_sequence()};
}

Bid RobotExecution::bid(Millis now, const ServiceRequest& request, BidMethod method, InsertionRule insertion) const {
  const PlanningView view = planning_view(now);
  return compute_bid(*planner_, view.state, view.srl, view.sequence, request, id_, method, insertion);
}

void RobotExecution::rebuild_or_throw(Millis now, PlanningView view) {
  rebuild(committed_segments(now), std::move(view), true);
}

void RobotExecution::rebuild(std::size_t keep, PlanningView view, bool hard_deadlines) {
  const Timeline timeline = planner_->evaluate(view.state, view.srl, view.sequence, hard_deadlines);
  if (!timeline.feasible())
    throw std::runtime_error("robot " + id_.str() + ": the new plan is infeasible (" + to_string(timeline.status) + ")");
  install(keep, view, timeline);
}

void RobotExecution::install(std::size_t keep, const PlanningView& view, const Timeline& timeline) {
  std::vector<Segment> plan(plan_.begin(), plan_.begin() + static_cast<std::ptrdiff_t>(keep));
  if (keep == 0) front_announced_ = false;
  // The stop the kept leg was heading for is in the new sequence again (served on arrival at
  // no extra travel, or later), so the leg itself no longer serves it.
  for (Segment& s : plan) s.serves.reset();

  const RobotClass& cls = planner_->robot_class();
  const EnergyModel& energy = planner_->energy();
  const DistanceTable& map = planner_->map();
  LocationId at = view.state.location;
  double energy_j = view.state.energy_j;
  for (const PlannedStop& ps : timeline.stops) {
    const ServiceRequest& req = view.srl[ps.stop.request].request;
    const double load_during = ps.stop.kind == StopKind::pickup ? ps.load_kg - req.demand_kg : ps.load_kg + req.demand_kg;
    Millis t = ps.departure;
    if (ps.charge_dock != kNoLocation) {
      const double at_dock = energy_j - energy.travel_energy(cls, map.meters(at, ps.charge_dock), load_during);
      if (at != ps.charge_dock)  // charging where it stands needs no travel
        plan.push_back({Segment::Kind::travel, at, ps.charge_dock, t, ps.charge_start, energy_j, at_dock, load_during, {}, -1});
      plan.push_back({Segment::Kind::charge, ps.charge_dock, ps.charge_dock, ps.charge_start, ps.charge_end, at_dock,
                      cls.initial_energy_j, load_during, {}, -1});
      at = ps.charge_dock;
      energy_j = cls.initial_energy_j;
      t = ps.charge_end;
    }
    plan.push_back({at == ps.location ? Segment::Kind::wait : Segment::Kind::travel, at, ps.location, t, ps.arrival,
                    energy_j, ps.energy_j, load_during, {}, -1});
    if (ps.start > ps.arrival)
      plan.push_back({Segment::Kind::wait, ps.location, ps.location, ps.arrival, ps.start, ps.energy_j, ps.energy_j,
                      load_during, {}, -1});
    plan.back().serves = ps.stop.kind;
    plan.back().serves_request = req.id;
    at = ps.location;
    energy_j = ps.energy_j;
  }
  plan_ = std::move(plan);
  srl_ = view.srl;
  ++plan_version_;
}

void RobotExecution::assign(Millis now, const ServiceRequest& request, const Bid& bid) {
  PlanningView view = planning_view(now);
  apply_bid(view.srl, view.sequence, request, bid);
  rebuild_or_throw(now, std::move(view));
}

RobotExecution::PlanningView RobotExecution::without_entry(const PlanningView& view, std::size_t index) {
  PlanningView out{view.state, view.srl, {}};
  out.srl.erase(out.srl.begin() + static_cast<std::ptrdiff_t>(index));
  for (Stop s : view.sequence) {
    if (s.request == index) continue;
    if (s.request > index) --s.request;
    out.sequence.push_back(s);
  }
  return out;
}

bool RobotExecution::cancel(Millis now, RequestId request) {
  const auto it = std::find_if(srl_.begin(), srl_.end(), [&](const auto& e) { return e.request.id == request; });
  if (it == srl_.end() || it->picked_up) return false;
  held_pickups_.erase(request);
  const auto removed = static_cast<std::size_t>(it - srl_.begin());
  try {
    rebuild_or_throw(now, without_entry(planning_view(now), removed));
  } catch (const std::runtime_error&) {
    // Dropping a stop can, rarely, move a charging detour so that the rest no longer fits; then
    // keep driving the old route and just skip the cancelled stops.
    for (Segment& s : plan_)
      if (s.serves_request == request) s.serves.reset();
    srl_.erase(srl_.begin() + static_cast<std::ptrdiff_t>(removed));
  }
  return true;
}

std::optional<RobotExecution::SwapBid> RobotExecution::bid_without(Millis now, const ServiceRequest& request,
                                                                   RequestId give_up, BidMethod method) const {
  const auto it = std::find_if(srl_.begin(), srl_.end(), [&](const auto& e) { return e.request.id == give_up; });
  if (it == srl_.end() || it->picked_up) return std::nullopt;
  const PlanningView view = planning_view(now);
  const Timeline before = planner_->evaluate(view.state, view.srl, view.sequence);
  const PlanningView rest = without_entry(view, static_cast<std::size_t>(it - srl_.begin()));
  const Timeline after = planner_->evaluate(rest.state, rest.srl, rest.sequence);
  if (!before.feasible() || !after.feasible()) return std::nullopt;  // cancel() could not re-plan without it
  SwapBid swap{give_up, compute_bid(*planner_, rest.state, rest.srl, rest.sequence, request, id_, method),
               before.total_penalty - after.total_penalty};
  if (!swap.bid.feasible()) return std::nullopt;
  return swap;
}

std::optional<RobotExecution::SwapBid> RobotExecution::best_swap(Millis now, const ServiceRequest& request,
                                                                 BidMethod method,
                                                                 const std::vector<RequestId>& keep) const {
  std::optional<SwapBid> best;
  for (const ScheduledRequest& e : srl_) {
    if (e.picked_up || std::find(keep.begin(), keep.end(), e.request.id) != keep.end()) continue;
    const auto swap = bid_without(now, request, e.request.id, method);
    if (swap && (!best || swap->floor() < best->floor())) best = swap;
  }
  return best;
}

void RobotExecution::hold_pickup(RequestId request, bool held) {
  if (!held) {
    held_pickups_.erase(request);
    return;
  }
  if (std::none_of(srl_.begin(), srl_.end(), [&](const auto& e) { return e.request.id == request && !e.picked_up; }))
    throw std::logic_error("robot " + id_.str() + " holds no such request to hold back");
  held_pickups_.insert(request);
}

void RobotExecution::swap(Millis now, const ServiceRequest& request, const SwapBid& swap) {
  if (!cancel(now, swap.give_up)) throw std::logic_error("robot " + id_.str() + " cannot give up its request");
  assign(now, request, swap.bid);
}

bool RobotExecution::maybe_go_charging() {
  const RobotClass& cls = planner_->robot_class();
  if (!plan_.empty() || !srl_.empty() || energy_j_ >= options_.idle_charge_below * cls.initial_energy_j) return false;
  const DistanceTable& map = planner_->map();
  const LocationId dock = map.nearest_dock(location_);
  const EnergyModel& energy = planner_->energy();
  const double at_dock = energy_j_ - energy.travel_energy(cls, map.meters(location_, dock), 0.0);
  const Millis arrive = time_ + planner_->leg_time(location_, dock);
  if (dock != location_) plan_.push_back({Segment::Kind::travel, location_, dock, time_, arrive, energy_j_, at_dock, 0.0, {}, -1});
  plan_.push_back({Segment::Kind::charge, dock, dock, arrive, arrive + energy.charging_time(), at_dock,
                   cls.initial_energy_j, 0.0, {}, -1});
  front_announced_ = false;
  ++plan_version_;
  return true;
}

bool RobotExecution::maybe_go_waiting() {
  const LocationId place = options_.waiting_place;
  if (place == kNoLocation || place == location_ || !plan_.empty() || !srl_.empty()) return false;
  const RobotClass& cls = planner_->robot_class();
  const double there =
      energy_j_ - planner_->energy().travel_energy(cls, planner_->map().meters(location_, place), 0.0);
  if (there < options_.idle_charge_below * cls.initial_energy_j) return false;  // it would only go charging
  plan_.push_back(
      {Segment::Kind::travel, location_, place, time_, time_ + planner_->leg_time(location_, place), energy_j_, there, 0.0, {}, -1});
  ++plan_version_;
  return true;
}

bool RobotExecution::settle_when_free() { return maybe_go_charging() || maybe_go_waiting(); }

void RobotExecution::finish_segment(const Segment& s, std::vector<ExecutionEvent>& events) {
  off_place_ = 0;  // the body drove (or served) on from where it stood
  location_ = s.to;
  time_ = s.end;
  energy_j_ = s.energy_end_j;
  if (s.kind == Segment::Kind::charge)
    events.push_back({ExecutionEvent::Kind::charge_end, s.end, -1, s.to, energy_j_, s.load_kg, 0});
  if (!s.serves) return;
  const auto it = std::find_if(srl_.begin(), srl_.end(), [&](const auto& e) { return e.request.id == s.serves_request; });
  if (it == srl_.end()) throw std::logic_error("served a request missing from the SRL");
  if (*s.serves == StopKind::pickup) {
    it->picked_up = true;
    events.push_back({ExecutionEvent::Kind::picked_up, s.end, s.serves_request, s.to, energy_j_, load_kg(), 0});
  } else {
    const Millis late = penalty(s.end, it->request.deadline);
    srl_.erase(it);
    events.push_back({ExecutionEvent::Kind::delivered, s.end, s.serves_request, s.to, energy_j_, load_kg(), late});
  }
}

std::vector<ExecutionEvent> RobotExecution::advance_to(Millis t) {
  std::vector<ExecutionEvent> events;
  while (true) {
    if (!plan_.empty() && !front_announced_ && plan_.front().kind == Segment::Kind::charge && plan_.front().begin <= t) {
      const Segment& s = plan_.front();
      events.push_back({ExecutionEvent::Kind::charge_start, s.begin, -1, s.to, s.energy_begin_j, s.load_kg, 0});
      front_announced_ = true;
    }
    if (!plan_.empty() && plan_.front().end <= t && !held_back(plan_.front())) {
      const Segment s = plan_.front();
      plan_.erase(plan_.begin());
      front_announced_ = false;
      ++plan_version_;
      finish_segment(s, events);
      continue;
    }
    if (plan_.empty() && settle_when_free()) continue;
    break;
  }
  time_ = std::max(time_, t);
  return events;
}

std::vector<ExecutionEvent> RobotExecution::complete_front(Millis t, double energy_j) {
  std::vector<ExecutionEvent> events;
  if (plan_.empty() || plan_.front().kind == Segment::Kind::wait) return events;
  Segment done = plan_.front();
  plan_.erase(plan_.begin());
  front_announced_ = false;
  done.end = std::max(t, time_);
  done.energy_end_j = energy_j;
  finish_segment(done, events);
  // Re-time what is left from where and when the robot really is. Should the true battery no
  // longer carry the plan to a dock (the body used more than planned), charge first.
  PlanningView view{{location_, time_, energy_j_}, srl_, remaining_sequence()};
  if (const auto best = retimed(view)) {
    install(0, view, *best);
  } else {
    // First deliver what is on board for here: it costs no travel and lightens the way to the
    // dock (seen: a CL0 at ICU, short of energy, drove off to charge with the request for ICU
    // on board, and its battery ran flat on the way).
    deliver_here(events);
    view = {{location_, time_, energy_j_}, srl_, remaining_sequence()};
    if (const auto best = retimed(view)) install(0, view, *best);
    else charge_first(std::move(view), events);
  }
  if (plan_.empty()) settle_when_free();
  announce_front(events);
  ++plan_version_;
  return events;
}

std::vector<ExecutionEvent> RobotExecution::finish_waits(Millis now) {
  std::vector<ExecutionEvent> events;
  while (!plan_.empty() && plan_.front().kind == Segment::Kind::wait && plan_.front().end <= now &&
         !held_back(plan_.front())) {
    const Segment done = plan_.front();
    plan_.erase(plan_.begin());
    front_announced_ = false;
    finish_segment(done, events);
    ++plan_version_;
  }
  if (plan_.empty() && settle_when_free()) ++plan_version_;
  announce_front(events);
  time_ = std::max(time_, now);
  return events;
}

bool RobotExecution::observe_idle_battery(Millis now, double energy_j) {
  if (!plan_.empty() || !srl_.empty()) return false;
  time_ = std::max(time_, now);
  energy_j_ = std::clamp(energy_j, 0.0, planner_->robot_class().initial_energy_j);
  return settle_when_free();
}

bool RobotExecution::observe_idle_place(Millis now, LocationId nearest, double meters) {
  if (!plan_.empty() || !srl_.empty() || nearest == kNoLocation) return false;
  const Millis back = planner_->options().travel.expected.at(meters, planner_->robot_class().speed_mps);
  // A body a little farther or nearer than last seen changes nothing worth a new bid.
  if (nearest == location_ && std::abs(back - off_place_) < 1000) return false;
  time_ = std::max(time_, now);
  location_ = nearest;
  off_place_ = back;
  ++plan_version_;
  settle_when_free();
  return true;
}

void RobotExecution::deliver_here(std::vector<ExecutionEvent>& events) {
  std::vector<RequestId> here;
  for (const ScheduledRequest& e : srl_)
    if (e.picked_up && e.request.dropoff == location_) here.push_back(e.request.id);
  for (RequestId id : here) {
    for (Segment& s : plan_)
      if (s.serves_request == id) s.serves.reset();
    finish_segment({Segment::Kind::wait, location_, location_, time_, time_, energy_j_, energy_j_, load_kg(),
                    StopKind::dropoff, id},
                   events);
  }
}

void RobotExecution::charge_first(PlanningView view, std::vector<ExecutionEvent>& events) {
  const RobotClass& cls = planner_->robot_class();
  const DistanceTable& map = planner_->map();
  const EnergyModel& energy = planner_->energy();
  const LocationId dock = map.nearest_dock(location_);
  const double load = load_kg();
  const double at_dock = energy_j_ - energy.travel_energy(cls, map.meters(location_, dock), load);
  const Millis arrive = time_ + planner_->leg_time(location_, dock);
  const Millis charged = arrive + energy.charging_time();
  plan_.clear();
  if (dock != location_) plan_.push_back({Segment::Kind::travel, location_, dock, time_, arrive, energy_j_, at_dock, load, {}, -1});
  plan_.push_back({Segment::Kind::charge, dock, dock, arrive, charged, at_dock, cls.initial_energy_j, load, {}, -1});
  view.state = {dock, charged, cls.initial_energy_j};
  try {
    rebuild(plan_.size(), view, false);
    return;
  } catch (const std::runtime_error&) {
  }
  // Even from a full battery the schedule does not fit: let go of what is not on board, so
  // the fleet can auction it again, and keep what must be delivered.
  PlanningView kept{view.state, {}, {}};
  for (const ScheduledRequest& e : view.srl) {
    if (e.picked_up) {
      kept.srl.push_back(e);
    } else {
      events.push_back({ExecutionEvent::Kind::dropped, time_, e.request.id, location_, energy_j_, load, 0});
    }
  }
  kept.sequence = stops_in_list_order(kept.srl);
  rebuild(plan_.size(), kept, false);
}

void RobotExecution::announce_front(std::vector<ExecutionEvent>& events) {
  if (plan_.empty() || front_announced_ || plan_.front().kind != Segment::Kind::charge) return;
  const Segment& s = plan_.front();
  events.push_back({ExecutionEvent::Kind::charge_start, std::max(s.begin, time_), -1, s.to, energy_j_, s.load_kg, 0});
  front_announced_ = true;
}

RobotStatus RobotExecution::status() const {
  const Segment* s = current_segment();
  if (s && s->kind == Segment::Kind::charge) return RobotStatus::charging;
  if (!srl_.empty()) return RobotStatus::busy;
  // Free with a plan: on its way to charge, or to its waiting place (free all the same).
  const bool to_charge = std::any_of(plan_.begin(), plan_.end(), [](const Segment& p) { return p.kind == Segment::Kind::charge; });
  return to_charge ? RobotStatus::charging : RobotStatus::free;
}

const Segment* RobotExecution::current_segment() const {
  return !plan_.empty() && plan_.front().begin <= time_ ? &plan_.front() : nullptr;
}

double RobotExecution::load_kg() const {
  double load = 0;
  for (const auto& e : srl_)
    if (e.picked_up) load += e.request.demand_kg;
  return load;
}

double RobotExecution::energy_at(Millis t) const {
  const Segment* s = current_segment();
  if (!s || t <= s->begin) return energy_j_;
  if (t >= s->end) return s->energy_end_j;
  const double f = static_cast<double>(t - s->begin) / static_cast<double>(s->end - s->begin);
  return s->energy_begin_j + f * (s->energy_end_j - s->energy_begin_j);
}

}  // namespace hmr
