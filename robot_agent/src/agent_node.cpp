#include "hmr/agent/agent_node.hpp"

#include "hmr/msg/checks.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <utility>
#include <vector>

#include "hmr/dds/topics.hpp"
#include "hmr/process/service_manager.hpp"

namespace hmr::agent {

namespace {

std::string partition(const Route& route) {
  return route.reach == Reach::bid_group
             ? dds::auctioneer_partition(route.to.cls, dds::auctioneer_group(route.to.index))
             : dds::auctioneer_partition(route.to.cls);
}

// One writer of M in each partition `robots` are reached in (bids: their groups; offers and
// replies: their classes).
template <class M>
std::map<std::string, dds::Writer<M>> writers_to(dds::Participant& participant, const std::vector<RobotId>& robots,
                                                 Reach reach) {
  std::map<std::string, dds::Writer<M>> writers;
  for (const RobotId& robot : robots) {
    const std::string name = partition({robot, reach});
    if (!writers.contains(name)) writers.emplace(name, dds::make_writer<M>(participant, name));
  }
  return writers;
}

const char* goal_name(msg::MotionGoal goal) {
  return goal == msg::MotionGoal::FOLLOW ? "follow" : goal == msg::MotionGoal::CHARGE ? "charge" : "hold";
}

}  // namespace

// Only what needs this robot at once wakes it (docs/protocol.md, "Who wakes for what"): a notice
// of a request it auctions or bids on in the first stage, a call asking it, a bid, an offer or a
// reply addressed to it. Every agent woke for every request, call and award before, 4 times per
// auction with 80 agents on 2 cores. The rest of those topics (complementary filters) it takes
// whenever it wakes anyway (clock ticks, 5 a second), for its bookkeeping and failover.
struct AgentNode::Listening {
  // A new request comes as a notice, to the classes of its first stage (class partition) and
  // to its auctioneer (group partition); the filter keeps what is for us (the group's other
  // robots drop the auctioneer's notice).
  dds::Reader<msg::RequestNotice> class_notices, group_notices;
  dds::Reader<msg::AuctionCall> biddable_calls;
  dds::Reader<msg::Bid> bids;
  dds::Reader<msg::Offer> offers;
  dds::Reader<msg::AwardReply> replies;
};

AgentNode::AgentNode(NodeConfig config, const Fleet& fleet, const Map& map)
    : config_(std::move(config)),
      fleet_(fleet),
      map_(map),
      routing_(fleet, config_.agent.self),
      name_(config_.agent.self.str()),
      participant_(dds::join_domain(config_.domain, config_.dds_security, config_.agent.self.str())),
      requests_in_(dds::make_reader<msg::ServiceRequest>(participant_)),
      awards_in_(dds::make_reader<msg::Award>(participant_)),
      events_in_(dds::make_reader<msg::TaskEvent>(participant_)),  // every robot's
      other_calls_(dds::make_filtered_reader<msg::AuctionCall>(
          participant_, [this](const msg::AuctionCall& m) { return !routing_.asked(m); })),
      cancels_(dds::make_reader<msg::RequestCancel>(participant_)),
      // Peers' liveness from their presence instances, not from their periodic states (which
      // only the request server reads): 80 robots' states each second would wake every agent 80 times.
      presence_in_(dds::make_reader<msg::RobotPresence>(participant_)),
      body_in_(dds::make_reader<msg::WorldRobot>(participant_, dds::robot_partition(name_))),
      class_legs_(dds::make_filtered_reader<msg::LegRecord>(
          participant_, dds::auctioneer_partition(config_.agent.self.cls),
          [this](const msg::LegRecord& m) { return m.robot != name_; })),
      clocks_(dds::make_reader<msg::Clock>(participant_)),
      calls_out_(dds::make_writer<msg::AuctionCall>(participant_)),
      bids_out_(writers_to<msg::Bid>(participant_, fleet.robots(), Reach::bid_group)),
      offers_out_(writers_to<msg::Offer>(participant_, fleet.robots(), Reach::class_partition)),
      replies_out_(writers_to<msg::AwardReply>(participant_, fleet.robots(), Reach::class_partition)),
      awards_out_(dds::make_writer<msg::Award>(participant_)),
      events_out_(dds::make_writer<msg::TaskEvent>(participant_)),
      state_out_(dds::make_writer<msg::RobotState>(participant_)),
      // In its own body's partition: DDS Security lets a robot write motion commands there only.
      motion_out_(dds::make_writer<msg::MotionCommand>(participant_, dds::robot_partition(name_))),
      legs_out_(dds::make_writer<msg::LegRecord>(participant_, dds::auctioneer_partition(config_.agent.self.cls))),
      presence_out_(dds::make_writer<msg::RobotPresence>(participant_)),
      shutdown_(participant_),
      timers_changed_(participant_),
      waitset_(participant_),
      clock_(WallClock::now(), config_.own_clock_factor) {
  for (const dds::ReaderBase* r :
       std::initializer_list<const dds::ReaderBase*>{&cancels_, &presence_in_, &body_in_, &clocks_})
    waitset_.attach(*r);
  shutdown_id_ = waitset_.attach(shutdown_);
  waitset_.attach(timers_changed_);
}

AgentNode::~AgentNode() = default;

void AgentNode::stop() { shutdown_.trigger(); }

void AgentNode::run() {
  if (!wait_for_clock()) return;
  core_.emplace(config_.agent, fleet_, map_, clock_.now(WallClock::now()));
  {
    const Listening listening = listen();
    presence_out_.write({name_, clock_.now(WallClock::now())});
    std::fprintf(stderr, "%s: up on domain %llu (%s)\n", name_.c_str(), static_cast<unsigned long long>(config_.domain),
                 config_.own_clock ? "own clock" : "following sim_world");
    serve();
  }  // the listening readers go first, each waiting for a call in progress: none uses the core after
  std::fprintf(stderr, "%s: stopping\n", name_.c_str());
}

// With a world, plans start at the fleet's time: wait for its first tick however long that takes
// (a world started later, a machine busy with 80 agents' discovery), and stop only when told to.
// Its own waitset: the main one would return at once, and keep returning, for any peer's presence
// or other sample that arrives meanwhile and is not taken here, spinning a core.
bool AgentNode::wait_for_clock() {
  if (config_.own_clock) return true;
  dds::WaitSet clock_wait(participant_);
  clock_wait.attach(clocks_);
  clock_wait.attach(shutdown_);
  const WallTime start_wall = WallClock::now();
  WallTime next_note = start_wall + std::chrono::minutes(1);
  while (true) {
    for (const auto& c : clocks_.take()) clock_.on_clock(c, WallClock::now());
    if (clock_.world_present()) return true;
    if (shutdown_.triggered()) return false;
    if (const WallTime wall = WallClock::now(); wall >= next_note) {
      std::fprintf(stderr, "%s%s: no clock from sim_world on domain %llu after %lld s; waiting\n",
                   log_prefix(LogPriority::warning), name_.c_str(),
                   static_cast<unsigned long long>(config_.domain),
                   static_cast<long long>(std::chrono::duration_cast<std::chrono::seconds>(wall - start_wall).count()));
      next_note += std::chrono::minutes(1);
    }
    if (config_.on_beat) config_.on_beat(NodeBeat{});  // alive, not ready: no clock yet
    clock_wait.wait(std::chrono::milliseconds(200));
  }
}

// The auction messages are handled where they arrive, on the receive thread: each would
// otherwise wait there for run()'s thread to be scheduled, once per message hop of an auction.
AgentNode::Listening AgentNode::listen() {
  const std::string own_class = partition({routing_.self(), Reach::class_partition});
  const std::string own_group = partition({routing_.self(), Reach::bid_group});
  const auto for_us = [this](const msg::RequestNotice& m) { return routing_.wakes_for(m); };
  const auto on_notice = handler<msg::RequestNotice>(
      [](AgentCore& core, const msg::RequestNotice& m, Millis sim, WallTime wall, Outbox& out) {
        core.on_request(m.request, sim, wall, out);
      });
  return {
      dds::make_filtered_reader<msg::RequestNotice>(participant_, own_class, for_us, on_notice),
      dds::make_filtered_reader<msg::RequestNotice>(participant_, own_group, for_us, on_notice),
      dds::make_filtered_reader<msg::AuctionCall>(
          participant_, [this](const msg::AuctionCall& m) { return routing_.asked(m); },
          handler<msg::AuctionCall>([](AgentCore& core, const msg::AuctionCall& m, Millis sim, WallTime wall,
                                       Outbox& out) { core.on_call(m, sim, wall, out); })),
      dds::make_addressed_reader<msg::Bid>(
          participant_, name_, own_group,
          handler<msg::Bid>([](AgentCore& core, const msg::Bid& m, Millis sim, WallTime wall, Outbox& out) {
            core.on_bid(m, sim, wall, out);
          })),
      dds::make_addressed_reader<msg::Offer>(
          participant_, name_, own_class,
          handler<msg::Offer>([](AgentCore& core, const msg::Offer& m, Millis sim, WallTime wall, Outbox& out) {
            core.on_offer(m, sim, wall, out);
          })),
      dds::make_addressed_reader<msg::AwardReply>(
          participant_, name_, own_class,
          handler<msg::AwardReply>([](AgentCore& core, const msg::AwardReply& m, Millis sim, WallTime wall,
                                      Outbox& out) { core.on_reply(m, sim, wall, out); })),
  };
}

template <class M>
typename dds::Reader<M>::Listener AgentNode::handler(Feed<M> feed) {
  return [this, feed](std::vector<M> taken) {
    std::lock_guard lock(mutex_);
    const WallTime wall = WallClock::now();
    const Millis sim = clock_.now(wall);
    Outbox out;
    for (const M& m : plausible(std::move(taken))) feed(*core_, m, sim, wall, out);
    publish(out, sim);
    if (next_due(wall) < main_wakes_at_) timers_changed_.trigger();
  };
}

WallTime AgentNode::next_due(WallTime wall) const {
  WallTime due = core_->next_timer(wall);
  if (const std::optional<Millis> sim_due = core_->next_sim_timer())
    due = std::min(due, wall + clock_.wall_until(*sim_due, wall));
  return due;
}

void AgentNode::serve() {
  std::unique_lock lock(mutex_);
  while (true) {
    using std::chrono::milliseconds;
    const WallTime wall = WallClock::now();
    const milliseconds timeout =
        std::clamp(std::chrono::ceil<milliseconds>(next_due(wall) - wall), milliseconds(1), milliseconds(250));
    main_wakes_at_ = wall + timeout;
    lock.unlock();
    const auto ready = waitset_.wait(timeout);
    lock.lock();
    timers_changed_.reset();
    if (std::find(ready.begin(), ready.end(), shutdown_id_) != ready.end()) return;
    take_what_came();
    if (config_.on_beat) config_.on_beat(beat());
  }
}

NodeBeat AgentNode::beat() const {
  const AgentCore& core = *core_;
  NodeBeat b;
  b.has_clock = true;
  b.joined = core.discovered();
  b.robots_alive = core.robots_alive();
  b.auctions_running = core.auctions_running();
  b.takes_work = !core.blocked() && !core.flat() && core.has_quorum();
  if (!b.takes_work) b.why_not = core.flat() ? "flat" : core.blocked() ? "blocked" : "no quorum";
  return b;
}

void AgentNode::take_what_came() {
  Outbox out;
  const WallTime wall = WallClock::now();
  for (const auto& c : plausible(clocks_.take())) clock_.on_clock(c, wall);
  const Millis sim = clock_.now(wall);
  note_peers(sim, wall, out);
  AgentCore& core = *core_;
  std::vector<msg::ServiceRequest> requests;
  for (auto& s : requests_in_.take_samples()) {
    if (s.valid_data) requests.push_back(std::move(s.data));
    else if (s.instance_state == dds::InstanceState::disposed) retire_awards(s.data.id);
  }
  for (const auto& m : plausible(std::move(requests))) core.on_request(m, sim, wall, out);
  for (const auto& m : plausible(cancels_.take())) core.on_cancel(m, sim, wall, out);
  for (const auto& m : plausible(awards_in_.take())) core.on_award(m, sim, wall, out);
  for (const auto& m : plausible(other_calls_.take())) core.on_call(m, sim, wall, out);
  for (const auto& m : plausible(events_in_.take())) core.on_task_event(m, sim, wall, out);
  for (const auto& m : plausible(body_in_.take()))
    if (m.robot == name_) core.on_body(m, sim, out);
  for (const auto& m : plausible(class_legs_.take())) core.on_leg(m, sim, out);
  core.tick(sim, wall, out);
  publish(out, sim);
}

// The server disposes a request once it is resolved: the awards this robot wrote of it are kept
// for nobody any more (they are durable for processes that restart while it is open), and would
// hold an instance in every process of the fleet for good.
void AgentNode::retire_awards(RequestId id) {
  if (!awarded_.erase(id)) return;
  msg::Award key;
  key.request_id = id;
  awards_out_.unregister(key);
}

// A peer's presence instance alive or not (its writer gone: process ended or lease lapsed).
void AgentNode::note_peers(Millis sim, WallTime wall, Outbox& out) {
  for (const auto& s : presence_in_.take_samples()) {
    const bool alive = s.instance_state == dds::InstanceState::alive;
    auto [it, fresh] = peers_.try_emplace(s.data.robot, !alive);
    if (fresh || it->second != alive) {
      it->second = alive;
      if (const auto peer = RobotId::parse(s.data.robot); peer && fleet_.contains(*peer))
        core_->on_peer(*peer, alive, sim, wall, out);
    }
  }
}

void AgentNode::publish(const Outbox& out, Millis sim) {
  for (const auto& m : out.calls) calls_out_.write_once(m);
  for (const auto& m : out.bids) send(bids_out_, m);
  for (const auto& m : out.offers) send(offers_out_, m);
  for (const auto& m : out.awards) {
    // A rejection is final, and the server never publishes a request no robot took (it has no
    // disposal to wait for): unregistered as written. A server that missed it republishes the
    // request when it restarts, and the fleet decides again.
    if (m.state == msg::AwardState::REJECTED) {
      awards_out_.write_once(m);
      awarded_.erase(m.request_id);
      continue;
    }
    awards_out_.write(m);
    awarded_.insert(m.request_id);
  }
  for (const auto& m : out.replies) send(replies_out_, m);
  for (const auto& m : out.events) events_out_.write(m);
  for (const auto& m : out.legs) legs_out_.write(m);
  if (const auto& m = out.motion) {
    std::fprintf(stderr, "%s: t=%.1f command %u %s (%zu waypoints)\n", name_.c_str(), millis_to_seconds(sim),
                 m->command_id, goal_name(m->goal), m->path.size());
    motion_out_.write(*m);
  }
  log(out, sim);
  if (out.state) state_out_.write(*out.state);
}

template <class M>
std::vector<M> AgentNode::plausible(std::vector<M> taken) const {
  return msg::plausible(std::move(taken), fleet_, map_.distances(),
                        [this](const std::string& why) {
                          std::fprintf(stderr, "%s%s: %s\n", log_prefix(LogPriority::warning), name_.c_str(), why.c_str());
                        });
}

template <class M>
void AgentNode::send(std::map<std::string, dds::Writer<M>>& writers, const M& message) {
  if (const auto route = routing_.route(message))
    writers.at(partition(*route)).write_once(message);
  else
    std::fprintf(stderr, "%s%s: not answering %s, not in the fleet\n", log_prefix(LogPriority::warning), name_.c_str(),
                 addressee(message).c_str());
}

void AgentNode::log(const Outbox& out, Millis sim) const {
  const char* self = name_.c_str();
  for (const auto& note : out.notes)
    std::fprintf(stderr, "%s: t=%.1f %s\n", self, millis_to_seconds(sim), note.c_str());
  for (const auto& e : out.events)
    std::fprintf(stderr, "%s: t=%.1f event %d request %lld at %s\n", self, millis_to_seconds(e.time_ms),
                 static_cast<int>(e.kind), static_cast<long long>(e.request_id), e.location.c_str());
}

}  // namespace hmr::agent
