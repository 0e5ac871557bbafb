// One robot of the fleet on the DDS domain: the protocol core (agent_core.hpp) with the readers
// and writers around it, the routing of what it writes (routing.hpp), the fleet's clock and the
// two threads that drive it (docs/protocol.md, "Who wakes for what"):
//  - run()'s thread waits (a WaitSet) for the clock, its body, presence changes, cancellations
//    and its timers, and then also takes what needs no haste (requests, awards, task events,
//    the calls that do not ask it);
//  - Cyclone's receive thread runs the listeners of what an auction needs of it at once
//    (notices, calls asking it, bids, offers and replies addressed to it) and answers on the spot.
// Both hold one lock while they use the core. The listening readers exist only while the core
// does: made with it, once the fleet's time is known, and destroyed before it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>

#include "hmr/agent/agent_core.hpp"
#include "hmr/agent/routing.hpp"
#include "hmr/dds/entities.hpp"
#include "hmr/dds/fleet_clock.hpp"

namespace hmr::agent {

// How the node is doing, as run()'s thread sees it each time it wakes (at least 4 times a second):
// the process tells systemd when the robot is ready and feeds its watchdog from it, so a thread
// that hangs (a deadlock on the core's lock, a wait that never returns) stops the beats.
struct NodeBeat {
  bool has_clock = false;  // the fleet's time is known (the world's first clock, or its own)
  bool joined = false;     // AgentCore::discovered(): it sees the fleet and runs auctions
  std::size_t robots_alive = 0;  // in its view, itself included
  std::size_t auctions_running = 0;
  bool takes_work = false;  // not blocked, not flat and with a quorum
  const char* why_not = nullptr;  // when it takes no work: "blocked", "flat", "no quorum"
};

struct NodeConfig {
  AgentConfig agent;            // the protocol core's; agent.self is this robot
  std::uint32_t domain = 0;     // DDS domain id (CYCLONEDDS_URI selects the discovery config)
  std::filesystem::path dds_security;  // DDS Security credentials folder; empty: plain DDS
  // No sim_world: the agent's time is its own, wall time since start × own_clock_factor, and it
  // starts at once instead of waiting for the world's first clock.
  bool own_clock = false;
  double own_clock_factor = 1.0;
  // Called on run()'s thread with the core's lock held, each time that thread wakes; keep it short.
  std::function<void(const NodeBeat&)> on_beat;
};

class AgentNode {
 public:
  // Joins the domain with every writer and the readers run()'s thread takes; the fleet and the
  // map must outlive the node.
  AgentNode(NodeConfig config, const Fleet& fleet, const Map& map);
  AgentNode(const AgentNode&) = delete;
  AgentNode& operator=(const AgentNode&) = delete;
  ~AgentNode();

  // Waits for the world's first clock (saying so on stderr every minute), then serves until
  // stop(). Stopped before the clock came, it returns without having served.
  void run();
  // From any thread but a signal handler's (hmr/process/stop_signals.hpp): run() returns soon.
  void stop();

 private:
  struct Listening;  // the listening readers, alive while run() serves

  bool wait_for_clock();  // false: stopped first
  Listening listen();
  void serve();           // run()'s thread, until stop()
  void take_what_came();  // one wakeup of run()'s thread
  NodeBeat beat() const;  // with the core, under the lock
  void note_peers(Millis sim, WallTime wall, Outbox& out);
  void retire_awards(RequestId id);
  // What one listener feeds the core with, wrapped in the lock, the clock and the answers.
  template <class M>
  using Feed = void (*)(AgentCore& core, const M& message, Millis sim, WallTime wall, Outbox& out);
  template <class M>
  typename dds::Reader<M>::Listener handler(Feed<M> feed);
  WallTime next_due(WallTime wall) const;  // when the core next has something to do
  void publish(const Outbox& out, Millis sim);
  template <class M>
  void send(std::map<std::string, dds::Writer<M>>& writers, const M& message);
  // What it takes, without the messages no fleet could send (hmr/msg/checks.hpp), each logged.
  template <class M>
  std::vector<M> plausible(std::vector<M> taken) const;
  void log(const Outbox& out, Millis sim) const;  // its notes and task events

  NodeConfig config_;
  const Fleet& fleet_;
  const Map& map_;
  const Routing routing_;
  const std::string name_;  // this robot's, as the fleet's messages name it
  dds::Participant participant_;
  // Taken by run()'s thread whenever it wakes anyway (the first four), or waited for.
  dds::Reader<msg::ServiceRequest> requests_in_;
  dds::Reader<msg::Award> awards_in_;
  dds::Reader<msg::TaskEvent> events_in_;
  dds::Reader<msg::AuctionCall> other_calls_;  // those that do not ask this robot
  dds::Reader<msg::RequestCancel> cancels_;
  dds::Reader<msg::RobotPresence> presence_in_;
  dds::Reader<msg::WorldRobot> body_in_;
  dds::Reader<msg::LegRecord> class_legs_;  // the legs its class mates drove (hmr/legs, class partition)
  dds::Reader<msg::Clock> clocks_;
  dds::Writer<msg::AuctionCall> calls_out_;
  // Bids, offers and replies by partition (hmr/dds/topics.hpp), every one made up front: a
  // writer made on the first message would miss the readers it has not matched yet (volatile).
  std::map<std::string, dds::Writer<msg::Bid>> bids_out_;
  std::map<std::string, dds::Writer<msg::Offer>> offers_out_;
  std::map<std::string, dds::Writer<msg::AwardReply>> replies_out_;
  dds::Writer<msg::Award> awards_out_;
  std::set<RequestId> awarded_;  // requests this robot wrote an award of, until the server retracts them
  dds::Writer<msg::TaskEvent> events_out_;
  dds::Writer<msg::RobotState> state_out_;
  dds::Writer<msg::MotionCommand> motion_out_;
  dds::Writer<msg::LegRecord> legs_out_;
  dds::Writer<msg::RobotPresence> presence_out_;
  dds::GuardCondition shutdown_;
  // Triggered by a listener that starts an earlier timer than the one run()'s thread sleeps toward.
  dds::GuardCondition timers_changed_;
  dds::WaitSet waitset_;
  dds::WaitSet::Id shutdown_id_;
  FleetClock clock_;
  // Recursive: a write may deliver to one of this process's own listening readers on the spot,
  // on the writing thread, which holds the lock already.
  std::recursive_mutex mutex_;
  std::optional<AgentCore> core_;  // once the fleet's time is known
  WallTime main_wakes_at_;         // what run()'s thread sleeps until
  std::map<std::string, bool> peers_;  // robot -> alive, as last seen
};

}  // namespace hmr::agent
