#include "hmr/eval/fleet_simulator.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>

#include "hmr/eval/allocation_policies.hpp"

namespace hmr {

FleetSimulator::FleetSimulator(const Fleet& fleet, const DistanceTable& map, SimulationOptions options)
    : fleet_(fleet), map_(map), options_(options), energy_(fleet.energy) {
  fleet.check_against(map);
  if (!options.waiting_places.empty() && options.waiting_places.size() != fleet.robot_count())
    throw std::invalid_argument("simulation: one waiting place per robot, or none");
  planners_.reserve(fleet.classes.size());
  for (std::size_t c = 0; c < fleet.classes.size(); ++c) {
    PlanningOptions planning = options.planning;
    if (options.class_travel) {  // as the agents plan (robot_agent)
      planning.travel = fleet.classes[c].travel;
      planning.charge_wait_bound = seconds_to_millis(fleet.energy.charging_time_s);
    }
    planners_.emplace_back(fleet.classes[c], fleet.efficiency(static_cast<int>(c)), map, energy_, planning);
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
  std::vector<RobotExecution> robots = starting_robots();
  SimulationResult result;
  std::map<RequestId, std::size_t> outcome_of;
  auto advance_all = [&](Millis t) {
    for (auto& robot : robots) {
      for (const ExecutionEvent& e : robot.advance_to(t)) {
        result.events.push_back({robot.id(), e});
        if (e.request < 0) continue;
        RequestOutcome& o = result.outcomes[outcome_of.at(e.request)];
        if (e.kind == ExecutionEvent::Kind::picked_up) o.picked_up = e.time;
        if (e.kind == ExecutionEvent::Kind::delivered) {
          o.delivered = e.time;
          o.penalty = e.penalty;
          o.state = RequestOutcome::State::completed;
        }
      }
    }
  };

  Millis previous_arrival = 0;
  for (const ServiceRequest& request : requests) {
    if (request.arrival < previous_arrival) throw std::invalid_argument("requests must be sorted by arrival");
    previous_arrival = request.arrival;
    advance_all(request.arrival);
    outcome_of[request.id] = result.outcomes.size();
    RequestOutcome& outcome = result.outcomes.emplace_back();
    outcome.id = request.id;
    const Allocation allocation = policy.allocate(request.arrival, request, robots);
    for (const Transfer& t : allocation.transfers) {
      RobotExecution& from = robots.at(t.from);
      const auto it = std::find_if(from.srl().begin(), from.srl().end(),
                                   [&](const ScheduledRequest& e) { return e.request.id == t.request; });
      if (it == from.srl().end() || it->picked_up || t.from == t.to)
        throw std::logic_error("transfer of request " + std::to_string(t.request) + " from a robot that cannot give it");
      const ServiceRequest moved = it->request;
      from.cancel(request.arrival, t.request);
      robots.at(t.to).assign(request.arrival, moved, t.bid);
      result.outcomes[outcome_of.at(t.request)].robot = robots.at(t.to).id();
      ++result.transfers;
    }
    if (allocation.robot) {
      RobotExecution& winner = robots.at(*allocation.robot);
      winner.assign(request.arrival, request, allocation.bid);
      outcome.robot = winner.id();
      outcome.awarded = request.arrival;
      outcome.state = RequestOutcome::State::in_progress;
    } else {
      outcome.reason = allocation.reason;
    }
  }
  Millis end = previous_arrival;
  for (const auto& robot : robots) end = std::max(end, robot.plan_end());
  advance_all(end);
  advance_all(end + energy_.charging_time() * 2 + seconds_to_millis(3600));  // let idle robots finish charging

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
  return result;
}

}  // namespace hmr
