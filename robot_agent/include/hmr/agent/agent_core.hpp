// One robot's side of HMR-ODTA over the fleet's messages: auctioneer determination with
// failover (algorithm 2), running auctions (algorithms 1 and 4) in bidding stages, bidding
// (algorithm 3), the offer/accept handshake that keeps concurrent auctions from over-committing
// a robot or giving a request twice, and driving its schedule (algorithm 5). Pure: messages in, messages out, times
// given by the caller (docs/protocol.md, "Auction protocol"), so tests drive it directly.
#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "hmr/auction.hpp"
#include "hmr/execution.hpp"
#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/msg/messages.hpp"
#include "hmr/planner.hpp"
#include "hmr/travel_model.hpp"
#include "hmr/wall_time.hpp"

namespace hmr::agent {

struct AgentConfig {
  RobotId self;
  std::chrono::milliseconds bid_window{500};  // wall time an auction waits for the bids of live robots
  // A stage whose window ends without a single bid from the live robots it asked waits this
  // many windows more: an overloaded fleet answers late, not never (a burst on 2 cores once
  // rejected 46 of 200 requests for want of bids a window late). One silent robot among
  // answering ones still never holds an auction up.
  unsigned silent_stage_extensions = 3;
  std::chrono::milliseconds reply_window{1500};  // wall time an offer waits for the winner's answer
  unsigned max_rounds = 6;                       // offers declined this often: the request is rejected
  // hmr-odta+ (docs/protocol.md, "Hand-over"): a request no robot would take, or only with a
  // penalty, may move one request not yet picked up from a robot that then takes it to another
  // robot. Else hmr-odta, the paper's.
  bool hmr_odta_plus = false;
  // A robot holding a request reserved for a hand-over lets it go after this much wall time
  // without word of it (the auctioneer arranging it is gone).
  std::chrono::milliseconds reservation_window{6000};
  std::chrono::milliseconds state_period{1000};  // wall time between RobotState messages
  // Until every robot of the fleet is seen, or no robot new to it has appeared for this much
  // wall time, a robot does not take over auctions: its view of who is alive is still filling.
  // (Counted from the last robot found, not from the start: 80 agents starting on two cores
  // find each other over a minute or more, and a view complete "after 3 s" was not: the first
  // requests went to two auctioneers at once, each with a part of the bids.)
  std::chrono::milliseconds discovery_grace{3000};
  bool driven_by_body = false;    // a world (or real body) reports arrivals; else plan time rules
  // A body that drives a command yet moves less than `blocked_distance_m` in `blocked_after_ms`
  // of simulated time is blocked (a jam, a queue for a charging slot): the robot hands back the
  // requests it has not picked up, and bids on nothing until it moves again.
  Millis blocked_after_ms = 120000;
  double blocked_distance_m = 1.0;
  // Blocked this long while driving, it reports itself failed, as a flat robot does: what it has
  // on board is lost with it unless it moves on and delivers after all (seen: a CL0 blocked by a
  // jam at Lab with two requests on board for the last 80 minutes of a soak).
  Millis stuck_failed_after_ms = 1800000;
  // Execution monitoring: while the body drives, its agent re-times the plan once the leg under
  // way is predicted to end this much later than planned, and releases for re-auction the hard
  // requests not picked up that it would then deliver late, while one could still make it.
  bool monitor_execution = true;
  Millis retime_step_ms = 1000;
  // Legs are driven urgent, with the right of way in traffic, while a hard deadline of the plan
  // is at risk (RobotExecution::hard_deadline_at_risk): at leg start, and from the report that
  // finds it so (the leg is commanded again, urgent).
  bool urgent_legs = true;
  WinnerRule winner;
  PlanningOptions planning;  // planning.travel: the travel model to start with
  // Learn the class's travel model from its legs (this robot's and, over hmr/legs, its class
  // mates'), starting from planning.travel; else plan with planning.travel throughout.
  bool learn_travel = true;
  TravelEstimator::Options learning;
  // What legs take from the battery over eq. 3 to start with (the fleet file's energy_factor);
  // learned from the legs too when learn_travel.
  double energy_factor = 1.0;
  ExecutionOptions execution;
};

// What to publish after handling an input.
struct Outbox {
  std::vector<msg::AuctionCall> calls;
  std::vector<msg::Bid> bids;
  std::vector<msg::Offer> offers;
  std::vector<msg::Award> awards;
  std::vector<msg::AwardReply> replies;
  std::vector<msg::TaskEvent> events;
  std::vector<msg::LegRecord> legs;  // legs this robot's body drove
  std::optional<msg::RobotState> state;
  std::optional<msg::MotionCommand> motion;
  std::vector<std::string> notes;  // what happened, for the process's log
};

class AgentCore {
 public:
  // The robot starts on its class's dock with a full battery at `sim_start`.
  AgentCore(AgentConfig config, const Fleet& fleet, const Map& map, Millis sim_start);
  AgentCore(const AgentCore&) = delete;  // the execution refers to the planner member
  AgentCore& operator=(const AgentCore&) = delete;

  // `sim`: fleet time in ms (the world's clock); `wall`: the steady clock, for protocol
  // timeouts, which are about message delays and not about simulated travel.
  void on_request(const msg::ServiceRequest& request, Millis sim, WallTime wall, Outbox& out);
  void on_cancel(const msg::RequestCancel& cancel, Millis sim, WallTime wall, Outbox& out);
  void on_call(const msg::AuctionCall& call, Millis sim, WallTime wall, Outbox& out);
  void on_bid(const msg::Bid& bid, Millis sim, WallTime wall, Outbox& out);
  void on_offer(const msg::Offer& offer, Millis sim, WallTime wall, Outbox& out);
  void on_award(const msg::Award& award, Millis sim, WallTime wall, Outbox& out);
  void on_reply(const msg::AwardReply& reply, Millis sim, WallTime wall, Outbox& out);
  // This robot lets a request go that it has not picked up (it can no longer do it): it says
  // so (DROPPED) and the fleet auctions it again. False if it does not hold it or has it on board.
  bool drop(RequestId id, Millis sim, Outbox& out);
  bool blocked() const { return blocked_; }
  // The body's battery is empty away from a charge: it cannot move until someone brings it to a
  // dock. The robot reports itself failed (ROBOT_FAILED: what it has on board is lost with it),
  // hands back what it has not picked up, and takes no work until its battery holds energy again.
  bool flat() const { return flat_; }
  // Blocked for stuck_failed_after_ms while driving, and reported failed (see AgentConfig).
  bool stuck() const { return stuck_; }
  // A strict majority of the robots it has seen alive, itself included, is alive in its view
  // (the fleet file may list robots switched off). Without one (a network partition may have
  // put it on the smaller side) it takes no work, starts no pickup and takes over no lost
  // robot's requests (docs/protocol.md, "Network partition").
  bool has_quorum() const { return alive_.size() > lost_.size(); }
  // Its view of the fleet is complete: every robot of the fleet seen, or none new for
  // discovery_grace. From then on it runs the auctions it is responsible for and takes over
  // those of robots not seen: it has joined the fleet.
  bool discovered() const { return discovered_; }
  std::size_t robots_alive() const { return alive_.size(); }  // in its view, itself included
  // Requests this robot holds but set aside while it has no quorum (out of its plan).
  std::size_t set_aside() const { return set_aside_.size(); }
  // A robot let a request go (DROPPED): it is auctioned again. Pickups and deliveries tell
  // which requests a robot that fails takes with it.
  void on_task_event(const msg::TaskEvent& event, Millis sim, WallTime wall, Outbox& out);
  // Another robot appeared or its presence lost liveliness (process gone): the requests it held
  // and had not picked up are auctioned again, by the same rule as any other.
  void on_peer(RobotId robot, bool alive, Millis sim, WallTime wall, Outbox& out);
  // This robot's body: pose, battery, and whether the commanded motion is done.
  void on_body(const msg::WorldRobot& body, Millis sim, Outbox& out);
  // A leg another robot drove: one of this robot's class teaches it the class's travel times.
  void on_leg(const msg::LegRecord& leg, Millis sim, Outbox& out);
  // Timers (auction windows, state period) and, without a body, plan-time execution.
  void tick(Millis sim, WallTime wall, Outbox& out);
  // The next wall time at which tick has something to do.
  WallTime next_timer(WallTime wall) const;
  // The next simulated time at which tick has something to do (a wait in the plan ends; without
  // a body, any segment); none when nothing is due. The caller converts it with its clock.
  std::optional<Millis> next_sim_timer() const;

  const RobotExecution& execution() const { return execution_; }
  // Requests held reserved for a hand-over: in the plan, not to be picked up until handed over.
  bool reserved(RequestId id) const { return reserved_.contains(id); }
  const TravelEstimator& travel() const { return travel_; }
  RobotId id() const { return config_.self; }
  std::size_t auctions_running() const { return auctions_.size(); }

 private:
  // This robot's bid, or none while it is blocked (an infeasible one, of the least reason).
  Bid own_bid(Millis sim, const ServiceRequest& request) const;
  void watch_battery(const msg::WorldRobot& body, Millis sim, Outbox& out);
  void watch_progress(const msg::WorldRobot& body, Millis sim, Outbox& out);
  // Re-times the plan from the body's progress and releases hard requests it would deliver late:
  // at the expected times; and, at the last report before releasing one is too late, at the bound.
  void monitor(const msg::WorldRobot& body, Millis sim, Outbox& out);
  enum class Resolution { open, assigned, rejected, cancelled, delivered };
  struct KnownRequest {
    ServiceRequest request;
    Resolution resolution = Resolution::open;
    std::string robot;          // assigned to
    bool picked_up = false;     // its robot reported the pickup: it goes where that robot goes
    unsigned last_round = 0;    // highest round seen for it
    bool seen_round = false;
    unsigned award_round = 0;   // round of the outcome applied (awards are applied in round order)
    bool seen_award = false;
  };
  // A robot's offer, in its bid, to give up one of its requests for the one auctioned.
  struct SwapProposal {
    RequestId give_up = -1;
    Millis marginal = 0;  // what the auctioned request adds to its plan without give_up
    Millis saving = 0;    // what its other requests gain from losing give_up
    Millis floor() const { return marginal - saving; }
  };
  // The auctioneer of a request j, moving `give_up` from `holder` to make room for j.
  struct Move {
    RobotId holder;
    RequestId give_up = -1;
    Millis floor = 0;   // the fleet penalty it adds before give_up's new robot
    Millis budget = 0;  // awarding j directly adds this (kNever: j would be rejected)
    std::optional<RobotId> taker;  // once it holds give_up reserved, in this round of it
    unsigned give_up_round = 0;
  };
  struct Auction {
    unsigned round = 0;
    unsigned stage = 0;          // bidding stage (hmr/auction.hpp)
    WallTime opened_wall;        // of the stage
    std::set<RobotId> expected;  // live robots of the stages asked, when asked
    std::map<RobotId, Bid> bids;
    std::optional<RobotId> offered_to;
    WallTime offered_wall;
    std::set<RobotId> declined;  // robots that declined in earlier rounds
    unsigned extensions = 0;     // windows added to this stage for want of any bid
    std::map<RobotId, SwapProposal> swaps;  // hmr-odta+: with the bids
    bool move_tried = false;       // a request is moved for it at most once
    std::optional<Move> move;      // under way: a hand-over auction, then the offer to the holder
    // A hand-over auction of a request held by `holder`, arranged for request `for_request`.
    std::optional<RequestId> for_request;
    std::optional<RobotId> holder;
  };

  std::optional<RobotId> responsible(RequestId id) const;  // the first live robot of algorithm 2's order
  bool responsible_for(RequestId id) const;
  bool all_bids_in(const Auction& auction) const;  // from every expected robot still alive
  // `announce` false: round 0 of a request just published, whose first-stage robots bid on the
  // request itself; any other round or stage is asked for with a call.
  void open_auction(RequestId id, Millis sim, WallTime wall, Outbox& out, bool announce = true);
  void end_stage(RequestId id, Millis sim, WallTime wall, Outbox& out);  // widen to stage 1, or close
  void close_auction(RequestId id, Millis sim, WallTime wall, Outbox& out);
  void answer(const KnownRequest& known, unsigned round, const std::string& auctioneer, Millis sim, Outbox& out);
  // hmr-odta+: the request this robot would give up for `request`, when its own bid is
  // infinite or adds penalty.
  std::optional<SwapProposal> own_swap(Millis sim, const ServiceRequest& request, const Bid& bid) const;
  // An auction of a request its proposals could help: auctions the best proposal's request
  // among the others (a hand-over auction). False when no proposal can beat `budget`.
  bool try_move(RequestId id, Millis budget, Millis sim, WallTime wall, Outbox& out);
  void close_hand_over_auction(RequestId id, Millis sim, WallTime wall, Outbox& out);
  // The taker's reservation was answered (or not): offer the swap to the holder, or give up.
  void on_reservation_reply(RequestId id, bool accepted, Millis sim, WallTime wall, Outbox& out);
  // A move given up: the request it was for is settled on its bids as hmr-odta would.
  void abandon_move(RequestId for_request, const std::string& why, Millis sim, WallTime wall, Outbox& out);
  bool waiting_on_hand_over(const Auction& auction) const { return auction.move && !auction.offered_to; }
  // Ends our auction of `id` (settled elsewhere, or cancelled); a move waiting on it is given up.
  void end_auction(RequestId id, Millis sim, WallTime wall, Outbox& out);
  // The three hand-over offers, at the robot they are addressed to (this one, or by message).
  void offer_reservation(const msg::Offer& offer, Millis sim, WallTime wall, Outbox& out);
  void offer_swap(const msg::Offer& offer, Millis sim, WallTime wall, Outbox& out);
  void release_reservation(RequestId id, const std::string& why, Millis sim, Outbox& out);
  // The auctioneer lets `taker`'s reservation of `id` go (by message, or here).
  void withdraw(RequestId id, unsigned round, const RobotId& taker, const RobotId& holder, Millis sim, WallTime wall,
                Outbox& out);
  // An award of a request reserved here, or let go late: the hand-over done, or settled elsewhere.
  void settle_reservation(const msg::Award& award, const KnownRequest& known, Millis sim, Outbox& out);
  void publish_dropped(RequestId id, Millis sim, Outbox& out);  // says this robot let `id` go
  // A pickup that waited for its request's hand-over may go on (or the request went elsewhere).
  void resume_gated_arrival(Millis sim, Outbox& out);
  // The body ended segment `done` at `arrived` (reported at `now`): record, complete, learn.
  void arrive(const Segment& done, Millis arrived, double energy_j, Millis now, Outbox& out);
  bool take_offer(const KnownRequest& known, const std::string& auctioneer, Millis sim, Outbox& out);
  std::size_t rank(RequestId id, const std::string& auctioneer) const;
  void accept(RequestId id, const RobotId& robot, Millis sim, Outbox& out);  // writes the award, then ends
  void end_assigned(RequestId id, const RobotId& robot);  // our auction of `id` ended with `robot` holding it
  void take_over_orphans(Millis sim, WallTime wall, Outbox& out);
  // The requests lost robots held and had not picked up go back to the fleet (with a quorum only).
  void reopen_requests_of_lost(Millis sim, WallTime wall, Outbox& out);
  // Quorum lost: the requests held and not picked up leave the plan, set aside (on-board ones
  // are still delivered). Quorum back, for discovery_grace (the other side's awards and
  // pickups heard meanwhile): each is taken back if still ours and it fits, else let go.
  void set_aside_unpicked(Millis sim, Outbox& out);
  void settle_quorum_back(Millis sim, WallTime wall, Outbox& out);
  bool takes_work() const { return !blocked_ && !flat_ && has_quorum(); }
  // Reports this robot failed (ROBOT_FAILED, state `failed`): `why` for the log.
  void report_failed(const std::string& why, Millis sim, double energy_j, Outbox& out);
  void publish_events(const std::vector<ExecutionEvent>& events, Outbox& out);
  // Tells the body to drive the plan's front segment, once per segment; `renew` tells it again
  // (the leg turned urgent).
  void command_body(Millis sim, Outbox& out, bool renew = false);
  void publish_state(Millis sim, WallTime wall, Outbox& out);
  LegObservation record_leg(const Segment& leg, Millis arrived, double energy_j, Outbox& out);
  // Feeds the estimator; plans with its model once it differs from the planner's enough to matter.
  void learn(const LegObservation& leg, Millis sim, Outbox& out);
  // The same for the floor's energy factor: a leg of `model_j` by eq. 3 took `used_j`.
  void learn_energy(double model_j, double used_j, Millis sim, Outbox& out);
  // Plans from now on with `options` and the energy model as it now is.
  void replan_with(PlanningOptions options, Millis sim, Outbox& out);

  AgentConfig config_;
  const Fleet& fleet_;
  const Map& map_;
  EnergyModel energy_;
  std::unique_ptr<RobotPlanner> planner_;  // replaced when the travel model is learned anew
  RobotExecution execution_;
  TravelEstimator travel_;
  FloorEnergyEstimator floor_energy_;
  std::uint64_t leg_sequence_ = 0;
  std::set<RobotId> alive_;
  std::set<RobotId> lost_;  // seen alive, then gone: what they held may be auctioned again
  std::optional<WallTime> quorum_back_wall_;  // quorum regained then, not yet settled
  std::map<RequestId, KnownRequest> requests_;
  std::map<RequestId, Auction> auctions_;  // the ones this robot runs
  // Bids that came before their auction opened here (a robot bids on a request as soon as it
  // sees it, and may be faster than its auctioneer): kept briefly for the round they name.
  struct EarlyBids {
    WallTime first_wall;
    std::map<RobotId, Bid> bids;
    std::map<RobotId, SwapProposal> swaps;
  };
  std::map<std::pair<RequestId, unsigned>, EarlyBids> early_bids_;
  struct Held {
    std::string auctioneer;  // who offered it
    unsigned round = 0;      // in which round
  };
  std::map<RequestId, Held> held_from_;  // the requests this robot holds
  std::map<RequestId, Held> set_aside_;  // held, but out of the plan while without quorum
  // Requests reserved here for a hand-over (held_from_ names the auctioneer and round too): in
  // the plan, never picked up until the holder's award hands them over.
  struct Reservation {
    RobotId holder;
    WallTime since;
  };
  std::map<RequestId, Reservation> reserved_;
  std::map<RequestId, unsigned> released_reservations_;  // let go without word, in this round
  // The body reached the pickup of a reserved request: the arrival is completed once it is settled.
  struct GatedArrival {
    Segment leg;
    Millis arrived = 0;
    double energy_j = 0;
  };
  std::optional<GatedArrival> gated_;
  std::uint64_t event_sequence_ = 0;
  std::uint32_t command_id_ = 0;
  std::optional<Segment> commanded_;       // the segment the body was last told to drive
  bool commanded_urgent_ = false;           // and whether urgent
  bool holding_ = false;                   // the last command was HOLD with nothing planned
  std::optional<WallTime> last_state_wall_;  // none: no state published yet
  std::uint64_t published_version_ = ~std::uint64_t{0};
  std::optional<WallTime> view_grew_wall_;  // the first tick, or a robot was found since
  bool discovered_ = false;  // the view of live robots is complete enough to take over auctions
  bool took_over_ = false;
  std::optional<double> body_x_, body_y_;
  std::optional<Eigen::Vector2d> place_checked_at_;  // where an idle body was last matched to a place
  double body_yaw_ = 0;
  // Progress of the body on its command: where and when it last moved blocked_distance_m.
  std::optional<std::pair<double, double>> progress_at_;
  Millis progress_since_ = 0;
  bool blocked_ = false;
  bool flat_ = false;
  bool stuck_ = false;
  Millis blocked_since_ = 0;
  std::optional<Millis> flat_since_;  // since when the body's battery has been empty, if it is
  // Simulated time between the body's reports, the longest of late (decaying by 1/8 a report):
  // a report this far away may come too late to release a request.
  std::optional<Millis> last_report_sim_;
  Millis report_gap_ = 0;
};

}  // namespace hmr::agent
