#include "hmr/agent/agent_core.hpp"

#include <gtest/gtest.h>

#include <deque>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <variant>

#include "hmr/eval/scenario.hpp"
#include "hmr/msg/request_messages.hpp"

namespace hmr::agent {
namespace {

using namespace std::chrono_literals;

// Simulated and wall time do not pass for each other: either in the other's place fails to compile.
template <class Sim, class Wall>
concept Ticks = requires(AgentCore& core, Sim sim, Wall wall, Outbox& out) { core.tick(sim, wall, out); };
static_assert(Ticks<Millis, WallTime>);
static_assert(!Ticks<Millis, Millis>);
static_assert(!Ticks<WallTime, WallTime>);

// Several agents exchanging their outboxes, messages delivered one at a time in a seeded
// random order (as a network may reorder across senders), with explicit sim and wall clocks.
// This drives the protocol logic alone; the DDS integration tests run the real processes.
class Fleetlet {
 public:
  using Message = std::variant<msg::AuctionCall, msg::Bid, msg::Offer, msg::Award, msg::AwardReply>;

  Fleetlet(const Fleet& fleet, const Map& map, std::vector<RobotId> robots, std::uint64_t seed,
           AgentConfig base = {})
      : fleet_(fleet), map_(map), rng_(seed) {
    for (const RobotId& id : robots) {
      AgentConfig config = base;
      config.self = id;
      agents_.push_back(std::make_unique<AgentCore>(config, fleet, map, 0));
    }
    for (auto& a : agents_)
      for (auto& b : agents_) {
        Outbox ignored;
        a->on_peer(b->id(), true, sim_, wall_, ignored);
      }
    tick_all();
    wall_ += base.discovery_grace;  // discovery settles
    tick_all();
  }

  AgentCore& agent(RobotId id) {
    for (auto& a : agents_)
      if (a->id() == id) return *a;
    throw std::out_of_range(id.str());
  }
  std::vector<std::unique_ptr<AgentCore>>& agents() { return agents_; }

  void post(const msg::ServiceRequest& r) {
    for (auto& a : agents_) {
      if (dead_.contains(a->id()) || (partitioned_ && !side_.contains(a->id()))) continue;
      Outbox out;
      a->on_request(r, sim_, wall_, out);
      collect(*a, out);
    }
  }
  void broadcast(const msg::TaskEvent& e) {
    const auto sender = RobotId::parse(e.robot);
    for (auto& a : agents_) {
      if (dead_.contains(a->id()) || (partitioned_ && sender && !same_side(a->id(), *sender))) continue;
      Outbox out;
      a->on_task_event(e, sim_, wall_, out);
      collect(*a, out);
    }
  }
  void kill(RobotId id) {
    dead_.insert(id);
    for (auto& a : agents_) {
      if (dead_.contains(a->id())) continue;
      Outbox out;
      a->on_peer(id, false, sim_, wall_, out);
      collect(*a, out);
    }
  }
  // The others lose sight of `id` (its presence lapsed) though it runs on and hears everything.
  void presume_dead(RobotId id) {
    for (auto& a : agents_) {
      if (a->id() == id || dead_.contains(a->id())) continue;
      Outbox out;
      a->on_peer(id, false, sim_, wall_, out);
      collect(*a, out);
    }
  }
  // The network splits: the robots of `side` and the rest no longer hear each other, and each
  // sees the other side's robots gone. Requests posted meanwhile reach `side` alone (where the
  // server is). Awards across the split are kept, to be heard on healing (transient-local).
  void partition(const std::set<RobotId>& side) {
    side_ = side;
    partitioned_ = true;
    tell_across(false);
  }
  void heal() {
    partitioned_ = false;
    tell_across(true);
    for (auto& [to, award] : held_back_) {
      Outbox out;
      agent(to).on_award(award, sim_, wall_, out);
      collect(agent(to), out);
    }
    held_back_.clear();
  }
  bool same_side(RobotId a, RobotId b) const { return side_.contains(a) == side_.contains(b); }
  // Delivers everything queued (in random order), advancing the wall clock a little per message.
  void settle(int max_messages = 200000) {
    for (int n = 0; n < max_messages && !queue_.empty(); ++n) {
      std::uniform_int_distribution<std::size_t> pick(0, std::min<std::size_t>(queue_.size(), 8) - 1);
      const std::size_t k = pick(rng_);  // reorder among the oldest few
      auto [sender, message] = queue_[k];
      queue_.erase(queue_.begin() + static_cast<std::ptrdiff_t>(k));
      wall_ += 1ms;
      for (auto& a : agents_) {
        if (a->id() == sender || dead_.contains(a->id())) continue;
        if (partitioned_ && !same_side(a->id(), sender)) {
          if (const auto* award = std::get_if<msg::Award>(&message)) held_back_.push_back({a->id(), *award});
          continue;
        }
        Outbox out;
        std::visit([&](const auto& m) { deliver(*a, m, out); }, message);
        collect(*a, out);
      }
    }
  }
  // Delivers queued messages one at a time until `done` holds (true) or none is left (false).
  template <class Done>
  bool settle_until(Done done) {
    while (!done()) {
      if (queue_.empty()) return false;
      settle(1);
    }
    return true;
  }
  // Lets protocol timers fire: wall time jumps, every agent ticks, queued messages settle.
  void run_timers(std::chrono::milliseconds wall_step, int rounds) {
    for (int i = 0; i < rounds; ++i) {
      wall_ += wall_step;
      tick_all();
      settle();
    }
  }
  void advance_sim(Millis to) {
    sim_ = to;
    tick_all();
    settle();
  }

  std::vector<msg::Award> awards;
  std::vector<msg::AuctionCall> calls;
  std::vector<msg::Bid> bids;
  std::vector<msg::Offer> offers;
  std::vector<msg::TaskEvent> events;
  std::map<RobotId, msg::MotionCommand> motions;  // the last command each robot gave its body
  std::set<RobotId> muted;  // robots whose messages are lost (a silent robot)

 private:
  void deliver(AgentCore& a, const msg::AuctionCall& m, Outbox& out) { a.on_call(m, sim_, wall_, out); }
  void deliver(AgentCore& a, const msg::Bid& m, Outbox& out) { a.on_bid(m, sim_, wall_, out); }
  void deliver(AgentCore& a, const msg::Offer& m, Outbox& out) { a.on_offer(m, sim_, wall_, out); }
  void deliver(AgentCore& a, const msg::Award& m, Outbox& out) { a.on_award(m, sim_, wall_, out); }
  void deliver(AgentCore& a, const msg::AwardReply& m, Outbox& out) { a.on_reply(m, sim_, wall_, out); }

  // Each robot learns that every robot across the split is gone (or back).
  void tell_across(bool alive) {
    for (auto& a : agents_)
      for (auto& b : agents_) {
        if (a == b || dead_.contains(a->id()) || same_side(a->id(), b->id())) continue;
        Outbox out;
        a->on_peer(b->id(), alive, sim_, wall_, out);
        collect(*a, out);
      }
  }
  void tick_all() {
    for (auto& a : agents_) {
      if (dead_.contains(a->id())) continue;
      Outbox out;
      a->tick(sim_, wall_, out);
      collect(*a, out);
    }
  }
  void collect(AgentCore& from, Outbox& out) {
    if (muted.contains(from.id())) return;
    for (auto& m : out.calls) {
      calls.push_back(m);
      queue_.push_back({from.id(), m});
    }
    for (auto& m : out.bids) {
      bids.push_back(m);
      queue_.push_back({from.id(), m});
    }
    for (auto& m : out.offers) {
      offers.push_back(m);
      queue_.push_back({from.id(), m});
    }
    for (auto& m : out.awards) {
      awards.push_back(m);
      queue_.push_back({from.id(), m});
    }
    for (auto& m : out.replies) queue_.push_back({from.id(), m});
    events.insert(events.end(), out.events.begin(), out.events.end());
    if (out.motion) motions[from.id()] = *out.motion;
  }

  const Fleet& fleet_;
  const Map& map_;
  std::mt19937_64 rng_;
  std::vector<std::unique_ptr<AgentCore>> agents_;
  std::deque<std::pair<RobotId, Message>> queue_;
  std::set<RobotId> dead_;
  std::set<RobotId> side_;  // while partitioned_: one side (the other is everyone else)
  bool partitioned_ = false;
  std::vector<std::pair<RobotId, msg::Award>> held_back_;
  Millis sim_ = 0;
  WallTime wall_;
};

class AgentCoreTest : public ::testing::Test {
 protected:
  Fleet fleet = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  Map map = Map::load(std::string(HMR_DATA_DIR) + "/maps/hospital.map");

  // A fleet of 2 robots per class: ids R<c>_0 and R<c>_1 (the fleet file lists 20 per class; the
  // others are simply never alive, as if switched off).
  std::vector<RobotId> eight() {
    std::vector<RobotId> ids;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 2; ++r) ids.push_back({c, r});
    return ids;
  }
  msg::ServiceRequest wire(const ServiceRequest& r) { return to_message(r, fleet, map.distances()); }
  struct Monitored monitored(TimeConstraint constraint, double deadline_s, TravelModel travel = {});
  std::vector<ServiceRequest> stream(std::size_t n, std::uint64_t seed, DeadlineConfig dd = DeadlineConfig::mixed) {
    ScenarioParams p;
    p.requests = n;
    p.seed = seed;
    p.deadlines = dd;
    auto requests = generate_scenario(p, fleet, map.distances()).requests;
    for (auto& r : requests) {  // all arrive at once: every auction overlaps every other
      r.deadline += 1000000 - r.arrival;
      r.earliest = 0;
      r.arrival = 0;
    }
    return requests;
  }
};

// Every request ends assigned to exactly one robot, which holds it, or rejected; never both,
// never two robots (eq. 8). Its outcome is that of its latest round (awards are applied in
// round order: a winner that accepted late writes an older round's award).
void expect_settled(Fleetlet& f, const std::vector<ServiceRequest>& requests) {
  std::map<RequestId, std::set<std::string>> assigned, holders;
  std::set<RequestId> rejected;
  std::map<RequestId, std::uint32_t> last_round;
  for (const auto& a : f.awards) last_round[a.request_id] = std::max(last_round[a.request_id], a.round);
  for (const auto& a : f.awards) {
    if (a.round != last_round[a.request_id]) continue;
    if (a.state == msg::AwardState::ASSIGNED) assigned[a.request_id].insert(a.robot);
    if (a.state == msg::AwardState::REJECTED) rejected.insert(a.request_id);
  }
  for (auto& a : f.agents())
    for (const auto& e : a->execution().srl()) holders[e.request.id].insert(a->id().str());
  for (const auto& r : requests) {
    const bool is_assigned = assigned.contains(r.id);
    EXPECT_NE(is_assigned, rejected.contains(r.id)) << "request " << r.id << " assigned and rejected, or neither";
    if (!is_assigned) continue;
    EXPECT_EQ(assigned[r.id].size(), 1u) << "request " << r.id << " assigned to several robots";
    EXPECT_EQ(holders[r.id], assigned[r.id]) << "request " << r.id << " held by other robots than assigned";
  }
}

TEST_F(AgentCoreTest, TheDesignatedAuctioneerAwardsTheBestBid) {
  Fleetlet f(fleet, map, eight(), 1);
  const auto requests = stream(1, 4, DeadlineConfig::five_to_ten_e);
  f.post(wire(requests[0]));
  f.settle();
  // j = 1: class 1 mod 4 = 1, robot ⌊1/4⌋ mod 20 = 0 → R1_0 runs the auction; round 0's first
  // stage bids on the request itself, without a call.
  for (const auto& c : f.calls) EXPECT_EQ(c.stage, 1u) << "round 0, stage 0 needs no call";
  for (const auto& b : f.bids) EXPECT_EQ(b.auctioneer, "R1_0");
  ASSERT_FALSE(f.awards.empty());
  const msg::Award& last = f.awards.back();
  EXPECT_EQ(last.state, msg::AwardState::ASSIGNED);
  EXPECT_EQ(last.auctioneer, "R1_0");
  expect_settled(f, requests);
}

// The priority crosses to the agents and weighs in their bids: a request nobody can deliver on
// time costs each bidder ten times its lateness when stat (docs/model.md, "Priorities").
TEST_F(AgentCoreTest, AgentsBidWithTheRequestsPriority) {
  auto bids_for = [&](Priority priority) {
    Fleetlet f(fleet, map, eight(), 1);
    ServiceRequest r = stream(1, 4, DeadlineConfig::e)[0];
    r.constraint = TimeConstraint::soft;
    r.deadline = 1000;  // 1 s: late wherever it goes
    r.priority = priority;
    f.post(wire(r));
    f.settle();
    std::map<std::string, std::int64_t> penalty;
    for (const auto& b : f.bids)
      if (b.status == Infeasibility::none) penalty[b.robot] = b.penalty_ms;
    return penalty;
  };
  const auto routine = bids_for(Priority::routine), stat = bids_for(Priority::stat);
  ASSERT_FALSE(routine.empty());
  ASSERT_EQ(routine.size(), stat.size());
  for (const auto& [robot, penalty] : routine) {
    EXPECT_GT(penalty, 0) << robot;
    EXPECT_EQ(stat.at(robot), 10 * penalty) << robot;
  }
}

// Bidding stages change who is asked, never who wins: the winner is algorithm 4's pick from
// the bids of every robot whose class serves the type, on fleets already busy with other work.
TEST_F(AgentCoreTest, BiddingStagesPickAlgorithm4sWinnerFromEveryServingRobot) {
  int settled_in_first_stage = 0, widened = 0;
  for (std::uint64_t seed = 1; seed <= 24; ++seed) {
    Fleetlet f(fleet, map, eight(), seed);
    const auto requests = stream(9, 100 + seed, seed % 2 ? DeadlineConfig::e : DeadlineConfig::mixed);
    for (std::size_t i = 0; i + 1 < requests.size(); ++i) f.post(wire(requests[i]));
    f.settle();
    f.run_timers(600ms, 30);
    const ServiceRequest& probe = requests.back();
    std::vector<Bid> every;
    for (auto& a : f.agents())
      if (fleet.robot_class(a->id().cls).serves(probe.type)) every.push_back(a->execution().bid(0, probe));
    const auto best = select_winner(every);
    const std::size_t bids_before = f.bids.size(), calls_before = f.calls.size();
    f.post(wire(probe));
    f.settle();
    f.run_timers(600ms, 3);
    std::optional<msg::Award> outcome;
    for (const auto& a : f.awards)
      if (a.request_id == probe.id) outcome = a;
    ASSERT_TRUE(outcome) << "seed " << seed;
    if (!best) {
      EXPECT_EQ(outcome->state, msg::AwardState::REJECTED) << "seed " << seed;
      continue;
    }
    ASSERT_EQ(outcome->state, msg::AwardState::ASSIGNED) << "seed " << seed;
    EXPECT_EQ(outcome->round, 0u) << "seed " << seed;
    EXPECT_EQ(outcome->robot, every[*best].robot.str()) << "seed " << seed;
    const bool second_stage = std::any_of(f.calls.begin() + static_cast<std::ptrdiff_t>(calls_before), f.calls.end(),
                                          [&](const auto& c) { return c.request_id == probe.id && c.stage == 1; });
    (second_stage ? widened : settled_in_first_stage) += 1;
    if (!second_stage) {  // only the first stage's robots bid (the auctioneer's own bid needs no message)
      for (std::size_t i = bids_before; i < f.bids.size(); ++i) {
        if (f.bids[i].request_id != probe.id) continue;
        EXPECT_EQ(bidding_classes(fleet, probe.type, 0).front(), RobotId::parse(f.bids[i].robot)->cls);
      }
    }
  }
  EXPECT_GT(settled_in_first_stage, 0);  // both paths were taken
  EXPECT_GT(widened, 0);
}

TEST_F(AgentCoreTest, ConcurrentAuctionsNeverOverCommitNorDoubleAssign) {
  int rebid_rounds = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    Fleetlet f(fleet, map, eight(), seed);
    const auto requests = stream(40, seed);
    for (const auto& r : requests) f.post(wire(r));  // before any message is delivered
    f.settle();
    f.run_timers(600ms, 30);
    expect_settled(f, requests);
    for (auto& a : f.agents()) {
      const auto view = a->execution().planning_view(0);
      const Timeline t = a->execution().planner().evaluate(view.state, view.srl, view.sequence);
      EXPECT_TRUE(t.feasible()) << a->id().str() << " over-committed: " << to_string(t.status) << " seed " << seed;
    }
    std::set<std::string> auctioneers;
    for (const auto& o : f.offers) auctioneers.insert(o.auctioneer);
    EXPECT_GT(auctioneers.size(), 4u);  // really concurrent: many robots auctioning at once
    for (const auto& c : f.calls) rebid_rounds += c.round > 0;
  }
  // Winners whose plan changed between bid and offer declined, and the request went round again.
  EXPECT_GT(rebid_rounds, 10);
}

TEST_F(AgentCoreTest, SuccessorTakesOverWhenTheDesignatedAuctioneerIsGone) {
  Fleetlet f(fleet, map, eight(), 2);
  f.kill({1, 0});  // the designated auctioneer of j = 1
  const auto requests = stream(1, 4, DeadlineConfig::five_to_ten_e);
  f.post(wire(requests[0]));
  f.settle();
  EXPECT_EQ(f.awards.back().auctioneer, "R1_1");  // next in algorithm 2's order
  for (const auto& b : f.bids) EXPECT_EQ(b.auctioneer, "R1_1");
  EXPECT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  EXPECT_NE(f.awards.back().robot, "R1_0");
}

// Algorithm 2 is decided on each robot's view of who is alive: while robots are still being
// found (80 agents on two cores find each other over a minute), a robot that took over "after
// 3 s" ran auctions of robots it had not yet seen, with part of the bids.
TEST_F(AgentCoreTest, ARobotTakesOverNoAuctionWhileItIsStillFindingRobots) {
  AgentConfig config;
  config.self = {1, 1};  // next after R1_0, the designated auctioneer of j = 1
  AgentCore core(config, fleet, map, 0);
  const WallTime t0{};
  const auto requests = stream(1, 4, DeadlineConfig::five_to_ten_e);
  ASSERT_EQ(requests[0].id, 1);
  Outbox out;
  core.tick(0, t0, out);
  core.on_request(wire(requests[0]), 0, t0, out);
  core.on_peer({2, 0}, true, 0, t0 + 2s, out);  // still finding robots
  core.tick(0, t0 + 4s, out);                   // 4 s since its start, 2 s since the last robot found
  EXPECT_TRUE(out.calls.empty()) << "took over request 1 while still finding robots";
  core.on_peer({1, 0}, true, 0, t0 + 4500ms, out);  // the designated auctioneer, found late
  core.tick(0, t0 + 10s, out);
  EXPECT_TRUE(out.calls.empty()) << "ran R1_0's auction";
  // Its view settled; once R1_0 goes, R1_1 takes request 1 over.
  core.on_peer({1, 0}, false, 0, t0 + 11s, out);
  ASSERT_EQ(out.calls.size(), 1u);
  EXPECT_EQ(out.calls[0].request_id, 1);
  EXPECT_EQ(out.calls[0].auctioneer, "R1_1");
}

TEST_F(AgentCoreTest, ACallThatOvertakesItsRequestIsAnsweredAtOnceFromTheRequestItCarries) {
  const auto requests = stream(1, 12, DeadlineConfig::five_to_ten_e);
  AgentConfig config;
  config.self = {3, 0};
  while (!fleet.robot_class(config.self.cls).serves(requests[0].type)) --config.self.cls;  // CL0 serves all
  AgentCore robot(config, fleet, map, 0);
  const auto first = bidding_classes(fleet, requests[0].type, 0);
  const unsigned stage = std::find(first.begin(), first.end(), config.self.cls) != first.end() ? 0 : 1;
  Outbox out;
  robot.on_call({requests[0].id, 0, stage, "R1_0", 500, wire(requests[0])}, 0, WallTime{}, out);
  ASSERT_EQ(out.bids.size(), 1u);  // hmr/requests not read yet: the call is enough
  EXPECT_EQ(out.bids[0].request_id, requests[0].id);
  EXPECT_EQ(out.bids[0].robot, config.self.str());
  robot.on_request(wire(requests[0]), 0, WallTime{} + 3ms, out);  // arriving later, it is known already
  EXPECT_EQ(out.bids.size(), 1u);
  EXPECT_TRUE(out.calls.empty());
  Outbox none;
  robot.on_call({requests[0].id + 1, 0, stage, "R1_0", 500}, 0, WallTime{}, none);  // no request in it, none known
  EXPECT_TRUE(none.bids.empty());
}

// An offer that comes after its auctioneer moved on: declined once a later round is known, and
// let go when a later round ends without a robot (the fleet rejected it).
TEST_F(AgentCoreTest, ALateOfferIsDeclinedOrLetGoOnceALaterRoundSettledIt) {
  const auto requests = stream(2, 15, DeadlineConfig::five_to_ten_e);
  AgentConfig config;
  config.self = {0, 1};  // CL0 serves every type
  AgentCore robot(config, fleet, map, 0);
  Outbox out;
  for (const auto& r : requests) robot.on_request(wire(r), 0, WallTime{}, out);
  const RequestId late = requests[0].id, rejected = requests[1].id;
  // A call of round 1 is known: round 0's offer is stale.
  robot.on_call({late, 1, 1, "R1_0", 500, wire(requests[0])}, 0, WallTime{}, out);
  Outbox first;
  robot.on_offer({late, 0, "R1_0", "R0_1", 0}, 0, WallTime{}, first);
  ASSERT_EQ(first.replies.size(), 1u);
  EXPECT_FALSE(first.replies[0].accepted);
  EXPECT_TRUE(robot.execution().srl().empty());
  // Round 0's offer taken; round 1 then rejected by the fleet: the robot lets it go.
  Outbox second;
  robot.on_offer({rejected, 0, "R2_0", "R0_1", 0}, 0, WallTime{}, second);
  ASSERT_EQ(second.replies.size(), 1u);
  ASSERT_TRUE(second.replies[0].accepted);
  ASSERT_EQ(robot.execution().srl().size(), 1u);
  // The winner writes the award of the round it accepted itself, naming the auction's auctioneer.
  ASSERT_EQ(second.awards.size(), 1u);
  EXPECT_EQ(second.awards[0].state, msg::AwardState::ASSIGNED);
  EXPECT_EQ(second.awards[0].round, 0u);
  EXPECT_EQ(second.awards[0].robot, "R0_1");
  EXPECT_EQ(second.awards[0].auctioneer, "R2_0");
  Outbox third;
  robot.on_award({rejected, 1, "R2_0", "", msg::AwardState::REJECTED, Infeasibility::capacity, 0}, 0, WallTime{}, third);
  EXPECT_TRUE(robot.execution().srl().empty());
}

// The winner's own award of a round its auctioneer had given up on: the later round, given to
// another robot, supersedes it, whichever of the two awards comes first.
TEST_F(AgentCoreTest, ALateWinnersAwardGivesWayToTheLaterRoundsWhicheverComesFirst) {
  const auto requests = stream(2, 16, DeadlineConfig::five_to_ten_e);
  for (const bool later_first : {false, true}) {
    AgentConfig config;
    config.self = {0, 1};
    AgentCore robot(config, fleet, map, 0);
    Outbox out;
    const RequestId id = requests[0].id;
    robot.on_request(wire(requests[0]), 0, WallTime{}, out);
    const msg::Award later{id, 1, "R1_0", "R0_2", msg::AwardState::ASSIGNED, Infeasibility::none, 0};
    Outbox accepted;
    if (later_first) {
      robot.on_award(later, 0, WallTime{}, out);
      robot.on_offer({id, 0, "R1_0", "R0_1", 0}, 0, WallTime{}, accepted);  // resolved: ignored
      EXPECT_TRUE(accepted.awards.empty());
    } else {
      robot.on_offer({id, 0, "R1_0", "R0_1", 0}, 0, WallTime{}, accepted);
      ASSERT_EQ(accepted.awards.size(), 1u);
      ASSERT_EQ(robot.execution().srl().size(), 1u);
      robot.on_award(accepted.awards[0], 0, WallTime{}, out);  // its own award, heard back
      EXPECT_EQ(robot.execution().srl().size(), 1u);
      robot.on_award(later, 0, WallTime{}, out);
    }
    robot.on_award({id, 0, "R1_0", "R0_1", msg::AwardState::ASSIGNED, Infeasibility::none, 0}, 0, WallTime{}, out);
    EXPECT_TRUE(robot.execution().srl().empty()) << (later_first ? "later round first" : "late acceptance first");
  }
}

TEST_F(AgentCoreTest, OnlyRobotsOfClassesServingTheTypeBidAndAreWaitedFor) {
  Fleetlet f(fleet, map, eight(), 13);
  auto requests = stream(1, 14, DeadlineConfig::five_to_ten_e);
  requests[0].type = 1;  // T2, telemedicine: CL0 only (Table 3)
  ASSERT_FALSE(fleet.robot_class(3).serves(1));
  Outbox out;
  AgentCore& cl3 = f.agent({3, 0});
  cl3.on_request(wire(requests[0]), 0, WallTime{}, out);
  for (unsigned stage = 0; stage < kBiddingStages; ++stage) cl3.on_call({requests[0].id, 0, stage, "R1_0", 500}, 0, WallTime{}, out);
  EXPECT_TRUE(out.bids.empty());
  f.post(wire(requests[0]));
  f.settle();  // closes on the CL0 bids alone, without waiting out the window
  ASSERT_FALSE(f.awards.empty());
  EXPECT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  EXPECT_EQ(RobotId::parse(f.awards.back().robot)->cls, 0);
}

TEST_F(AgentCoreTest, AnAuctionDoesNotWaitForeverForASilentRobot) {
  Fleetlet f(fleet, map, eight(), 3);
  const auto requests = stream(1, 5, DeadlineConfig::five_to_ten_e);
  const RobotId silent{bidding_classes(fleet, requests[0].type, 0).front(), 1};  // asked first: waited for
  ASSERT_NE(auctioneer_succession(requests[0].id, fleet).front(), silent);
  f.muted.insert(silent);  // alive as far as anyone knows, but its bids are lost
  f.post(wire(requests[0]));
  f.settle();
  EXPECT_TRUE(f.awards.empty());  // still waiting for it
  f.run_timers(600ms, 3);           // the bid window closes
  ASSERT_FALSE(f.awards.empty());
  expect_settled(f, requests);
}

// Every robot asked is silent (an overloaded fleet, not one dead robot): the auctioneer waits
// more windows before it decides without them, rather than at once rejecting for want of bids.
TEST_F(AgentCoreTest, WhenNoRobotAskedHasAnsweredTheAuctionWaitsMoreWindows) {
  Fleetlet f(fleet, map, eight(), 3);
  const auto requests = stream(1, 5, DeadlineConfig::five_to_ten_e);
  const RobotId chosen = auctioneer_succession(requests[0].id, fleet).front();
  for (int cls : bidding_classes(fleet, requests[0].type, 0))
    for (int i = 0; i < 2; ++i)
      if (RobotId{cls, i} != chosen) f.muted.insert({cls, i});
  f.post(wire(requests[0]));
  f.settle();
  f.run_timers(600ms, 3);  // past one window: waiting on
  EXPECT_TRUE(f.awards.empty());
  f.run_timers(600ms, 3 * 4);  // the extensions (3 windows more) run out: decided without them
  ASSERT_FALSE(f.awards.empty());
  expect_settled(f, requests);
}

TEST_F(AgentCoreTest, ImpossibleRequestsAreRejectedWithAReason) {
  Fleetlet f(fleet, map, eight(), 4);
  auto requests = stream(1, 6);
  requests[0].constraint = TimeConstraint::hard;
  requests[0].deadline = 1;  // due before anyone can get there
  f.post(wire(requests[0]));
  f.settle();
  ASSERT_EQ(f.awards.size(), 1u);
  EXPECT_EQ(f.awards[0].state, msg::AwardState::REJECTED);
  EXPECT_EQ(f.awards[0].reason, Infeasibility::deadline);
}

TEST_F(AgentCoreTest, ADroppedRequestIsAuctionedAgain) {
  Fleetlet f(fleet, map, eight(), 6);
  const auto requests = stream(1, 4, DeadlineConfig::five_to_ten_e);
  f.post(wire(requests[0]));
  f.settle();
  ASSERT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  const std::string first = f.awards.back().robot;
  // Its robot lets it go (and says so); the auctioneer offers it again, in a new round.
  AgentCore& holder = f.agent(*RobotId::parse(first));
  Outbox out;
  ASSERT_TRUE(holder.drop(requests[0].id, 0, out));
  ASSERT_TRUE(holder.execution().srl().empty());
  ASSERT_EQ(out.events.size(), 1u);
  EXPECT_EQ(out.events[0].kind, TaskEventKind::dropped);
  const std::size_t awards_before = f.awards.size();
  f.broadcast(out.events[0]);
  f.settle();
  ASSERT_GT(f.awards.size(), awards_before);
  EXPECT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  EXPECT_GE(f.awards.back().round, 1u);
  std::size_t holders = 0;
  for (auto& a : f.agents()) holders += a->execution().srl().size();
  EXPECT_EQ(holders, 1u);
}

TEST_F(AgentCoreTest, ABlockedRobotHandsBackWhatItHasNotPickedUpAndBidsOnNothingUntilItMoves) {
  AgentConfig base;
  base.driven_by_body = true;
  Fleetlet f(fleet, map, eight(), 6, base);
  const auto requests = stream(2, 4, DeadlineConfig::five_to_ten_e);
  f.post(wire(requests[0]));
  f.settle();
  ASSERT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  const RobotId stuck = *RobotId::parse(f.awards.back().robot);
  AgentCore& holder = f.agent(stuck);
  ASSERT_TRUE(f.motions.contains(stuck));
  const msg::MotionCommand command = f.motions.at(stuck);
  ASSERT_EQ(command.goal, msg::MotionGoal::FOLLOW);
  const auto body = [&](Millis t, double x) {
    return msg::WorldRobot{stuck.str(), t, x, 5.0, 0.0, 0.0, 1000.0, false, static_cast<std::uint32_t>(command.command_id), false};
  };
  Outbox out;
  holder.on_body(body(0, 10.0), 0, out);
  holder.on_body(body(60000, 10.5), 60000, out);  // slow, but not yet blocked
  holder.on_body(body(119000, 10.6), 119000, out);
  EXPECT_FALSE(holder.blocked());
  EXPECT_TRUE(out.events.empty());
  holder.on_body(body(121000, 10.6), 121000, out);  // under 1 m in over 120 s
  EXPECT_TRUE(holder.blocked());
  ASSERT_EQ(out.events.size(), 1u);
  EXPECT_EQ(out.events[0].kind, TaskEventKind::dropped);
  EXPECT_EQ(out.events[0].request_id, requests[0].id);
  EXPECT_TRUE(holder.execution().srl().empty());
  // The fleet gives it to another robot; a new request does not go to the blocked one either.
  f.broadcast(out.events[0]);
  f.settle();
  EXPECT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  EXPECT_NE(f.awards.back().robot, stuck.str());
  f.post(wire(requests[1]));
  f.settle();
  EXPECT_NE(f.awards.back().robot, stuck.str());
  // Moving again, it bids again.
  Outbox later;
  holder.on_body(body(125000, 12.0), 125000, later);
  EXPECT_FALSE(holder.blocked());
}

TEST_F(AgentCoreTest, ARobotBlockedForLongWhileDrivingReportsItselfFailed) {
  AgentConfig base;
  base.driven_by_body = true;
  base.stuck_failed_after_ms = 600000;
  Fleetlet f(fleet, map, eight(), 6, base);
  const auto requests = stream(2, 4, DeadlineConfig::five_to_ten_e);
  f.post(wire(requests[0]));
  f.settle();
  const RobotId stuck = *RobotId::parse(f.awards.back().robot);
  AgentCore& holder = f.agent(stuck);
  const msg::MotionCommand command = f.motions.at(stuck);
  const auto body = [&](Millis t, double x) {
    return msg::WorldRobot{stuck.str(), t, x, 5.0, 0.0, 0.0, 1000.0, false, static_cast<std::uint32_t>(command.command_id), false};
  };
  Outbox out;
  holder.on_body(body(0, 10.0), 0, out);
  holder.on_body(body(121000, 10.0), 121000, out);  // blocked: hands back its request
  ASSERT_TRUE(holder.blocked());
  holder.on_body(body(720000, 10.2), 720000, out);  // blocked for 599 s
  EXPECT_FALSE(holder.stuck());
  EXPECT_EQ(std::count_if(out.events.begin(), out.events.end(), [](const msg::TaskEvent& e) { return e.kind == TaskEventKind::robot_failed; }), 0);
  holder.on_body(body(722000, 10.2), 722000, out);  // for over 600 s
  EXPECT_TRUE(holder.stuck());
  ASSERT_FALSE(out.events.empty());
  EXPECT_EQ(out.events.back().kind, TaskEventKind::robot_failed);
  holder.on_body(body(730000, 10.2), 730000, out);  // reported once
  EXPECT_EQ(std::count_if(out.events.begin(), out.events.end(), [](const msg::TaskEvent& e) { return e.kind == TaskEventKind::robot_failed; }), 1);
  Outbox later;
  holder.on_body(body(740000, 12.0), 740000, later);  // it moves on
  EXPECT_FALSE(holder.stuck());
  EXPECT_FALSE(holder.blocked());
}

TEST_F(AgentCoreTest, ARobotWhoseBatteryRunsFlatReportsItselfFailedAndHandsBackWhatItHasNotPickedUp) {
  AgentConfig base;
  base.driven_by_body = true;
  Fleetlet f(fleet, map, eight(), 6, base);
  const auto requests = stream(2, 4, DeadlineConfig::five_to_ten_e);
  f.post(wire(requests[0]));
  f.settle();
  ASSERT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  const RobotId flat = *RobotId::parse(f.awards.back().robot);
  AgentCore& holder = f.agent(flat);
  const msg::MotionCommand command = f.motions.at(flat);
  const auto body = [&](Millis t, double energy_j, bool charging = false) {
    return msg::WorldRobot{flat.str(), t, 10.0, 5.0, 0.0, 0.0, energy_j, charging, static_cast<std::uint32_t>(command.command_id), false};
  };
  Outbox out;
  holder.on_body(body(0, 0.0, true), 0, out);       // on a slot at 0 J, charging: not flat
  holder.on_body(body(1000, 0.0), 1000, out);       // empty, for under 30 s
  holder.on_body(body(30000, 0.5), 30000, out);
  EXPECT_FALSE(holder.flat());
  EXPECT_TRUE(out.events.empty());
  holder.on_body(body(31000, 0.5), 31000, out);     // empty for 30 s, away from a charge
  EXPECT_TRUE(holder.flat());
  ASSERT_EQ(out.events.size(), 2u);
  EXPECT_EQ(out.events[0].kind, TaskEventKind::dropped);
  EXPECT_EQ(out.events[0].request_id, requests[0].id);
  EXPECT_EQ(out.events[1].kind, TaskEventKind::robot_failed);
  EXPECT_EQ(out.events[1].robot, flat.str());
  EXPECT_TRUE(holder.execution().srl().empty());
  Outbox state;
  holder.tick(31000, WallTime{} + std::chrono::hours(1), state);
  ASSERT_TRUE(state.state.has_value());
  EXPECT_EQ(state.state->status, RobotStatus::failed);
  // The fleet gives its request to another robot, and a new one does not go to the flat robot.
  f.broadcast(out.events[0]);
  f.settle();
  EXPECT_NE(f.awards.back().robot, flat.str());
  f.post(wire(requests[1]));
  f.settle();
  EXPECT_NE(f.awards.back().robot, flat.str());
  // Charged again (brought to a dock by hand), it takes work again.
  Outbox later;
  holder.on_body(body(900000, 4000.0), 900000, later);
  EXPECT_FALSE(holder.flat());
}

// Monitoring tests: a fleetlet whose bodies drive (no blocked hand-back in the way), one request
// of `constraint` due at `deadline_s` awarded, and the robot holding it.
struct Monitored {
  Fleetlet fleetlet;
  ServiceRequest request;
  RobotId holder;
  msg::MotionCommand command;  // what the holder told its body
  // Its body stays where it set off (a jam), reporting at `t`.
  msg::WorldRobot stalled(Millis t) const {
    return {holder.str(), t, command.path.front().x, command.path.front().y, 0.0, 0.0, 1000.0, false,
            command.command_id, false};
  }
  // Its body 5 cm short of the leg's end, reporting at `t`.
  msg::WorldRobot nearly_there(Millis t) const {
    return {holder.str(), t, command.path.back().x - 0.05, command.path.back().y, 0.0, 0.0, 1000.0, false,
            command.command_id, false};
  }
};

Monitored AgentCoreTest::monitored(TimeConstraint constraint, double deadline_s, TravelModel travel) {
  AgentConfig base;
  base.driven_by_body = true;
  base.blocked_after_ms = 3600000;
  base.planning.travel = travel;
  Monitored m{Fleetlet(fleet, map, eight(), 6, base), stream(1, 4, DeadlineConfig::five_to_ten_e)[0], {}, {}};
  m.request.constraint = constraint;
  m.request.deadline = seconds_to_millis(deadline_s);
  m.fleetlet.post(wire(m.request));
  m.fleetlet.settle();
  EXPECT_EQ(m.fleetlet.awards.back().state, msg::AwardState::ASSIGNED);
  m.holder = *RobotId::parse(m.fleetlet.awards.back().robot);
  m.command = m.fleetlet.motions.at(m.holder);
  return m;
}

// Execution monitoring: a body that falls behind its leg re-times its robot's plan, and a hard
// request it would now deliver late is released while another robot can still make it: handed
// to exactly one other robot, never lost.
TEST_F(AgentCoreTest, ARobotFallingBehindReleasesAHardRequestItWouldDeliverLate) {
  Monitored m = monitored(TimeConstraint::hard, 200.0);
  Fleetlet& f = m.fleetlet;
  const ServiceRequest& request = m.request;
  const RobotId slow = m.holder;
  AgentCore& holder = f.agent(slow);
  ASSERT_EQ(m.command.goal, msg::MotionGoal::FOLLOW);
  const Millis planned_end = holder.execution().plan().front().end;
  Millis planned_delivery = 0;
  for (const Segment& seg : holder.execution().plan())
    if (seg.serves == StopKind::dropoff && seg.serves_request == request.id) planned_delivery = seg.end;
  ASSERT_GT(planned_delivery, 0);
  // The body stays where it set off, reporting every 5 s.
  Outbox out;
  Millis released_at = -1;
  for (Millis t = 0; t <= seconds_to_millis(300.0) && released_at < 0; t += 5000) {
    holder.on_body(m.stalled(t), t, out);
    if (t > planned_end + 1000) {
      ASSERT_GT(holder.execution().plan().front().end, t) << "the leg under way is re-timed, not overdue";
    }
    for (const auto& e : out.events)
      if (e.kind == TaskEventKind::dropped && e.request_id == request.id) released_at = t;
  }
  ASSERT_GE(released_at, 0) << "never released";
  // Released once late at the expected pace, not before: the delay predicted then (the time
  // since setting off, the leg again from where it set off, a second to arrive, less the leg's
  // planned time) has used up the slack of the delivery, to within a report; and while a robot
  // at the pickup could still deliver it.
  EXPECT_GE(released_at + 1000 + 5000, request.deadline - planned_delivery);
  EXPECT_LT(released_at - planned_end, request.deadline - planned_delivery);
  const double quickest_s = map.distances().meters(request.pickup, request.dropoff) / 1.5;
  EXPECT_LT(released_at + seconds_to_millis(quickest_s), request.deadline);
  EXPECT_TRUE(holder.execution().srl().empty());
  f.broadcast(out.events.back());
  f.settle();
  EXPECT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  EXPECT_NE(f.awards.back().robot, slow.str());
  std::size_t holders = 0;
  for (auto& a : f.agents()) holders += a->execution().srl().size();
  EXPECT_EQ(holders, 1u);
}

// Reports far apart (a minute of simulated time): the report at which a hard request is still on
// time at the expected times but late at the bound is its last chance to be released, and it is.
TEST_F(AgentCoreTest, AHardRequestLateAtTheBoundIsReleasedAtTheLastReportThatCan) {
  // Legs at the bound take twice their expected time.
  Monitored m = monitored(TimeConstraint::hard, 1000.0, {{0.0, 1.0}, {0.0, 0.5}});
  const ServiceRequest& request = m.request;
  AgentCore& holder = m.fleetlet.agent(m.holder);
  ASSERT_EQ(m.command.goal, msg::MotionGoal::FOLLOW);
  Millis pickup_end = 0, delivery_end = 0;
  for (const Segment& seg : holder.execution().plan())
    if (seg.serves_request == request.id) (seg.serves == StopKind::pickup ? pickup_end : delivery_end) = seg.end;
  ASSERT_GT(delivery_end, pickup_end);
  const Millis on_board = delivery_end - pickup_end;  // the leg from the pickup, expected
  // Nearly at the pickup at t: there at t + 1 s (a second to arrive), delivered at the expected
  // times half a second before the deadline, at the bound well after it.
  const Millis t = request.deadline - 1000 - on_board - 500;
  const double quickest_s = map.distances().meters(request.pickup, request.dropoff) / 1.5;
  ASSERT_LE(t + seconds_to_millis(quickest_s), request.deadline) << "a robot at the pickup could still make it";
  ASSERT_GT(t + 60000 + seconds_to_millis(quickest_s), request.deadline) << "the next report is too late";
  Outbox out;
  holder.on_body(m.nearly_there(t - 60000), t - 60000, out);
  EXPECT_TRUE(out.events.empty()) << "on time at the bound a minute before";
  holder.on_body(m.nearly_there(t), t, out);
  ASSERT_EQ(out.events.size(), 1u);
  EXPECT_EQ(out.events[0].kind, TaskEventKind::dropped);
  EXPECT_EQ(out.events[0].request_id, request.id);
  EXPECT_TRUE(holder.execution().srl().empty());
}

// A leg that falls behind until a hard deadline of the plan is late at the bound goes on urgent,
// with the right of way in traffic (MotionCommand.urgent): told again, once, while the robot
// keeps the request (it is not its last chance to release it).
TEST_F(AgentCoreTest, ALegGoesOnUrgentOnceAHardDeadlineIsAtRisk) {
  Monitored m = monitored(TimeConstraint::hard, 1000.0, {{0.0, 1.0}, {0.0, 0.5}});
  AgentCore& holder = m.fleetlet.agent(m.holder);
  ASSERT_EQ(m.command.goal, msg::MotionGoal::FOLLOW);
  EXPECT_FALSE(m.command.urgent) << "on time at the bound when it set off";
  Millis urgent_at = -1;
  msg::MotionCommand urgent;
  for (Millis t = 0; t <= seconds_to_millis(1000.0) && urgent_at < 0; t += 5000) {
    Outbox out;
    holder.on_body(m.stalled(t), t, out);
    if (!out.motion) continue;
    ASSERT_TRUE(out.motion->urgent) << "told again at t=" << t << ", not urgent";
    urgent_at = t;
    urgent = *out.motion;
    EXPECT_TRUE(out.events.empty()) << "kept, not released";
  }
  ASSERT_GE(urgent_at, 0) << "never went urgent";
  EXPECT_TRUE(holder.execution().hard_deadline_at_risk(urgent_at));
  EXPECT_EQ(urgent.goal, msg::MotionGoal::FOLLOW);
  EXPECT_EQ(urgent.path.back(), m.command.path.back()) << "the same leg";
  EXPECT_GT(urgent.command_id, m.command.command_id);
  ASSERT_EQ(holder.execution().srl().size(), 1u);
  Outbox later;
  holder.on_body(m.stalled(urgent_at + 5000), urgent_at + 5000, later);
  EXPECT_FALSE(later.motion) << "told once";

  // With urgent legs off, never.
  AgentConfig off;
  off.driven_by_body = true;
  off.blocked_after_ms = 3600000;
  off.planning.travel = {{0.0, 1.0}, {0.0, 0.5}};
  off.urgent_legs = false;
  Fleetlet f(fleet, map, eight(), 6, off);
  f.post(wire(m.request));
  f.settle();
  const RobotId robot = *RobotId::parse(f.awards.back().robot);
  const msg::MotionCommand first = f.motions.at(robot);
  for (Millis t = 0; t <= urgent_at; t += 5000) {
    Outbox out;
    f.agent(robot).on_body({robot.str(), t, first.path.front().x, first.path.front().y, 0.0, 0.0, 1000.0, false,
                            first.command_id, false},
                           t, out);
    EXPECT_FALSE(out.motion) << "told again at t=" << t;
  }
}

// Receivers distrust what they receive (issue 14, item 5): an award, of any round, to a robot
// whose class does not serve the request, or to one the fleet lacks, is nobody's (no such robot
// bids): the holder keeps its request. A later round's award to a robot that can serve it still
// takes the request from it.
TEST_F(AgentCoreTest, AnAwardNoRobotOfTheFleetWouldWriteIsIgnored) {
  Fleetlet f(fleet, map, eight(), 1);
  ServiceRequest request = stream(1, 4, DeadlineConfig::five_to_ten_e)[0];
  request.type = *fleet.find_type("T2");  // CL0 only
  f.post(wire(request));
  f.settle();
  ASSERT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  const RobotId holder_id = *RobotId::parse(f.awards.back().robot);
  ASSERT_EQ(holder_id.cls, 0);
  AgentCore& holder = f.agent(holder_id);
  ASSERT_EQ(holder.execution().srl().size(), 1u);
  for (const char* robot : {"R3_0", "R0_99", "nobody"}) {
    Outbox out;
    holder.on_award({request.id, 7, "R1_0", robot, msg::AwardState::ASSIGNED, Infeasibility::none, 1000}, 1000,
                    WallTime{}, out);
    EXPECT_EQ(holder.execution().srl().size(), 1u) << "let go on an award to " << robot;
    ASSERT_EQ(out.notes.size(), 1u);
    EXPECT_NE(out.notes[0].find("ignored"), std::string::npos) << out.notes[0];
  }
  const std::string other = holder_id.index == 0 ? "R0_1" : "R0_0";
  Outbox out;
  holder.on_award({request.id, 7, "R1_0", other, msg::AwardState::ASSIGNED, Infeasibility::none, 1000}, 1000,
                  WallTime{}, out);
  EXPECT_TRUE(holder.execution().srl().empty()) << "a later round to a robot that can serve it";
}

// A soft request is kept however late: it is delivered with its penalty.
TEST_F(AgentCoreTest, ARobotFallingBehindKeepsItsSoftRequests) {
  Monitored m = monitored(TimeConstraint::soft, 100.0);
  AgentCore& holder = m.fleetlet.agent(m.holder);
  Outbox out;
  for (Millis t = 0; t <= seconds_to_millis(110.0); t += 5000) holder.on_body(m.stalled(t), t, out);
  EXPECT_TRUE(out.events.empty());
  ASSERT_EQ(holder.execution().srl().size(), 1u);
}

TEST_F(AgentCoreTest, ARobotRecordsTheLegsItsBodyDrivesAndLearnsItsClassTravelTimes) {
  AgentConfig base;
  base.driven_by_body = true;
  base.learning = {.window = 50, .min_legs = 5, .bound_quantile = 0.9};
  Fleetlet f(fleet, map, eight(), 6, base);
  const auto requests = stream(1, 4, DeadlineConfig::five_to_ten_e);
  f.post(wire(requests[0]));
  f.settle();
  ASSERT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  const RobotId driver = *RobotId::parse(f.awards.back().robot);
  AgentCore& core = f.agent(driver);
  const TravelModel cold = base.planning.travel;
  ASSERT_EQ(core.execution().planner().options().travel, cold);
  const Segment leg = core.execution().plan().front();
  ASSERT_EQ(leg.kind, Segment::Kind::travel);

  // The body arrives 7 s later than planned: the leg is recorded for the class.
  const Millis arrived = leg.end + 7000;
  const auto& command = f.motions.at(driver);
  Outbox out;
  core.on_body({driver.str(), arrived, 0.0, 0.0, 0.0, 0.0, 5000.0, false, command.command_id, true}, arrived, out);
  ASSERT_EQ(out.legs.size(), 1u);
  const msg::LegRecord& record = out.legs[0];
  EXPECT_EQ(record.robot, driver.str());
  EXPECT_EQ(record.sequence, 1u);
  EXPECT_EQ(record.from, map.distances().name(leg.from));
  EXPECT_EQ(record.to, map.distances().name(leg.to));
  EXPECT_DOUBLE_EQ(record.meters, map.distances().meters(leg.from, leg.to));
  EXPECT_EQ(record.planned_ms, leg.end - leg.begin);
  EXPECT_EQ(record.actual_ms, leg.end - leg.begin + 7000);
  // And its energy: from the battery the leg began with to what the body reports, beside eq. 3's.
  EXPECT_DOUBLE_EQ(record.used_j, leg.energy_begin_j - 5000.0);
  EXPECT_DOUBLE_EQ(record.model_j,
                   EnergyModel(fleet.energy).travel_energy(fleet.robot_class(driver.cls), record.meters, leg.load_kg));

  // Legs of other classes and its own echo teach it nothing; its class mates' do.
  const RobotId other_class{(driver.cls + 1) % 4, 0}, mate{driver.cls, driver.index == 0 ? 1 : 0};
  const auto leg_of = [&](const RobotId& robot, double meters, double seconds) {
    return msg::LegRecord{robot.str(), 1, "Kitchen", "StaffRoom", meters, 1.0, 0, seconds_to_millis(seconds), arrived};
  };
  Outbox learned;
  msg::LegRecord to_dock = leg_of(mate, 10.0, 200.0);  // a wait for a charging slot is not travel
  to_dock.to = "Dock2";
  core.on_leg(to_dock, arrived, learned);
  for (int i = 1; i <= 8; ++i) core.on_leg(leg_of(other_class, 10.0 * i, 40.0 * i), arrived, learned);
  core.on_leg(record, arrived, learned);
  const std::size_t own = map.distances().is_dock(leg.to) ? 0u : 1u;  // its own, unless to a dock
  EXPECT_EQ(core.travel().legs(), own);
  for (int i = 1; i <= 8; ++i) core.on_leg(leg_of(mate, 2.0 * i, 3.0 + 5.0 * i), arrived, learned);
  EXPECT_EQ(core.travel().legs(), own + 8u);
  const TravelModel now = core.execution().planner().options().travel;
  EXPECT_NE(now, cold);
  EXPECT_EQ(now, core.travel().model());
  EXPECT_LT(now.expected.pace, 0.6);  // 2.5 x d / v, with a fixed part
  EXPECT_GT(now.expected.fixed_s, 0.0);
  EXPECT_FALSE(learned.notes.empty());

  // Told to plan with the fleet file's model alone, it records but does not learn.
  AgentConfig fixed = base;
  fixed.self = mate;
  fixed.learn_travel = false;
  AgentCore still(fixed, fleet, map, 0);
  for (int i = 1; i <= 8; ++i) still.on_leg(leg_of(driver, 2.0 * i, 3.0 + 5.0 * i), arrived, learned);
  EXPECT_EQ(still.execution().planner().options().travel, cold);
}

// An idle robot waits at its waiting place named (the world keeps it there, as to serve); an
// idle robot the world parked off a way plans and bids from the named place nearest its body.
TEST_F(AgentCoreTest, AnIdleRobotWaitsOnItsWaitingPlaceAndParkedOffPlansFromWhereItStands) {
  const LocationId ward2 = map.find("GeneralWard2");
  AgentConfig config;
  config.self = {3, 0};
  config.driven_by_body = true;
  config.execution.waiting_place = ward2;
  AgentCore waiting(config, fleet, map, 0);
  Outbox out;
  waiting.tick(0, WallTime{}, out);
  ASSERT_TRUE(out.motion);
  ASSERT_EQ(out.motion->goal, msg::MotionGoal::FOLLOW);  // to its waiting place
  const Eigen::Vector2d at_ward2 = map.location(ward2).position;
  Outbox there;
  waiting.on_body({"R3_0", 60000, at_ward2.x(), at_ward2.y(), 0.0, 0.0, 9000.0, false, out.motion->command_id, true},
                  60000, there);
  EXPECT_EQ(waiting.execution().location(), ward2);
  ASSERT_TRUE(there.motion);
  EXPECT_EQ(there.motion->goal, msg::MotionGoal::HOLD);
  ASSERT_EQ(there.motion->path.size(), 1u) << "an empty hold: the world may park it anywhere";
  EXPECT_DOUBLE_EQ(there.motion->path[0].x, at_ward2.x());

  config.execution.waiting_place = kNoLocation;
  AgentCore idle(config, fleet, map, 0);
  Outbox start;
  idle.tick(0, WallTime{}, start);
  ASSERT_TRUE(start.motion);
  ASSERT_TRUE(start.motion->path.empty());  // idle on its dock: an empty hold
  const LocationId dock = idle.execution().location();
  Outbox near;  // nudged 1 m: still where it was
  const Eigen::Vector2d at_dock = map.location(dock).position;
  idle.on_body({"R3_0", 1000, at_dock.x() + 1.0, at_dock.y(), 0.0, 0.0, 9000.0, false, start.motion->command_id, true},
               1000, near);
  EXPECT_EQ(idle.execution().location(), dock);
  Outbox parked;  // parked in GeneralWard2, far from its dock
  idle.on_body({"R3_0", 2000, 15.4, 20.6, 0.0, 0.0, 9000.0, false, start.motion->command_id, true}, 2000, parked);
  EXPECT_EQ(idle.execution().location(), ward2);
  EXPECT_GT(idle.execution().off_place(), 0);  // 1.0 m from its point
  EXPECT_FALSE(parked.notes.empty());
  // Parked farther into the ward, 3.2 m from its point, and given a request to pick up there, it
  // first drives onto the place, not serves from where it was parked.
  Outbox deeper;
  idle.on_body({"R3_0", 2000, 12.5, 22.5, 0.0, 0.0, 9000.0, false, start.motion->command_id, true}, 2000, deeper);
  ASSERT_EQ(idle.execution().location(), ward2);
  Outbox alone;
  idle.tick(2000, WallTime{} + config.discovery_grace, alone);  // the only robot it sees: it runs auctions
  const ServiceRequest here{7, ward2, map.find("GeneralWard1"), *fleet.find_type("T6"), 5, 2000, 0, 3600000,
                            TimeConstraint::soft};
  Outbox won;
  idle.on_request(wire(here), 2000, WallTime{} + config.discovery_grace, won);
  ASSERT_EQ(idle.execution().srl().size(), 1u);
  ASSERT_TRUE(won.motion);
  EXPECT_EQ(won.motion->goal, msg::MotionGoal::FOLLOW);
  ASSERT_FALSE(won.motion->path.empty());
  const Eigen::Vector2d onto = map.location(ward2).position;
  EXPECT_DOUBLE_EQ(won.motion->path.back().x, onto.x());
  EXPECT_DOUBLE_EQ(won.motion->path.back().y, onto.y());
}

// The floor's energy factor: class mates' legs that took 1.3 x eq. 3 from their batteries make
// the robot plan its legs at 1.3 x, to docks too (driving there is energy like any other).
TEST_F(AgentCoreTest, ARobotLearnsWhatItsClassLegsTakeFromTheBattery) {
  AgentConfig config;
  config.self = {0, 0};
  config.driven_by_body = true;
  AgentCore core(config, fleet, map, 0);
  ASSERT_DOUBLE_EQ(core.execution().planner().energy().floor_factor(), 1.0);
  const double before = core.execution().planner().leg_energy(map.find("Kitchen"), map.find("StaffRoom"), 0.0);
  Outbox out;
  for (int i = 1; i <= 12; ++i) {
    msg::LegRecord leg{"R0_1", static_cast<std::uint64_t>(i), "Kitchen", i % 2 ? "StaffRoom" : "Dock2", 20.0, 1.5,
                       0, 20000, 1000 * i, 400.0 + i, 1.3 * (400.0 + i)};
    core.on_leg(leg, 1000 * i, out);
  }
  EXPECT_NEAR(core.execution().planner().energy().floor_factor(), 1.3, 1e-9);
  EXPECT_NEAR(core.execution().planner().leg_energy(map.find("Kitchen"), map.find("StaffRoom"), 0.0), 1.3 * before,
              1e-6 * before);
}

std::size_t holders_of(Fleetlet& f, RequestId id, const std::set<RobotId>& except = {}) {
  std::size_t n = 0;
  for (auto& a : f.agents())
    if (!except.contains(a->id()))
      for (const auto& e : a->execution().srl()) n += e.request.id == id;
  return n;
}

TEST_F(AgentCoreTest, WhatAFailedRobotHadNotPickedUpIsAuctionedAgain) {
  Fleetlet f(fleet, map, eight(), 8);
  const auto requests = stream(2, 9, DeadlineConfig::five_to_ten_e);
  for (const auto& r : requests) f.post(wire(r));
  f.settle();
  std::map<RequestId, std::string> first;
  for (const auto& a : f.awards)
    if (a.state == msg::AwardState::ASSIGNED) first[a.request_id] = a.robot;
  ASSERT_EQ(first.size(), 2u);
  // The holder of the first request picks it up; then the holder of the second dies.
  const RequestId on_board = requests[0].id, waiting = requests[1].id;
  if (first[on_board] == first[waiting]) GTEST_SKIP() << "one robot won both: seed gives no contrast";
  f.broadcast({first[on_board], 1, TaskEventKind::picked_up, on_board, 0, "", 0, 0, 0});
  f.broadcast({first[waiting], 1, TaskEventKind::picked_up, on_board, 0, "", 0, 0, 0});  // not its request: ignored
  const RobotId dead = *RobotId::parse(first[waiting]);
  const std::size_t calls_before = f.calls.size();
  f.kill(dead);
  f.settle();
  ASSERT_GT(f.calls.size(), calls_before) << "the waiting request is auctioned again";
  for (std::size_t i = calls_before; i < f.calls.size(); ++i) {
    EXPECT_EQ(f.calls[i].request_id, waiting) << "only the waiting request is auctioned again";
    EXPECT_GE(f.calls[i].round, 1u);
  }
  ASSERT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  EXPECT_EQ(f.awards.back().request_id, waiting);
  EXPECT_NE(f.awards.back().robot, dead.str());
  EXPECT_EQ(holders_of(f, waiting, {dead}), 1u);
  EXPECT_EQ(holders_of(f, on_board), 1u);  // untouched

  // The fleet, not the dead robot, is also what tells a robot that died holding the request
  // on board from one that was picked up: the on-board request is not auctioned again when its
  // holder dies too.
  const std::size_t calls_after = f.calls.size();
  f.kill(*RobotId::parse(first[on_board]));
  f.settle();
  for (std::size_t i = calls_after; i < f.calls.size(); ++i) EXPECT_NE(f.calls[i].request_id, on_board);
}

TEST_F(AgentCoreTest, ARobotTakenForFailedLetsGoWhatTheFleetGaveAnother) {
  Fleetlet f(fleet, map, eight(), 10);
  const auto requests = stream(1, 11, DeadlineConfig::five_to_ten_e);
  f.post(wire(requests[0]));
  f.settle();
  ASSERT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  const RobotId holder = *RobotId::parse(f.awards.back().robot);
  f.presume_dead(holder);  // its presence lapsed under load; it runs on and hears the new round
  // ... but is not heard: had its "I hold it" answer to the new round's call come through, the
  // auctioneer would rightly have given it back (one holder either way).
  f.muted.insert(holder);
  f.settle();
  f.run_timers(600ms, 6);
  ASSERT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  EXPECT_GE(f.awards.back().round, 1u);
  EXPECT_NE(f.awards.back().robot, holder.str());
  EXPECT_EQ(holders_of(f, requests[0].id), 1u) << "the old holder let go of it";
  EXPECT_TRUE(f.agent(holder).execution().srl().empty());
}

// The side of a split network that sees a majority takes over what the other side held and had
// not picked up; the smaller side sets it aside and takes no work; on healing the later round
// stands and the old holder lets go: one holder per request throughout, none held twice.
TEST_F(AgentCoreTest, ASplitFleetsMajorityTakesOverTheMinoritysRequestsAndTheMinorityLetsGoOnHealing) {
  Fleetlet f(fleet, map, eight(), 21);
  const auto requests = stream(3, 22, DeadlineConfig::five_to_ten_e);
  f.post(wire(requests[0]));
  f.settle();
  ASSERT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  const RequestId taken = requests[0].id;
  const RobotId holder = *RobotId::parse(f.awards.back().robot);
  // The holder and two others end up on the smaller side; the request server is on the larger.
  std::set<RobotId> majority, minority{holder};
  for (const RobotId& r : eight())
    if (r != holder) (minority.size() < 3 ? minority : majority).insert(r);
  f.partition(majority);
  for (const RobotId& r : minority) {
    EXPECT_FALSE(f.agent(r).has_quorum()) << r.str();
    EXPECT_TRUE(f.agent(r).execution().srl().empty()) << r.str() << " holds nothing it could pick up";
  }
  EXPECT_EQ(f.agent(holder).set_aside(), 1u);
  for (const RobotId& r : majority) EXPECT_TRUE(f.agent(r).has_quorum()) << r.str();
  f.settle();
  f.run_timers(600ms, 6);
  ASSERT_EQ(f.awards.back().request_id, taken);
  ASSERT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  const RobotId taker = *RobotId::parse(f.awards.back().robot);
  EXPECT_TRUE(majority.contains(taker)) << taker.str();
  EXPECT_GE(f.awards.back().round, 1u);
  // The larger side keeps serving: a request posted meanwhile (it reaches that side alone) is
  // assigned there.
  f.post(wire(requests[1]));
  f.settle();
  f.run_timers(600ms, 6);
  EXPECT_EQ(holders_of(f, requests[1].id, minority), 1u);
  EXPECT_EQ(holders_of(f, taken), 1u);

  f.heal();
  f.settle();
  f.run_timers(1s, 5);  // past discovery_grace: the set-aside request is settled
  EXPECT_TRUE(f.agent(holder).has_quorum());
  EXPECT_EQ(f.agent(holder).set_aside(), 0u);
  EXPECT_EQ(holders_of(f, taken), 1u);
  EXPECT_EQ(holders_of(f, taken, {taker}), 0u) << "the old holder let it go";
  expect_settled(f, {requests[0], requests[1]});
}

// Split in halves, neither side sees a majority: nobody takes over, nobody picks up what it held;
// on healing each holder takes its request back.
TEST_F(AgentCoreTest, AFleetSplitInHalvesTakesNothingOverAndTakesItsRequestsBackOnHealing) {
  Fleetlet f(fleet, map, eight(), 23);
  const auto requests = stream(1, 24, DeadlineConfig::five_to_ten_e);
  f.post(wire(requests[0]));
  f.settle();
  ASSERT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  const RobotId holder = *RobotId::parse(f.awards.back().robot);
  std::set<RobotId> half{holder};
  for (const RobotId& r : eight())
    if (half.size() < 4 && r != holder) half.insert(r);
  const std::size_t awards_before = f.awards.size(), calls_before = f.calls.size();
  f.partition(half);
  f.settle();
  f.run_timers(600ms, 6);
  for (const RobotId& r : eight()) EXPECT_FALSE(f.agent(r).has_quorum()) << r.str();
  EXPECT_EQ(f.awards.size(), awards_before) << "nothing was awarded again";
  EXPECT_EQ(f.calls.size(), calls_before) << "nothing was auctioned again";
  EXPECT_EQ(holders_of(f, requests[0].id), 0u) << "set aside, not picked up";
  f.heal();
  f.settle();
  f.run_timers(1s, 5);
  EXPECT_EQ(holders_of(f, requests[0].id), 1u);
  EXPECT_EQ(holders_of(f, requests[0].id, {holder}), 0u) << "its holder took it back";
}

// A request two robots hold (two auctioneers gave it out in one round, as the two sides of a
// split may): the holder whose auctioneer comes first keeps it, until it hears that the other,
// whom the fleet's latest award names, picked it up; then it lets go. A pickup claimed by a robot
// no award names changes nothing.
TEST_F(AgentCoreTest, ARobotLetsGoARequestTheRobotOfItsLatestAwardPickedUp) {
  Fleetlet f(fleet, map, eight(), 25);
  const auto requests = stream(1, 26, DeadlineConfig::five_to_ten_e);
  const RequestId id = requests[0].id;
  f.post(wire(requests[0]));
  f.settle();
  ASSERT_EQ(f.awards.back().state, msg::AwardState::ASSIGNED);
  const msg::Award first = f.awards.back();
  const RobotId holder = *RobotId::parse(first.robot);
  std::vector<RobotId> others;
  for (const RobotId& r : eight())
    if (r != holder && r.cls < 3 && r.cls != holder.cls) others.push_back(r);
  ASSERT_GE(others.size(), 2u);
  f.broadcast({others[1].str(), 1, TaskEventKind::picked_up, id, 0, "", 0, 0, 0});
  EXPECT_EQ(holders_of(f, id), 1u) << "no award names " << others[1].str();
  // The same round from an auctioneer later in the succession, to another robot.
  msg::Award rival = first;
  rival.auctioneer = auctioneer_succession(id, fleet).back().str();
  rival.robot = others[0].str();
  Outbox out;
  f.agent(holder).on_award(rival, 0, WallTime{}, out);
  EXPECT_EQ(holders_of(f, id), 1u) << holder.str() << " keeps it: its auctioneer comes first";
  f.broadcast({others[0].str(), 2, TaskEventKind::picked_up, id, 0, "", 0, 0, 0});
  EXPECT_EQ(holders_of(f, id), 0u) << holder.str() << " let it go";
}

// hmr-odta+'s move over the protocol. R0_0 (CL0, at Dock2) wins k (T1, Radiology to
// DoctorOffice3, soft) on time; R1_0 (CL1, at Dock3) would be late with it. Then j (T2, which
// only CL0 serves: Emergency to Reception, hard) comes, auctioned by R3_0: R0_0 could take it
// only by making k late. With hmr-odta+, R0_0 gives k up to R1_0 and takes j.
struct HandOverCase {
  ServiceRequest k, j;
  RobotId holder{0, 0}, taker{1, 0}, auctioneer{3, 0};
};

class HandOverTest : public AgentCoreTest {
 protected:
  static AgentConfig plus(bool on) {
    AgentConfig config;
    config.hmr_odta_plus = on;
    return config;
  }
  std::vector<RobotId> robots() const { return {{0, 0}, {1, 0}, {3, 0}}; }
  HandOverCase make_case(Fleetlet& f) {
    HandOverCase c;
    c.k = {1, map.find("Radiology"), map.find("DoctorOffice3"), *fleet.find_type("T1"), 5, 0, 0, 0,
           TimeConstraint::soft};
    c.k.deadline = f.agent(c.holder).execution().bid(0, c.k).completion + 2000;
    c.j = {3, map.find("Emergency"), map.find("Reception"), *fleet.find_type("T2"), 5, 0, 0, 3600000,
           TimeConstraint::hard};  // its deadline: award_k
    return c;
  }
  // Posts k and settles it with R0_0; then sets j's deadline to what R0_0 could make without k.
  void award_k(Fleetlet& f, HandOverCase& c) {
    EXPECT_GT(f.agent(c.taker).execution().bid(0, c.k).penalty, 0) << "R1_0 is to be late with k";
    f.post(wire(c.k));
    f.settle();
    ASSERT_EQ(f.agent(c.holder).execution().srl().size(), 1u);
    const auto without_k = f.agent(c.holder).execution().bid_without(0, c.j, c.k.id);
    ASSERT_TRUE(without_k);
    c.j.deadline = without_k->bid.completion + f.agent(c.holder).execution().planner().options().hard_deadline_margin + 3000;
    const Bid with_k = f.agent(c.holder).execution().bid(0, c.j);
    ASSERT_TRUE(!with_k.feasible() || with_k.marginal_penalty > 0) << "j is to cost R0_0 k's lateness";
  }
  // Posts j and delivers messages until the taker holds k reserved, the swap not yet offered.
  void until_reserved(Fleetlet& f, HandOverCase& c) {
    award_k(f, c);
    f.post(wire(c.j));
    ASSERT_TRUE(f.settle_until([&] { return f.agent(c.taker).reserved(c.k.id); }));
  }
  static std::set<std::string> holders(Fleetlet& f, RequestId id) {
    std::set<std::string> out;
    for (auto& a : f.agents())
      for (const auto& e : a->execution().srl())
        if (e.request.id == id) out.insert(a->id().str());
    return out;
  }
};

TEST_F(HandOverTest, WithoutTheMoveTheHolderTakesTheNewRequestAndTheOldOneIsLate) {
  Fleetlet f(fleet, map, robots(), 3, plus(false));
  HandOverCase c = make_case(f);
  award_k(f, c);
  f.post(wire(c.j));
  f.settle();
  f.run_timers(600ms, 10);
  EXPECT_EQ(holders(f, c.k.id), (std::set<std::string>{"R0_0"}));
  const std::set<std::string> j_holders = holders(f, c.j.id);
  EXPECT_TRUE(j_holders.empty() || j_holders == std::set<std::string>{"R0_0"});
  expect_settled(f, {c.k, c.j});
}

TEST_F(HandOverTest, TheHolderHandsItsRequestToTheTakerAndTakesTheNewOne) {
  for (std::uint64_t seed : {3, 4, 5, 6}) {  // message orders
    SCOPED_TRACE("seed " + std::to_string(seed));
    Fleetlet f(fleet, map, robots(), seed, plus(true));
    HandOverCase c = make_case(f);
    award_k(f, c);
    f.post(wire(c.j));
    f.settle();
    f.run_timers(600ms, 10);
    EXPECT_EQ(holders(f, c.k.id), (std::set<std::string>{"R1_0"}));
    EXPECT_EQ(holders(f, c.j.id), (std::set<std::string>{"R0_0"}));
    EXPECT_FALSE(f.agent(c.taker).reserved(c.k.id)) << "handed over, no longer a reservation";
    // k's hand-over is an award of a later round, written by its holder for the auctioneer of j.
    ASSERT_FALSE(f.awards.empty());
    const auto handed = std::find_if(f.awards.begin(), f.awards.end(), [&](const msg::Award& a) {
      return a.request_id == c.k.id && a.robot == "R1_0";
    });
    ASSERT_NE(handed, f.awards.end());
    EXPECT_GE(handed->round, 1u);
    EXPECT_EQ(handed->auctioneer, "R3_0");
    expect_settled(f, {c.k, c.j});
    // Each then delivers its own, once.
    f.advance_sim(3600000);
    std::map<RequestId, std::set<std::string>> delivered;
    for (const auto& e : f.events)
      if (e.kind == TaskEventKind::delivered) delivered[e.request_id].insert(e.robot);
    EXPECT_EQ(delivered[c.k.id], (std::set<std::string>{"R1_0"}));
    EXPECT_EQ(delivered[c.j.id], (std::set<std::string>{"R0_0"}));
  }
}

// The race: the holder picks its request up after proposing it and before the swap reaches it.
// It keeps it; the taker lets its reservation go, never having picked it up; j is settled as
// hmr-odta would, and nothing is held twice.
TEST_F(HandOverTest, AHolderThatPickedItsRequestUpMeanwhileKeepsItAndTheTakerLetsGo) {
  Fleetlet f(fleet, map, robots(), 3, plus(true));
  HandOverCase c = make_case(f);
  until_reserved(f, c);
  if (HasFatalFailure()) return;
  // R0_0 reaches Radiology and picks k up (plan time), the offer to swap still on its way.
  const Millis pickup = f.agent(c.holder).execution().plan().front().end;
  f.advance_sim(pickup);
  ASSERT_TRUE(std::any_of(f.events.begin(), f.events.end(), [&](const msg::TaskEvent& e) {
    return e.kind == TaskEventKind::picked_up && e.request_id == c.k.id && e.robot == "R0_0";
  }));
  f.settle();
  f.run_timers(600ms, 10);
  EXPECT_EQ(holders(f, c.k.id), (std::set<std::string>{"R0_0"}));
  EXPECT_FALSE(f.agent(c.taker).reserved(c.k.id));
  for (const auto& a : f.awards)
    EXPECT_FALSE(a.request_id == c.k.id && a.robot == "R1_0") << "k was never handed over";
  expect_settled(f, {c.k, c.j});
  f.advance_sim(3600000);
  for (const auto& e : f.events)
    EXPECT_FALSE(e.request_id == c.k.id && e.robot == "R1_0") << "the taker never served k";
}

// The auctioneer of j is gone after the reservation: the taker lets it go after its window,
// and the holder keeps what it holds.
TEST_F(HandOverTest, AReservationNobodySettlesIsLetGoAndTheHolderKeepsItsRequest) {
  Fleetlet f(fleet, map, robots(), 3, plus(true));
  HandOverCase c = make_case(f);
  until_reserved(f, c);
  if (HasFatalFailure()) return;
  f.muted.insert(c.auctioneer);  // its swap offer, and all it says after, are lost
  f.settle();
  EXPECT_TRUE(f.agent(c.taker).reserved(c.k.id));
  f.run_timers(1000ms, 8);
  EXPECT_FALSE(f.agent(c.taker).reserved(c.k.id));
  EXPECT_EQ(holders(f, c.k.id), (std::set<std::string>{"R0_0"}));
}

TEST_F(AgentCoreTest, WinnersDriveTheirSchedulesAndReportEvents) {
  Fleetlet f(fleet, map, eight(), 5);
  const auto requests = stream(10, 7, DeadlineConfig::five_to_ten_e);
  for (const auto& r : requests) f.post(wire(r));
  f.settle();
  f.run_timers(600ms, 10);
  f.advance_sim(3600000);  // an hour of plan time: everything delivered
  std::map<RequestId, int> delivered;
  for (const auto& e : f.events)
    if (e.kind == TaskEventKind::delivered) ++delivered[e.request_id];
  int assigned = 0;
  for (const auto& a : f.awards)
    if (a.state == msg::AwardState::ASSIGNED) {
      ++assigned;
      EXPECT_EQ(delivered[a.request_id], 1) << "request " << a.request_id;
    }
  EXPECT_GT(assigned, 5);
  // Each robot numbers its events 1, 2, 3, ...
  std::map<std::string, std::uint64_t> last;
  for (const auto& e : f.events) {
    EXPECT_EQ(e.sequence, last[e.robot] + 1);
    last[e.robot] = e.sequence;
  }
}

}  // namespace
}  // namespace hmr::agent
