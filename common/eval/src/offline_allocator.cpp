#include "hmr/eval/offline_allocator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <stdexcept>
#include <tuple>

#include "hmr/auction.hpp"
#include "hmr/eval/allocators.hpp"

namespace hmr {

namespace {

constexpr std::size_t kNoRobot = std::numeric_limits<std::size_t>::max();
constexpr double kCannot = std::numeric_limits<double>::infinity();

// The planners every robot of a class shares, with the on-board reading of eq. 7: a clairvoyant
// robot holds a request only from the moment it sets off for it (docs/offline.md).
class Planners {
 public:
  // `capacity_slack_kg` is added to every capacity: the replay adds up the same demands as the
  // plan in another order, which can round a load planned at exactly the capacity a hair over.
  Planners(const Fleet& fleet, const DistanceTable& map, PlanningOptions options, double capacity_slack_kg = 0)
      : energy_(fleet.energy), classes_(fleet.classes) {
    fleet.check_against(map);
    options.capacity = CapacityRule::on_board;
    by_class_.reserve(classes_.size());
    for (std::size_t c = 0; c < classes_.size(); ++c) {
      RobotClass& cls = classes_[c];
      cls.capacity_kg += capacity_slack_kg;
      by_class_.emplace_back(cls, fleet.efficiency(static_cast<int>(c)), map, energy_, options);
      starts_.push_back({map.find(cls.start_dock), 0, cls.initial_energy_j});
    }
  }
  Planners(const Planners&) = delete;  // the planners refer to energy_
  Planners& operator=(const Planners&) = delete;

  const RobotPlanner& of(RobotId robot) const { return by_class_[static_cast<std::size_t>(robot.cls)]; }
  // Every robot starts at its class's dock at t = 0 with a full battery.
  const RobotPlanState& start(RobotId robot) const { return starts_[static_cast<std::size_t>(robot.cls)]; }
  const EnergyModel& energy() const { return energy_; }

 private:
  EnergyModel energy_;
  std::vector<RobotClass> classes_;  // by_class_ refers to these
  std::vector<RobotPlanner> by_class_;
  std::vector<RobotPlanState> starts_;
};

struct Route {
  std::vector<ScheduledRequest> srl;
  std::vector<Stop> sequence;
  std::vector<std::size_t> members;  // the request (index in the stream) of each SRL entry
  Millis penalty = 0;
  double used_energy_j = 0;
  std::uint64_t version = 0;  // 0 when empty, otherwise unique to this content: keys the bid cache
};

// The objective, lexicographic as the paper's: fewest rejections, then least total penalty
// (eq. 10); then least energy, which keeps robots free for what the first two still need.
struct Score {
  std::size_t rejected = 0;
  Millis penalty = 0;
  double energy_j = 0;
  auto operator<=>(const Score&) const = default;
};

struct Solution {
  std::vector<Route> routes;          // one per robot, fleet order
  std::vector<std::size_t> route_of;  // per request: its robot, or kNoRobot when rejected

  Solution(std::size_t robots, std::size_t requests) : routes(robots), route_of(requests, kNoRobot) {}

  std::vector<std::size_t> rejected() const {
    std::vector<std::size_t> out;
    for (std::size_t j = 0; j < route_of.size(); ++j)
      if (route_of[j] == kNoRobot) out.push_back(j);
    return out;
  }

  Score score() const {
    Score s;
    s.rejected = static_cast<std::size_t>(std::count(route_of.begin(), route_of.end(), kNoRobot));
    for (const Route& r : routes) {
      s.penalty += r.penalty;
      s.energy_j += r.used_energy_j;
    }
    return s;
  }
};

// Uniform draws of our own over mt19937_64 (fully specified), so a seed gives the same search
// with any standard library.
class Draw {
 public:
  explicit Draw(std::uint64_t seed) : rng_(seed) {}
  double unit() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }
  std::size_t index(std::size_t n) { return static_cast<std::size_t>(rng_() % n); }

 private:
  std::mt19937_64 rng_;
};

class Search {
 public:
  Search(const Fleet& fleet, const DistanceTable& map, const std::vector<ServiceRequest>& requests,
         const SimulationOptions& options, const OfflineOptions& offline)
      : requests_(requests), map_(map), options_(options), offline_(offline), planners_(fleet, map, options.planning),
        robots_(fleet.robots()), class_count_(fleet.classes.size()),
        cache_(requests.size() * robots_.size()), empty_cache_(requests.size() * class_count_), draw_(offline.seed) {
    for (const RobotClass& cls : fleet.classes) cruise_power_w_.push_back(planners_.energy().cruise_power(cls, 0.0));
  }

  OfflinePlan run();

 private:
  const Bid& insertion(std::size_t request, std::size_t robot, const Route& route);
  double cost(const Bid& bid, std::size_t robot, const Route& route) const;
  void insert(Solution& s, std::size_t request, std::size_t robot);
  // Takes a request out of its route, unless the rest would then no longer fit.
  void remove(Solution& s, std::size_t request);
  Solution arrival_order_greedy();
  void insert_by_regret(Solution& s, std::vector<std::size_t> pool);
  std::vector<std::size_t> choose_removals(const Solution& s);
  std::vector<Millis> lateness(const Solution& s) const;

  const std::vector<ServiceRequest>& requests_;
  const DistanceTable& map_;
  SimulationOptions options_;
  OfflineOptions offline_;
  Planners planners_;
  std::vector<RobotId> robots_;
  std::size_t class_count_;
  std::vector<double> cruise_power_w_;  // per class, empty
  struct CachedBid {
    std::uint64_t version = 0;  // of the route it was computed on; 0: none
    Bid bid;
  };
  std::vector<CachedBid> cache_;                // request × robot
  std::vector<std::optional<Bid>> empty_cache_;  // request × class: every empty route of a class is alike
  std::uint64_t next_version_ = 1;
  Draw draw_;
};

const Bid& Search::insertion(std::size_t request, std::size_t robot, const Route& route) {
  const RobotId id = robots_[robot];
  auto bid = [&] {
    return compute_bid(planners_.of(id), planners_.start(id), route.srl, route.sequence, requests_[request], id,
                       options_.bid_method);
  };
  if (route.srl.empty()) {
    std::optional<Bid>& e = empty_cache_[request * class_count_ + static_cast<std::size_t>(id.cls)];
    if (!e) e = bid();
    return *e;
  }
  CachedBid& c = cache_[request * robots_.size() + robot];
  if (c.version != route.version) c = {route.version, bid()};
  return c.bid;
}

double Search::cost(const Bid& bid, std::size_t robot, const Route& route) const {
  if (!bid.feasible()) return kCannot;
  const double driving_s =
      (bid.used_energy_j - route.used_energy_j) / cruise_power_w_[static_cast<std::size_t>(robots_[robot].cls)];
  return millis_to_seconds(bid.marginal_penalty) + offline_.driving_weight * driving_s;
}

void Search::insert(Solution& s, std::size_t request, std::size_t robot) {
  Route& route = s.routes[robot];
  const Bid bid = insertion(request, robot, route);
  apply_bid(route.srl, route.sequence, requests_[request], bid);
  route.members.push_back(request);
  route.penalty = bid.penalty;
  route.used_energy_j = bid.used_energy_j;
  route.version = next_version_++;
  s.route_of[request] = robot;
}

void Search::remove(Solution& s, std::size_t request) {
  const std::size_t robot = s.route_of[request];
  Route& route = s.routes[robot];
  const auto entry = static_cast<std::uint16_t>(
      std::find(route.members.begin(), route.members.end(), request) - route.members.begin());
  std::vector<ScheduledRequest> srl = route.srl;
  srl.erase(srl.begin() + entry);
  std::vector<Stop> sequence;
  for (Stop stop : route.sequence) {
    if (stop.request == entry) continue;
    stop.request -= stop.request > entry;
    sequence.push_back(stop);
  }
  const RobotId id = robots_[robot];
  const Timeline timeline = planners_.of(id).evaluate(planners_.start(id), srl, sequence);
  // Rarely, dropping stops moves a charging detour so that the rest no longer fits.
  if (!timeline.feasible()) return;
  route.srl = std::move(srl);
  route.sequence = std::move(sequence);
  route.members.erase(route.members.begin() + entry);
  route.penalty = timeline.total_penalty;
  route.used_energy_j = timeline.used_energy_j;
  route.version = route.srl.empty() ? 0 : next_version_++;
  s.route_of[request] = kNoRobot;
}

// What hmr-odta would decide if it knew the future: requests in arrival order, each to the robot
// the auction's winner rule picks, on routes planned from t = 0.
Solution Search::arrival_order_greedy() {
  Solution s(robots_.size(), requests_.size());
  std::vector<Bid> bids(robots_.size());
  for (std::size_t j = 0; j < requests_.size(); ++j) {
    for (std::size_t r = 0; r < robots_.size(); ++r) {
      bids[r] = insertion(j, r, s.routes[r]);
      bids[r].robot = robots_[r];  // an empty route's bid is shared by its class
    }
    if (const auto winner = select_winner(bids, options_.winner)) insert(s, j, *winner);
  }
  return s;
}

// Regret-2 insertion: repeatedly places the request that would lose most by not getting its best
// robot (the one with a single possible robot first); a request no robot can take is rejected.
void Search::insert_by_regret(Solution& s, std::vector<std::size_t> pool) {
  const std::size_t robot_count = robots_.size();
  std::vector<double> costs(pool.size() * robot_count);
  struct Choice {
    std::size_t best = kNoRobot, second = kNoRobot;
  };
  std::vector<Choice> choice(pool.size());
  auto cost_of = [&](std::size_t k, std::size_t r) -> double& { return costs[k * robot_count + r]; };
  auto better = [&](std::size_t k, std::size_t a, std::size_t b) {  // robot a is a better home than b
    return b == kNoRobot || std::tie(cost_of(k, a), a) < std::tie(cost_of(k, b), b);
  };
  auto offer = [&](std::size_t k, std::size_t r) {
    if (cost_of(k, r) == kCannot) return;
    Choice& c = choice[k];
    if (better(k, r, c.best)) {
      c.second = c.best;
      c.best = r;
    } else if (better(k, r, c.second)) {
      c.second = r;
    }
  };
  auto rescan = [&](std::size_t k) {
    choice[k] = {};
    for (std::size_t r = 0; r < robot_count; ++r) offer(k, r);
  };
  for (std::size_t k = 0; k < pool.size(); ++k) {
    for (std::size_t r = 0; r < robot_count; ++r)
      cost_of(k, r) = cost(insertion(pool[k], r, s.routes[r]), r, s.routes[r]);
    rescan(k);
  }

  std::vector<std::size_t> open(pool.size());
  for (std::size_t k = 0; k < open.size(); ++k) open[k] = k;
  while (!open.empty()) {
    std::size_t pick = 0;
    double pick_regret = -1;
    for (std::size_t i = 0; i < open.size(); ++i) {
      const Choice& c = choice[open[i]];
      if (c.best == kNoRobot) continue;
      const double regret = c.second == kNoRobot ? kCannot : cost_of(open[i], c.second) - cost_of(open[i], c.best);
      if (regret > pick_regret) {
        pick = i;
        pick_regret = regret;
      }
    }
    if (pick_regret < 0) break;  // what is left fits nowhere: rejected
    const std::size_t k = open[pick];
    const std::size_t robot = choice[k].best;
    insert(s, pool[k], robot);
    open.erase(open.begin() + static_cast<std::ptrdiff_t>(pick));
    for (const std::size_t other : open) {
      cost_of(other, robot) = cost(insertion(pool[other], robot, s.routes[robot]), robot, s.routes[robot]);
      if (choice[other].best == robot || choice[other].second == robot)
        rescan(other);
      else
        offer(other, robot);
    }
  }
}

std::vector<Millis> Search::lateness(const Solution& s) const {
  std::vector<Millis> late(requests_.size(), 0);
  for (std::size_t r = 0; r < s.routes.size(); ++r) {
    const Route& route = s.routes[r];
    if (route.penalty == 0) continue;
    const Timeline t = planners_.of(robots_[r]).evaluate(planners_.start(robots_[r]), route.srl, route.sequence);
    for (const PlannedStop& ps : t.stops)
      if (ps.stop.kind == StopKind::dropoff)
        late[route.members[ps.stop.request]] = penalty(ps.start, route.srl[ps.stop.request].request.deadline);
  }
  return late;
}

// Three ways to pick what to take out, in turn at random: at random; requests related to a seed
// (close in earliest time and in place; the seed is a rejected or late request when there is one,
// so that room is made where it is missing); the latest requests.
std::vector<std::size_t> Search::choose_removals(const Solution& s) {
  std::vector<std::size_t> assigned, troubled;
  const std::vector<Millis> late = lateness(s);
  for (std::size_t j = 0; j < requests_.size(); ++j) {
    if (s.route_of[j] != kNoRobot) assigned.push_back(j);
    if (s.route_of[j] == kNoRobot || late[j] > 0) troubled.push_back(j);
  }
  const std::size_t lo = std::min(offline_.min_removed, assigned.size());
  const std::size_t hi = std::min(std::max(offline_.max_removed, lo), assigned.size());
  const std::size_t k = lo + draw_.index(hi - lo + 1);
  if (k == 0) return {};

  // Ranked candidates, taken by a skewed draw that mostly picks the first ones.
  auto take_skewed = [&](std::vector<std::size_t> ranked) {
    std::vector<std::size_t> out;
    while (out.size() < k && !ranked.empty()) {
      const double u = draw_.unit();
      const auto i = static_cast<std::size_t>(u * u * u * static_cast<double>(ranked.size()));
      out.push_back(ranked[i]);
      ranked.erase(ranked.begin() + static_cast<std::ptrdiff_t>(i));
    }
    return out;
  };
  switch (draw_.index(3)) {
    case 0: {
      const std::vector<std::size_t>& seeds = !troubled.empty() && draw_.unit() < 0.5 ? troubled : assigned;
      const ServiceRequest& seed = requests_[seeds[draw_.index(seeds.size())]];
      auto distance = [&](std::size_t j) {  // seconds and metres, weighed alike
        const ServiceRequest& r = requests_[j];
        return std::abs(millis_to_seconds(r.earliest - seed.earliest)) + map_.meters(r.pickup, seed.pickup) +
               map_.meters(r.dropoff, seed.dropoff);
      };
      std::stable_sort(assigned.begin(), assigned.end(),
                       [&](std::size_t a, std::size_t b) { return distance(a) < distance(b); });
      return take_skewed(std::move(assigned));
    }
    case 1:
      std::stable_sort(assigned.begin(), assigned.end(), [&](std::size_t a, std::size_t b) { return late[a] > late[b]; });
      if (late[assigned.front()] > 0) return take_skewed(std::move(assigned));
      [[fallthrough]];
    default:
      for (std::size_t i = 0; i < k; ++i) std::swap(assigned[i], assigned[i + draw_.index(assigned.size() - i)]);
      assigned.resize(k);
      return assigned;
  }
}

OfflinePlan Search::run() {
  // Nothing rejected and nothing late: no plan does better on the objective.
  auto perfect = [](const Score& s) { return s.rejected == 0 && s.penalty == 0; };
  Solution current = arrival_order_greedy();
  if (!perfect(current.score())) {
    Solution regret(robots_.size(), requests_.size());
    insert_by_regret(regret, regret.rejected());  // every request, none placed yet
    if (regret.score() < current.score()) current = std::move(regret);
  }
  insert_by_regret(current, current.rejected());  // the greedy start may have room for some by now
  Score current_score = current.score();

  const auto iterations =
      requests_.empty() ? 0 : static_cast<std::size_t>(std::llround(offline_.iterations_per_request *
                                                                     static_cast<double>(requests_.size())));
  std::size_t it = 0;
  for (; it < iterations && !perfect(current_score); ++it) {
    Solution candidate = current;
    for (const std::size_t j : choose_removals(candidate)) remove(candidate, j);
    insert_by_regret(candidate, candidate.rejected());  // what was taken out and what was rejected
    const Score score = candidate.score();
    if (score <= current_score) {  // sideways moves too: they let the search cross plateaus
      current = std::move(candidate);
      current_score = score;
    }
  }

  OfflinePlan plan;
  plan.iterations = it;
  plan.total_penalty = current_score.penalty;
  for (std::size_t r = 0; r < robots_.size(); ++r) {
    Route& route = current.routes[r];
    const Timeline timeline = planners_.of(robots_[r]).evaluate(planners_.start(robots_[r]), route.srl, route.sequence);
    for (const PlannedStop& ps : timeline.stops)
      if (ps.stop.kind == StopKind::dropoff) plan.deliveries[route.srl[ps.stop.request].request.id] = ps.start;
    plan.routes.push_back({robots_[r], std::move(route.srl), std::move(route.sequence)});
  }
  for (const std::size_t j : current.rejected()) plan.rejected.push_back(requests_[j].id);
  return plan;
}

}  // namespace

OfflinePlan plan_offline(const Fleet& fleet, const DistanceTable& map, const std::vector<ServiceRequest>& requests,
                         const SimulationOptions& options, const OfflineOptions& offline) {
  return Search(fleet, map, requests, options, offline).run();
}

SimulationResult execute_offline(const Fleet& fleet, const DistanceTable& map,
                                 const std::vector<ServiceRequest>& requests, const OfflinePlan& plan,
                                 const SimulationOptions& options) {
  const Planners planners(fleet, map, options.planning, 1e-6);
  std::map<RequestId, std::size_t> index_of;
  SimulationResult result;
  for (const ServiceRequest& r : requests) {
    index_of[r.id] = result.outcomes.size();
    result.outcomes.push_back({});
    result.outcomes.back().id = r.id;
  }

  for (const OfflineRoute& route : plan.routes) {
    const RobotPlanner& planner = planners.of(route.robot);
    const RobotPlanState& start = planners.start(route.robot);
    const Timeline planned = planner.evaluate(start, route.srl, route.sequence);
    if (!planned.feasible())
      throw std::invalid_argument("offline plan: the route of " + route.robot.str() + " is infeasible (" +
                                  to_string(planned.status) + ")");
    // Where each stop is in the whole route, to hand requests over at their planned positions.
    std::map<std::pair<RequestId, StopKind>, std::size_t> position;
    for (std::size_t i = 0; i < route.sequence.size(); ++i)
      position[{route.srl[route.sequence[i].request].request.id, route.sequence[i].kind}] = i;

    RobotExecution robot(route.robot, planner, start.location, start.time, start.energy_j, options.execution);
    auto advance = [&](Millis t) {
      for (const ExecutionEvent& e : robot.advance_to(t)) result.events.push_back({robot.id(), e});
    };
    Millis handover = start.time;
    for (std::size_t i = 0; i < route.sequence.size(); ++i) {
      if (route.sequence[i].kind != StopKind::pickup) continue;
      // Just before the robot leaves the stop before it: the leg under way is then still the one
      // the plan has, and the robot is never left free (an idle robot would go and charge).
      handover = std::max(handover, planned.stops[i].departure - 1);
      advance(handover);
      const ServiceRequest& request = route.srl[route.sequence[i].request].request;
      const RobotExecution::PlanningView view = robot.planning_view(handover);
      auto before = [&](std::size_t whole_route_position) {
        return static_cast<std::size_t>(std::count_if(view.sequence.begin(), view.sequence.end(), [&](Stop s) {
          return position.at({view.srl[s.request].request.id, s.kind}) < whole_route_position;
        }));
      };
      Bid placement;
      placement.robot = route.robot;
      placement.status = Infeasibility::none;
      placement.pickup_position = before(i);
      placement.dropoff_position = before(position.at({request.id, StopKind::dropoff})) + 1;
      try {
        robot.assign(handover, request, placement);
      } catch (const std::runtime_error&) {
        // Not seen in any run (docs/offline.md), but should the replay ever part from the plan
        // (an energy compared at a hair's breadth), the robot takes the request where it fits
        // best now, or it stays rejected.
        const Bid own = robot.bid(handover, request, options.bid_method);
        if (!own.feasible()) continue;
        robot.assign(handover, request, own);
      }
      RequestOutcome& o = result.outcomes[index_of.at(request.id)];
      o.robot = route.robot;
      o.awarded = handover;
      o.state = RequestOutcome::State::in_progress;
    }
    advance(robot.plan_end());
    advance(robot.plan_end() + planners.energy().charging_time() * 2 + seconds_to_millis(3600));  // a last charge
  }

  std::stable_sort(result.events.begin(), result.events.end(),
                   [](const RobotEvent& a, const RobotEvent& b) { return a.event.time < b.event.time; });
  for (const RobotEvent& e : result.events) {
    if (e.event.request < 0) continue;
    RequestOutcome& o = result.outcomes[index_of.at(e.event.request)];
    if (e.event.kind == ExecutionEvent::Kind::picked_up) o.picked_up = e.event.time;
    if (e.event.kind != ExecutionEvent::Kind::delivered) continue;
    o.delivered = e.event.time;
    o.penalty = e.event.penalty;
    o.state = RequestOutcome::State::completed;
    ++result.completed;
    result.total_penalty += o.penalty;
    result.makespan = std::max(result.makespan, o.delivered);
  }
  // A rejected request carries the largest reason any robot gives against its final route.
  for (std::size_t j = 0; j < requests.size(); ++j) {
    RequestOutcome& o = result.outcomes[j];
    if (o.state == RequestOutcome::State::in_progress)
      throw std::logic_error("request " + std::to_string(o.id) + " was handed over but never delivered");
    if (o.state != RequestOutcome::State::rejected) continue;
    ++result.rejected;
    o.reason = Infeasibility::type;
    for (const OfflineRoute& route : plan.routes) {
      const Bid bid = compute_bid(planners.of(route.robot), planners.start(route.robot), route.srl, route.sequence,
                                  requests[j], route.robot, options.bid_method);
      o.reason = std::max(o.reason, bid.status);
    }
  }
  return result;
}

SimulationResult simulate_offline(const Fleet& fleet, const DistanceTable& map,
                                  const std::vector<ServiceRequest>& requests, const SimulationOptions& options,
                                  const OfflineOptions& offline) {
  SimulationResult planned =
      execute_offline(fleet, map, requests, plan_offline(fleet, map, requests, options, offline), options);
  if (planned.rejected == 0 && planned.total_penalty == 0) return planned;
  SimulationResult online = simulate("hmr-odta", fleet, map, requests, options);
  return std::tie(online.rejected, online.total_penalty) < std::tie(planned.rejected, planned.total_penalty) ? online
                                                                                                            : planned;
}

}  // namespace hmr
