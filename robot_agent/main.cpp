// robot_agent: one robot of the fleet as its own process. Joins the DDS domain, follows the
// fleet's clock, runs the protocol core (hmr/agent/agent_core.hpp) on what arrives and writes
// what it answers. Stops cleanly on SIGINT/SIGTERM (its writers are unregistered, so the others
// see it leave at once rather than after the liveliness lease).
#include <malloc.h>

#include <chrono>
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "hmr/agent/agent_core.hpp"
#include "hmr/dds/entities.hpp"
#include "hmr/dds/fleet_clock.hpp"
#include "hmr/dds/topics.hpp"
#include "hmr/process/command_line.hpp"
#include "hmr/process/stop_signals.hpp"

namespace {


hmr::Millis wall_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

int main(int argc, char** argv) {
  // glibc gives each of Cyclone's threads its own malloc arena; with a dozen threads and 80
  // agents on one machine the half-empty arenas add up. Two are plenty for this load.
  mallopt(M_ARENA_MAX, 2);
  std::string robot, fleet_file = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
  std::string map_file = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  std::string capacity = "whole-list", penalty = "total";
  std::uint64_t domain = 0, bid_window = 500, reply_window = 1500, grace = 3000, state_period = 1000;
  bool no_world = false;
  double rtf = 1.0, energy_reserve = 0.1, speed_factor = 0, hard_margin = -1, blocked_after = 120;
  hmr::CommandLine cli("robot_agent",
                       "One robot of the fleet: runs and joins auctions over DDS (HMR-ODTA algorithms 1-4),\n"
                       "schedules what it wins with the STN and drives it (algorithm 5).");
  cli.option("robot", "ID", "Robot id, R<class>_<index> (required)", robot);
  cli.option("fleet", "FILE", "Fleet file", fleet_file);
  cli.option("map", "FILE", "Map file", map_file);
  cli.option("domain", "N", "DDS domain id (CYCLONEDDS_URI selects the discovery config)", domain);
  cli.choice("capacity", {"whole-list", "on-board"}, "Eq. 7 as written (whole SRL) or load on board", capacity);
  cli.choice("penalty", {"total", "marginal"}, "Winner rule compares total or added penalty", penalty);
  cli.option("energy-reserve", "SHARE",
             "Battery share kept beyond the minimum energy ME at every stop: the body's motion costs more than\n"
             "      the plan's estimate (dodging, corners)", energy_reserve);
  cli.option("speed-factor", "SHARE",
             "Plan travel at this share of the class speed (a body turns, brakes for corners and gives way);\n"
             "      0: the class's planning_speed_factor from the fleet file", speed_factor);
  cli.option("blocked-after-s", "S",
             "A body that gets under 1 m further in S simulated seconds of driving is blocked: the robot\n"
             "      hands back what it has not picked up and bids on nothing until it moves", blocked_after);
  cli.option("hard-margin-s", "S",
             "Plan hard drop-offs to arrive at least S simulated seconds before their deadlines;\n"
             "      negative: the fleet file's hard_deadline_margin_s", hard_margin);
  cli.option("bid-window-ms", "MS", "Wall time an auction waits for bids", bid_window);
  cli.option("reply-window-ms", "MS", "Wall time an offer waits for the winner", reply_window);
  cli.option("discovery-grace-ms", "MS", "Wall time before taking over auctions of robots not seen", grace);
  cli.option("state-period-ms", "MS", "Wall time between state messages", state_period);
  cli.flag("no-world", "Run without sim_world: the plan's times are the robot's (simulated on the spot)", no_world);
  cli.option("rtf", "X", "With --no-world: real-time factor of the agent's own clock", rtf);
  cli.parse_or_exit(argc, argv);
  hmr::block_stop_signals();
  const auto id = hmr::RobotId::parse(robot);
  if (!id) {
    std::cerr << "robot_agent: --robot needs an id like R0_3, not '" << robot << "'\nTry 'robot_agent --help'.\n";
    return 2;
  }

  try {
    const hmr::Fleet fleet = hmr::Fleet::load(fleet_file);
    const hmr::Map map = hmr::Map::load(map_file);
    fleet.check_against(map.distances(), fleet_file);
    if (!fleet.contains(*id)) throw std::runtime_error("robot " + robot + " is not in the fleet " + fleet_file);

    hmr::agent::AgentConfig config;
    config.self = *id;
    config.bid_window_ms = static_cast<hmr::Millis>(bid_window);
    config.reply_window_ms = static_cast<hmr::Millis>(reply_window);
    config.discovery_grace_ms = static_cast<hmr::Millis>(grace);
    config.state_period_ms = static_cast<hmr::Millis>(state_period);
    config.driven_by_body = !no_world;
    config.planning.capacity = capacity == "on-board" ? hmr::CapacityRule::on_board : hmr::CapacityRule::whole_list;
    config.planning.energy_reserve = energy_reserve;
    if (speed_factor < 0 || speed_factor > 1) throw std::runtime_error("--speed-factor must be in [0, 1]");
    config.planning.speed_factor =
        speed_factor > 0 ? speed_factor : fleet.robot_class(id->cls).planning_speed_factor;
    if (blocked_after <= 0) throw std::runtime_error("--blocked-after-s must be positive");
    config.blocked_after_ms = static_cast<hmr::Millis>(1000.0 * blocked_after);
    config.planning.hard_deadline_margin =
        static_cast<hmr::Millis>(1000.0 * (hard_margin >= 0 ? hard_margin : fleet.hard_deadline_margin_s));
    config.winner.penalty = penalty == "marginal" ? hmr::PenaltyBasis::marginal : hmr::PenaltyBasis::total;

    using namespace hmr;
    dds::Participant participant(static_cast<std::uint32_t>(domain));
    // The core is driven from two threads: this one (clock, body, presence, timers) and Cyclone's
    // receive thread, which runs the auction messages' listeners. Recursive: a write may deliver
    // to one of this process's own listening readers on the spot, on the writing thread. Made
    // before the readers, whose listeners use it, and `serving` only while the core exists.
    std::recursive_mutex core_mutex;
    bool serving = false;
    // Only what needs this robot at once wakes it (docs/protocol.md, "Who wakes for what"): a
    // request it is algorithm 2's auctioneer of or bids on in the first stage, a call it is asked
    // by, an offer to it. Every agent woke for every request,
    // call and award before, 4 times per auction with 80 agents on 2 cores. The rest of those
    // topics (complementary filters) it takes whenever it wakes anyway (clock ticks, 5 a
    // second), for its bookkeeping and failover.
    const auto in_stage = [&fleet, self = *id](const std::string& type_name, unsigned stage) {
      const auto type = fleet.find_type(type_name);
      return type && bids_in_stage(fleet, *type, self.cls, stage);
    };
    const auto wakes_for = [&fleet, self = *id, in_stage](const msg::ServiceRequest& m) {
      return m.id >= 0 && (auctioneer(m.id, fleet) == self || in_stage(m.type, 0));
    };
    const auto asked = [robot, in_stage](const msg::AuctionCall& m) {
      return m.auctioneer != robot && in_stage(m.request.type, m.stage);
    };
    // A new request comes as a notice, to the classes of its first stage (class partition) and
    // to its auctioneer (group partition); the whole fleet reads hmr/requests once it is
    // allocated (docs/protocol.md, "hmr/request_notices"). The filter keeps what is for us
    // (the group's other robots drop the auctioneer's notice).
    const std::string own_group = dds::auctioneer_partition(id->cls, dds::auctioneer_group(id->index));
    const auto notice_for_us = [wakes_for](const msg::RequestNotice& m) { return wakes_for(m.request); };
    auto class_notices = dds::make_filtered_reader<msg::RequestNotice>(participant, dds::auctioneer_partition(id->cls),
                                                                       notice_for_us);
    auto group_notices = dds::make_filtered_reader<msg::RequestNotice>(participant, own_group, notice_for_us);
    auto requests_in = dds::make_reader<msg::ServiceRequest>(participant);  // taken, never waited for
    auto cancels = dds::make_reader<msg::RequestCancel>(participant);
    auto biddable_calls = dds::make_filtered_reader<msg::AuctionCall>(participant, asked);
    auto other_calls = dds::make_filtered_reader<msg::AuctionCall>(
        participant, [asked](const msg::AuctionCall& m) { return !asked(m); });
    auto bids_in = dds::make_addressed_reader<msg::Bid>(participant, robot, own_group);
    auto offers_in = dds::make_addressed_reader<msg::Offer>(participant, robot, dds::auctioneer_partition(id->cls));
    auto awards_in = dds::make_reader<msg::Award>(participant);  // taken, never waited for
    auto replies_in = dds::make_addressed_reader<msg::AwardReply>(participant, robot, dds::auctioneer_partition(id->cls));
    // Peers' liveness from their presence instances, not from their periodic states (which only
    // the request server reads): 80 robots' states each second would wake every agent 80 times.
    auto presence_in = dds::make_reader<msg::RobotPresence>(participant);
    auto bodies = dds::make_reader<msg::WorldRobot>(participant, dds::robot_partition(robot));
    auto clocks = dds::make_reader<msg::Clock>(participant);
    auto events_in = dds::make_reader<msg::TaskEvent>(participant);  // every robot's: taken, never waited for
    auto calls_out = dds::make_writer<msg::AuctionCall>(participant);
    // A bid goes out in its auctioneer's group partition, a reply in its class partition
    // (hmr/dds/topics.hpp), so each reaches only those few processes. Made up front: a writer made on
    // the first bid would miss the readers it has not matched yet (volatile).
    std::map<std::pair<int, int>, dds::Writer<msg::Bid>> bids_out;  // by (class, group)
    std::vector<dds::Writer<msg::AwardReply>> replies_out;           // by class
    std::vector<dds::Writer<msg::Offer>> offers_out;                 // by class
    for (int c = 0; c < static_cast<int>(fleet.classes.size()); ++c) {
      for (int g = 0; g < std::min(dds::kAuctioneerGroups, fleet.robot_class(c).robot_count); ++g)
        bids_out.emplace(std::pair(c, g), dds::make_writer<msg::Bid>(participant, dds::auctioneer_partition(c, g)));
      replies_out.push_back(dds::make_writer<msg::AwardReply>(participant, dds::auctioneer_partition(c)));
      offers_out.push_back(dds::make_writer<msg::Offer>(participant, dds::auctioneer_partition(c)));
    }
    // Bids, replies and offers go to a robot of the fleet, in its partition; anything else (a
    // misconfigured peer) has no partition to be answered in.
    const auto fleet_robot = [&](const std::string& name) -> std::optional<RobotId> {
      const auto a = RobotId::parse(name);
      if (a && fleet.contains(*a)) return a;
      std::fprintf(stderr, "%s: not answering %s, not in the fleet\n", robot.c_str(), name.c_str());
      return std::nullopt;
    };
    auto awards_out = dds::make_writer<msg::Award>(participant);
    auto events_out = dds::make_writer<msg::TaskEvent>(participant);
    auto state_out = dds::make_writer<msg::RobotState>(participant);
    auto motion_out = dds::make_writer<msg::MotionCommand>(participant);
    auto presence_out = dds::make_writer<msg::RobotPresence>(participant);

    dds::GuardCondition shutdown(participant);
    on_stop_signal([&shutdown](const char*) { shutdown.trigger(); });
    dds::WaitSet waitset(participant);
    for (const dds::ReaderBase* r :
         std::initializer_list<const dds::ReaderBase*>{&cancels, &presence_in, &bodies, &clocks})
      waitset.attach(*r);
    const dds::WaitSet::Id shutdown_id = waitset.attach(shutdown);
    // A listener that starts an earlier timer than the one this thread sleeps toward wakes it.
    dds::GuardCondition timers_changed(participant);
    waitset.attach(timers_changed);

    FleetClock clock(wall_ms(), rtf);
    // Without a world the clock is the agent's own; with one, wait for its first tick so plans
    // start at the fleet's time. However long that takes (a world started later, a machine busy
    // with 80 agents' discovery): say so every minute, and stop only when told to.
    // Its own waitset: the main one would return at once, and keep returning, for any peer's
    // presence or other sample that arrives meanwhile and is not taken here, spinning a core.
    dds::WaitSet clock_wait(participant);
    clock_wait.attach(clocks);
    clock_wait.attach(shutdown);
    const Millis start_wall = wall_ms();
    Millis next_note = start_wall + 60000;
    while (!no_world) {
      for (const auto& c : clocks.take()) clock.on_clock(c, wall_ms());
      if (clock.world_present()) break;
      if (shutdown.triggered()) return 0;
      if (wall_ms() >= next_note) {
        std::fprintf(stderr, "%s: no clock from sim_world on domain %llu after %lld s; waiting\n", robot.c_str(),
                     static_cast<unsigned long long>(domain), static_cast<long long>((wall_ms() - start_wall) / 1000));
        next_note += 60000;
      }
      clock_wait.wait(std::chrono::milliseconds(200));
    }
    agent::AgentCore core(config, fleet, map, clock.now(wall_ms()));
    presence_out.write({robot, clock.now(wall_ms())});

    const auto publish = [&](const agent::Outbox& out, Millis sim) {
      for (const auto& m : out.calls) calls_out.write(m);
      for (const auto& m : out.bids)
        if (const auto a = fleet_robot(m.auctioneer)) bids_out.at({a->cls, dds::auctioneer_group(a->index)}).write(m);
      for (const auto& m : out.offers)
        if (const auto w = fleet_robot(m.robot)) offers_out.at(static_cast<std::size_t>(w->cls)).write(m);
      for (const auto& m : out.awards) awards_out.write(m);
      for (const auto& m : out.replies)
        if (const auto a = fleet_robot(m.auctioneer)) replies_out.at(static_cast<std::size_t>(a->cls)).write(m);
      for (const auto& m : out.events) events_out.write(m);
      if (out.motion) {
        const auto& m = *out.motion;
        std::fprintf(stderr, "%s: t=%.1f command %u %s (%zu waypoints)\n", robot.c_str(), millis_to_seconds(sim),
                     m.command_id, m.goal == msg::MotionGoal::FOLLOW ? "follow" : m.goal == msg::MotionGoal::CHARGE ? "charge" : "hold",
                     m.path.size());
        motion_out.write(m);
      }
      for (const auto& note : out.notes) std::fprintf(stderr, "%s: t=%.1f %s\n", robot.c_str(), millis_to_seconds(sim), note.c_str());
      for (const auto& e : out.events)
        std::fprintf(stderr, "%s: t=%.1f event %d request %lld at %s\n", robot.c_str(), millis_to_seconds(e.time_ms),
                     static_cast<int>(e.kind), static_cast<long long>(e.request_id), e.location.c_str());
      if (out.state) state_out.write(*out.state);
    };
    // The wall time this thread sleeps until, and the next timers it computed that from.
    Millis main_wakes_at = 0;
    // The auction messages are handled where they arrive, on the receive thread (the readers'
    // listeners): each would otherwise wait there for this thread to be scheduled, once per
    // message hop of an auction. `handle` feeds what one reader holds to the core and writes
    // the answers at once.
    const auto listen = [&](auto& reader, auto feed) {
      reader.on_data_available([&, feed] {
        std::lock_guard lock(core_mutex);
        if (!serving) return;
        const Millis wall = wall_ms();
        const Millis sim = clock.now(wall);
        agent::Outbox out;
        for (const auto& m : reader.take()) feed(m, sim, wall, out);
        publish(out, sim);
        Millis due = core.next_timer(wall);
        if (const Millis sim_due = core.next_sim_timer(); sim_due != agent::AgentCore::kNever)
          due = std::min(due, wall + clock.wall_until(sim_due, wall));
        if (due < main_wakes_at) timers_changed.trigger();
      });
    };
    listen(class_notices, [&](const msg::RequestNotice& m, Millis sim, Millis wall, agent::Outbox& out) {
      core.on_request(m.request, sim, wall, out);
    });
    listen(group_notices, [&](const msg::RequestNotice& m, Millis sim, Millis wall, agent::Outbox& out) {
      core.on_request(m.request, sim, wall, out);
    });
    listen(biddable_calls, [&](const msg::AuctionCall& m, Millis sim, Millis wall, agent::Outbox& out) {
      core.on_call(m, sim, wall, out);
    });
    listen(bids_in, [&](const msg::Bid& m, Millis sim, Millis wall, agent::Outbox& out) { core.on_bid(m, sim, wall, out); });
    listen(offers_in, [&](const msg::Offer& m, Millis sim, Millis, agent::Outbox& out) { core.on_offer(m, sim, out); });
    listen(replies_in, [&](const msg::AwardReply& m, Millis sim, Millis wall, agent::Outbox& out) {
      core.on_reply(m, sim, wall, out);
    });
    std::fprintf(stderr, "%s: up on domain %llu (%s)\n", robot.c_str(), static_cast<unsigned long long>(domain),
                 no_world ? "own clock" : "following sim_world");

    std::map<std::string, bool> peers;  // robot -> alive, as last seen
    std::unique_lock lock(core_mutex);
    serving = true;  // what the listening readers got before is taken below, on the first pass
    while (true) {
      const Millis wall = wall_ms();
      Millis timeout = std::clamp<Millis>(core.next_timer(wall) - wall, 1, 250);
      if (const Millis due = core.next_sim_timer(); due != agent::AgentCore::kNever)
        timeout = std::clamp<Millis>(clock.wall_until(due, wall), 1, timeout);
      main_wakes_at = wall + timeout;
      lock.unlock();
      const auto ready = waitset.wait(std::chrono::milliseconds(timeout));
      lock.lock();
      timers_changed.reset();
      if (std::find(ready.begin(), ready.end(), shutdown_id) != ready.end()) break;

      agent::Outbox out;
      auto now_wall = wall_ms();
      for (const auto& c : clocks.take()) clock.on_clock(c, now_wall);
      const Millis sim = clock.now(now_wall);
      for (const auto& s : presence_in.take_samples()) {
        const bool alive = s.instance_state == dds::InstanceState::alive;
        auto [it, fresh] = peers.try_emplace(s.data.robot, !alive);
        if (fresh || it->second != alive) {
          it->second = alive;
          if (const auto peer = RobotId::parse(s.data.robot)) core.on_peer(*peer, alive, sim, now_wall, out);
        }
      }
      // The listening readers are taken here too: only what came before `serving` (the core did
      // not exist yet) is ever left in them, for this first pass.
      std::vector<msg::ServiceRequest> requests;
      for (auto* notices : {&class_notices, &group_notices})
        for (auto& m : notices->take()) requests.push_back(std::move(m.request));
      for (auto& m : requests_in.take()) requests.push_back(std::move(m));
      for (const auto& m : requests) core.on_request(m, sim, now_wall, out);
      for (const auto& m : cancels.take()) core.on_cancel(m, sim, out);
      for (const auto& m : awards_in.take()) core.on_award(m, sim, now_wall, out);
      for (const auto& m : offers_in.take()) core.on_offer(m, sim, out);
      auto calls = biddable_calls.take();
      for (auto& m : other_calls.take()) calls.push_back(std::move(m));
      for (const auto& m : calls) core.on_call(m, sim, now_wall, out);
      for (const auto& m : bids_in.take()) core.on_bid(m, sim, now_wall, out);
      for (const auto& m : replies_in.take()) core.on_reply(m, sim, now_wall, out);
      for (const auto& m : events_in.take()) core.on_task_event(m, sim, now_wall, out);
      for (const auto& m : bodies.take())
        if (m.robot == robot) core.on_body(m, sim, out);
      core.tick(sim, now_wall, out);
      publish(out, sim);
    }
    serving = false;  // under the lock: no listener touches the core from here on
    lock.unlock();
    std::fprintf(stderr, "%s: stopping\n", robot.c_str());
  } catch (const std::exception& e) {
    std::cerr << "robot_agent " << robot << ": " << e.what() << "\n";
    return 1;
  }
  return 0;
}
