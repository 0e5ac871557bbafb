#include "hmr/eval/fleet_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <random>
#include <stdexcept>
#include <tuple>

#include "hmr/eval/allocation_policies.hpp"
#include "hmr/waiting_places.hpp"

namespace hmr {

namespace {

// Asks `policy` who gets `request` at `now` and makes it so: its transfers first (hmr-odta+),
// then the award, recorded in the request's outcome (which must exist).
void apply_allocation(Millis now, const ServiceRequest& request, const AllocationPolicy& policy,
                      std::vector<RobotExecution>& robots, const std::map<RequestId, std::size_t>& outcome_of,
                      SimulationResult& result) {
  RequestOutcome& outcome = result.outcomes[outcome_of.at(request.id)];
  const Allocation allocation = policy.allocate(now, request, robots);
  for (const Transfer& t : allocation.transfers) {
    RobotExecution& from = robots.at(t.from);
    const auto it = std::find_if(from.srl().begin(), from.srl().end(),
                                 [&](const ScheduledRequest& e) { return e.request.id == t.request; });
    if (it == from.srl().end() || it->picked_up || t.from == t.to)
      throw std::logic_error("transfer of request " + std::to_string(t.request) + " from a robot that cannot give it");
    const ServiceRequest moved = it->request;
    from.cancel(now, t.request);
    robots.at(t.to).assign(now, moved, t.bid);
    result.outcomes[outcome_of.at(t.request)].robot = robots.at(t.to).id();
    ++result.transfers;
  }
  if (allocation.robot) {
    RobotExecution& winner = robots.at(*allocation.robot);
    winner.assign(now, request, allocation.bid);
    outcome.robot = winner.id();
    outcome.awarded = now;
    outcome.state = RequestOutcome::State::in_progress;
    outcome.reason = Infeasibility::none;
  } else {
    outcome.state = RequestOutcome::State::rejected;
    outcome.reason = allocation.reason;
  }
}

void record(const RobotId& robot, const ExecutionEvent& e, const std::map<RequestId, std::size_t>& outcome_of,
            SimulationResult& result) {
  result.events.push_back({robot, e});
  if (e.request < 0) return;
  RequestOutcome& o = result.outcomes[outcome_of.at(e.request)];
  if (e.kind == ExecutionEvent::Kind::picked_up) o.picked_up = e.time;
  if (e.kind == ExecutionEvent::Kind::delivered) {
    o.delivered = e.time;
    o.penalty = e.penalty;
    o.state = RequestOutcome::State::completed;
  }
}

// One robot's body on a fitted floor: the segment under way, as planned when it set off, and
// when and with what battery it really ends.
struct FloorBody {
  bool under_way = false;
  Segment leg;
  Millis actual_end = 0;
  double energy_end_j = 0;
  bool delay_known = false;  // its robot has re-timed the plan for the late end
  Millis next_report = 0;    // when the body next reports its progress to its robot
};

// What happens next to a body: a wait ends, it reports (its robot checks its hard requests), its
// robot learns the leg is late (at the leg's planned end), or it arrives.
enum class BodyEvent { wait_end, report, late, arrival };

bool same_leg(const Segment& a, const Segment& b) {
  return a.kind == b.kind && a.from == b.from && a.to == b.to && a.begin == b.begin;
}

// A body setting off on `front`: a leg's time and energy drawn for its kind (the queue's seconds
// for a leg to a dock, at least a quarter of the expected time driven); a charge as planned.
FloorBody set_off(const Segment& front, const RobotClass& robot_class, const FloorClass& floor, Millis report_interval,
                  const DistanceTable& map, const EnergyModel& eq3, std::mt19937_64& draws) {
  FloorBody body{true, front, front.end, front.energy_end_j, false, front.begin + report_interval};
  if (front.kind != Segment::Kind::travel) return body;
  const double meters = map.meters(front.from, front.to);
  const auto expected =
      static_cast<double>(robot_class.travel.expected.at(meters, robot_class.speed_mps, map.is_dock(front.from)));
  double driven = 0, energy_ratio = 1;
  if (map.is_dock(front.to)) {
    driven = std::max(0.25 * expected, expected + 1000.0 * draw_quantile(floor.to_dock.time, draws));
    energy_ratio = draw_quantile(floor.to_dock.energy_ratio, draws);
  } else {
    const FloorDraws& kind = map.is_dock(front.from) ? floor.from_dock : floor.between_places;
    driven = expected * draw_quantile(kind.time, draws);
    energy_ratio = draw_quantile(kind.energy_ratio, draws);
  }
  body.actual_end = front.begin + static_cast<Millis>(std::llround(driven));
  body.energy_end_j = std::max(0.0, front.energy_begin_j - eq3.travel_energy(robot_class, meters, front.load_kg) * energy_ratio);
  return body;
}

}  // namespace

SimulationOptions as_the_agents_on(FloorModel floor, const Fleet& fleet, const Map& map) {
  SimulationOptions options;
  options.class_travel = true;
  options.planning.bound_sum = BoundSum::quadrature;
  options.waiting_places = waiting_places(fleet, map);
  options.floor = std::move(floor);
  return options;
}

FleetSimulator::FleetSimulator(const Fleet& fleet, const DistanceTable& map, SimulationOptions options)
    : fleet_(fleet), map_(map), options_(options), energy_(fleet.energy) {
  fleet.check_against(map);
  if (!options.waiting_places.empty() && options.waiting_places.size() != fleet.robot_count())
    throw std::invalid_argument("simulation: one waiting place per robot, or none");
  planners_.reserve(fleet.classes.size());
  class_energy_.reserve(fleet.classes.size());  // never reallocated: the planners refer to it
  for (std::size_t c = 0; c < fleet.classes.size(); ++c) {
    class_energy_.emplace_back(fleet.energy, options.class_travel ? fleet.classes[c].energy_factor : 1.0);
    PlanningOptions planning = options.planning;
    if (options.class_travel) {  // as the agents plan (robot_agent)
      planning.travel = fleet.classes[c].travel;
      planning.charge_wait_bound = seconds_to_millis(fleet.energy.charging_time_s);
    }
    planners_.emplace_back(fleet.classes[c], fleet.efficiency(static_cast<int>(c)), map, class_energy_[c], planning);
  }
}

std::vector<RobotExecution> FleetSimulator::starting_robots() const {
  std::vector<RobotExecution> robots;
  const std::vector<RobotId> ids = fleet_.robots();
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const RobotClass& cls = fleet_.robot_class(ids[k].cls);
    ExecutionOptions execution = options_.execution;
    if (!options_.waiting_places.empty()) execution.waiting_place = options_.waiting_places[k];
    robots.emplace_back(ids[k], planners_[static_cast<std::size_t>(ids[k].cls)], map_.find(cls.start_dock), 0,
                        cls.initial_energy_j, execution);
  }
  return robots;
}

SimulationResult FleetSimulator::run(const std::vector<ServiceRequest>& requests) const {
  return run(requests, AuctionPolicy(options_.winner, options_.bid_method));
}

SimulationResult FleetSimulator::run(const std::vector<ServiceRequest>& requests,
                                     const AllocationPolicy& policy) const {
  if (options_.floor) return run_on_floor(requests, policy);
  std::vector<RobotExecution> robots = starting_robots();
  SimulationResult result;
  std::map<RequestId, std::size_t> outcome_of;
  auto advance_all = [&](Millis t) {
    for (auto& robot : robots)
      for (const ExecutionEvent& e : robot.advance_to(t)) record(robot.id(), e, outcome_of, result);
  };

  Millis previous_arrival = 0;
  for (const ServiceRequest& request : requests) {
    if (request.arrival < previous_arrival) throw std::invalid_argument("requests must be sorted by arrival");
    previous_arrival = request.arrival;
    advance_all(request.arrival);
    outcome_of[request.id] = result.outcomes.size();
    result.outcomes.emplace_back().id = request.id;
    apply_allocation(request.arrival, request, policy, robots, outcome_of, result);
  }
  Millis end = previous_arrival;
  for (const auto& robot : robots) end = std::max(end, robot.plan_end());
  advance_all(end);
  advance_all(end + energy_.charging_time() * 2 + seconds_to_millis(3600));  // let idle robots finish charging

  count_outcomes(result);
  return result;
}

SimulationResult FleetSimulator::run_on_floor(const std::vector<ServiceRequest>& requests,
                                              const AllocationPolicy& policy) const {
  const FloorModel& floor = *options_.floor;
  if (floor.classes.size() != fleet_.classes.size())
    throw std::invalid_argument("simulation: the floor model has " + std::to_string(floor.classes.size()) +
                                " classes, the fleet " + std::to_string(fleet_.classes.size()));
  std::vector<RobotExecution> robots = starting_robots();
  std::vector<FloorBody> bodies(robots.size());
  std::vector<std::mt19937_64> draws;
  for (std::size_t k = 0; k < robots.size(); ++k) draws.emplace_back(options_.seed * 1000003ULL + k);
  SimulationResult result;
  std::map<RequestId, std::size_t> outcome_of;
  std::map<RequestId, ServiceRequest> request_of;
  std::vector<std::pair<Millis, RequestId>> to_auction;  // dropped or released, in time order

  // Each class learns its travel times from the legs its robots drive, as the agents do from
  // their own and their class's legs (hmr/travel_model.hpp), and re-plans when what it learned
  // no longer plans alike; deque: the robots refer to their planners.
  std::vector<TravelEstimator> learners;
  std::deque<RobotPlanner> learned_planners;
  for (const RobotClass& cls : fleet_.classes) learners.emplace_back(cls.travel);
  auto learn = [&](std::size_t k, const Segment& leg, Millis arrived) {
    const auto c = static_cast<std::size_t>(robots[k].id().cls);
    const RobotClass& cls = fleet_.classes[c];
    // A leg to a dock ends when a charging slot is free: its wait is the dock's, not travel.
    if (map_.is_dock(leg.to) || !learners[c].add({map_.meters(leg.from, leg.to) / cls.speed_mps,
                                                   millis_to_seconds(arrived - leg.begin), map_.is_dock(leg.from)}))
      return;
    const RobotPlanner& current = robots[k].planner();
    if (plans_alike(learners[c].model(), current.options().travel, cls.speed_mps)) return;
    PlanningOptions options = current.options();
    options.travel = learners[c].model();
    const RobotPlanner& next =
        learned_planners.emplace_back(cls, fleet_.efficiency(static_cast<int>(c)), map_, class_energy_[c], options);
    for (RobotExecution& robot : robots)
      if (static_cast<std::size_t>(robot.id().cls) == c) robot.use_planner(arrived, next);
  };

  // When the body of robot k next changes anything: a wait's end, a late leg's planned end (its
  // robot learns it is late), the true end of a leg or charge. Sets off a body on a new segment.
  auto next_event = [&](std::size_t k) -> std::optional<std::pair<Millis, BodyEvent>> {
    const auto& plan = robots[k].plan();
    if (plan.empty()) return std::nullopt;
    const Segment& front = plan.front();
    if (front.kind == Segment::Kind::wait) return std::pair{front.end, BodyEvent::wait_end};
    FloorBody& body = bodies[k];
    if (!body.under_way || !same_leg(body.leg, front))
      body = set_off(front, robots[k].planner().robot_class(), floor.classes[static_cast<std::size_t>(robots[k].id().cls)],
                     floor.report_interval, map_, energy_, draws[k]);
    std::pair next{body.actual_end, BodyEvent::arrival};
    if (!body.delay_known && body.actual_end > front.end) next = {std::max(front.end, front.begin), BodyEvent::late};
    const auto& srl = robots[k].srl();
    const bool hard_to_watch = std::any_of(srl.begin(), srl.end(), [](const ScheduledRequest& e) {
      return e.request.hard() && !e.picked_up;
    });
    if (hard_to_watch && floor.report_interval > 0 && body.next_report < next.first)
      next = {body.next_report, BodyEvent::report};
    return next;
  };

  auto finish_all_waits = [&](Millis now) {
    for (auto& robot : robots)
      for (const ExecutionEvent& e : robot.finish_waits(now)) record(robot.id(), e, outcome_of, result);
  };
  auto reauction = [&](Millis now) {
    while (!to_auction.empty() && to_auction.front().first <= now) {
      const auto [at, id] = to_auction.front();
      to_auction.erase(to_auction.begin());
      finish_all_waits(at);
      ++result.reauctions;
      apply_allocation(at, request_of.at(id), policy, robots, outcome_of, result);
    }
  };

  // Robot k lets go of these hard requests, as the agents' monitoring does: each while a robot at
  // its pickup could still make it and, when `last_chance`, only if the next report would come
  // too late for that.
  auto release = [&](std::size_t k, Millis now, const std::vector<RequestId>& late, bool last_chance) {
    RobotExecution& robot = robots[k];
    const Millis margin = robot.planner().options().hard_deadline_margin;
    for (RequestId id : late) {
      const ServiceRequest& r = request_of.at(id);
      const Millis quickest = quickest_delivery(fleet_, map_, r);
      if (last_chance && now + floor.report_interval + quickest <= r.deadline - margin) continue;
      if (now + quickest <= r.deadline - margin && robot.cancel(now, id)) to_auction.emplace_back(now, id);
    }
  };
  // The robot has learned that the leg under way ends late: it re-times its plan and lets go of
  // the hard requests that plan makes late at the expected times.
  auto learn_delay = [&](std::size_t k, Millis now) {
    bodies[k].delay_known = true;
    if (robots[k].delay_front(now, bodies[k].actual_end)) release(k, now, robots[k].late_hard_requests(now), false);
  };
  // A body's report: at the last report that can, the robot lets go of a hard request its plan
  // delivers late at the bound.
  auto report = [&](std::size_t k, Millis now) {
    bodies[k].next_report = now + floor.report_interval;
    release(k, now, robots[k].late_hard_requests(now, true), true);
  };

  auto handle = [&](std::size_t k, const std::vector<ExecutionEvent>& events) {
    for (const ExecutionEvent& e : events) {
      record(robots[k].id(), e, outcome_of, result);
      if (e.kind == ExecutionEvent::Kind::dropped) to_auction.emplace_back(e.time, e.request);
    }
  };

  // Every body event up to and including `t`, in time order over the fleet (ties: robot order),
  // each re-auction as soon as its request is let go.
  auto advance_all = [&](Millis t) {
    while (true) {
      std::optional<std::size_t> first;
      Millis when = 0;
      BodyEvent what = BodyEvent::arrival;
      for (std::size_t k = 0; k < robots.size(); ++k) {
        const auto next = next_event(k);
        if (next && next->first <= t && (!first || next->first < when)) {
          first = k;
          std::tie(when, what) = *next;
        }
      }
      if (!to_auction.empty() && to_auction.front().first <= t && (!first || to_auction.front().first <= when)) {
        reauction(to_auction.front().first);
        continue;
      }
      if (!first) break;
      RobotExecution& robot = robots[*first];
      FloorBody& body = bodies[*first];
      switch (what) {
        case BodyEvent::wait_end: handle(*first, robot.finish_waits(when)); break;
        case BodyEvent::report: report(*first, when); break;
        case BodyEvent::late: learn_delay(*first, when); break;
        case BodyEvent::arrival: {
          body.under_way = false;
          const Segment leg = body.leg;
          handle(*first, robot.complete_front(body.actual_end, body.energy_end_j));
          if (leg.kind == Segment::Kind::travel && options_.floor_learning) learn(*first, leg, body.actual_end);
          break;
        }
      }
    }
    finish_all_waits(t);
  };

  Millis previous_arrival = 0;
  for (const ServiceRequest& request : requests) {
    if (request.arrival < previous_arrival) throw std::invalid_argument("requests must be sorted by arrival");
    previous_arrival = request.arrival;
    const Millis now = request.arrival + floor.award_delay;
    advance_all(now);
    outcome_of[request.id] = result.outcomes.size();
    request_of[request.id] = request;
    result.outcomes.emplace_back().id = request.id;
    apply_allocation(now, request, policy, robots, outcome_of, result);
  }
  // Until every accepted request is delivered, then long enough for idle robots to charge.
  const auto busy = [&] {
    return !to_auction.empty() ||
           std::any_of(robots.begin(), robots.end(), [](const RobotExecution& r) { return !r.srl().empty(); });
  };
  Millis end = previous_arrival + floor.award_delay;
  const Millis step = seconds_to_millis(60);
  const Millis give_up = end + seconds_to_millis(4 * 3600);
  while (busy() && end < give_up) advance_all(end += step);
  advance_all(end + energy_.charging_time() * 2 + seconds_to_millis(3600));
  count_outcomes(result);
  return result;
}

void FleetSimulator::count_outcomes(SimulationResult& result) {
  std::stable_sort(result.events.begin(), result.events.end(),
                   [](const RobotEvent& a, const RobotEvent& b) { return a.event.time < b.event.time; });
  for (const RequestOutcome& o : result.outcomes) {
    if (o.state == RequestOutcome::State::completed) {
      ++result.completed;
      result.total_penalty += o.penalty;
      result.makespan = std::max(result.makespan, o.delivered);
    } else if (o.state == RequestOutcome::State::rejected) {
      ++result.rejected;
    } else {
      throw std::logic_error("request " + std::to_string(o.id) + " was awarded but never delivered");
    }
  }
}

}  // namespace hmr
