#include "hmr/agent/agent_core.hpp"

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <utility>

#include "hmr/msg/request_messages.hpp"

namespace hmr::agent {

namespace {

// A body below this speed is at rest; one farther than this from the place its agent last
// reached stands elsewhere (the world counts a robot arrived within 2 m where others crowd).
constexpr double kAtRestMps = 0.05;
constexpr double kOffPlaceM = 2.5;

bool same_segment(const Segment& a, const Segment& b) {
  return a.kind == b.kind && a.from == b.from && a.to == b.to && a.begin == b.begin;
}

}  // namespace

AgentCore::AgentCore(AgentConfig config, const Fleet& fleet, const Map& map, Millis sim_start)
    : config_(config),
      fleet_(fleet),
      map_(map),
      energy_(fleet.energy, config.energy_factor),
      planner_(std::make_unique<RobotPlanner>(fleet.robot_class(config.self.cls), fleet.efficiency(config.self.cls),
                                              map.distances(), energy_, config.planning)),
      execution_(config.self, *planner_, map.find(fleet.robot_class(config.self.cls).start_dock), sim_start,
                 fleet.robot_class(config.self.cls).initial_energy_j, config.execution),
      travel_(config.planning.travel, config.learning),
      floor_energy_(config.energy_factor) {
  if (!fleet.contains(config.self)) throw std::invalid_argument("robot " + config.self.str() + " is not in the fleet");
  alive_.insert(config.self);
}

std::optional<RobotId> AgentCore::responsible(RequestId id) const {
  for (const RobotId& candidate : auctioneer_succession(id, fleet_))
    if (alive_.contains(candidate)) return candidate;
  return std::nullopt;
}

bool AgentCore::responsible_for(RequestId id) const { return responsible(id) == config_.self; }

void AgentCore::on_request(const msg::ServiceRequest& m, Millis sim, WallTime wall, Outbox& out) {
  if (requests_.contains(m.id)) return;  // re-published after a server restart: known already
  const auto request = from_message(m, fleet_, map_.distances());
  if (!request) return;
  KnownRequest& known = requests_[m.id];
  known.request = *request;
  if (discovered_ && responsible_for(m.id)) {
    open_auction(m.id, sim, wall, out, false);
    return;
  }
  // Round 0's first stage needs no call: every robot knows who runs the auction (algorithm 2
  // among the live robots) and answers the request itself, a message hop sooner.
  const auto auctioneer = responsible(m.id);
  if (auctioneer && *auctioneer != config_.self && bids_in_stage(fleet_, known.request.type, config_.self.cls, 0))
    answer(known, 0, auctioneer->str(), sim, out);
}

namespace {

// A call's closing time is fleet time, its window wall time: read 1:1 (the field only informs;
// auctions close on the wall clock).
Millis closes_at(Millis sim, std::chrono::milliseconds window) { return sim + window.count(); }

}  // namespace

void AgentCore::open_auction(RequestId id, Millis sim, WallTime wall, Outbox& out, bool announce) {
  KnownRequest& known = requests_.at(id);
  Auction& auction = auctions_[id];
  auction.round = known.seen_round ? known.last_round + 1 : 0;
  known.last_round = auction.round;
  known.seen_round = true;
  auction.stage = 0;
  auction.opened_wall = wall;
  auction.extensions = 0;
  // Robots of a class that does not serve the type would only answer "infinite" (algorithm 3):
  // they stay silent and nobody waits for them, which spares every auction their messages. Of
  // the others, the first stage's (hmr/auction.hpp).
  auction.expected.clear();
  const auto first = bidding_classes(fleet_, known.request.type, 0);
  for (const RobotId& r : alive_)
    if (std::find(first.begin(), first.end(), r.cls) != first.end()) auction.expected.insert(r);
  auction.bids.clear();
  auction.swaps.clear();
  auction.move.reset();
  const std::optional<RobotId> offered_before = auction.offered_to;
  auction.offered_to.reset();
  if (auction.round > 0)
    out.notes.push_back("request " + std::to_string(id) + ": round " + std::to_string(auction.round) + " opened" +
                        (offered_before ? " (no acceptance from " + offered_before->str() + ")" : ""));
  if (announce)
    out.calls.push_back({id, auction.round, 0, config_.self.str(), closes_at(sim, config_.bid_window),
                         to_message(known.request, fleet_, map_.distances())});
  if (const auto early = early_bids_.find({id, auction.round}); early != early_bids_.end()) {
    auction.bids = std::move(early->second.bids);
    auction.swaps = std::move(early->second.swaps);
    early_bids_.erase(early);
  }
  // The auctioneer bids too (algorithm 1), without a round trip.
  if (!reserved_.contains(id)) {
    const Bid bid = own_bid(sim, known.request);
    auction.bids[config_.self] = bid;
    if (const auto swap = own_swap(sim, known.request, bid)) auction.swaps[config_.self] = *swap;
  }
  if (all_bids_in(auction)) end_stage(id, sim, wall, out);
}

void AgentCore::end_stage(RequestId id, Millis sim, WallTime wall, Outbox& out) {
  Auction& auction = auctions_.at(id);
  const KnownRequest& known = requests_.at(id);
  if (auction.for_request) {
    close_hand_over_auction(id, sim, wall, out);
    return;
  }
  if (auction.stage == 0) {
    std::vector<Bid> bids;
    for (const auto& [robot, bid] : auction.bids) bids.push_back(bid);
    const auto best = select_winner(bids, config_.winner);
    if (!best || !settles_first_stage(bids[*best], fleet_, known.request.type, config_.winner)) {
      std::set<RobotId> more;
      const auto second = bidding_classes(fleet_, known.request.type, 1);
      for (const RobotId& r : alive_)
        if (std::find(second.begin(), second.end(), r.cls) != second.end() && !auction.bids.contains(r)) more.insert(r);
      if (!more.empty()) {
        auction.stage = 1;
        auction.opened_wall = wall;
        auction.extensions = 0;
        auction.expected.insert(more.begin(), more.end());
        out.calls.push_back({id, auction.round, 1, config_.self.str(), closes_at(sim, config_.bid_window),
                             to_message(known.request, fleet_, map_.distances())});
        return;
      }
    }
  }
  close_auction(id, sim, wall, out);
}

bool AgentCore::all_bids_in(const Auction& auction) const {
  return std::all_of(auction.expected.begin(), auction.expected.end(),
                     [&](const RobotId& r) { return auction.bids.contains(r) || !alive_.contains(r); });
}

void AgentCore::on_call(const msg::AuctionCall& call, Millis sim, WallTime wall, Outbox& out) {
  (void)wall;
  auto known = requests_.find(call.request_id);
  if (known == requests_.end()) {
    // The call carries the request: a robot bids without waiting for hmr/requests, which it
    // reads only when it wakes anyway (the call may overtake the request, too).
    const auto request = call.request.id == call.request_id ? from_message(call.request, fleet_, map_.distances())
                                                            : std::nullopt;
    if (!request) return;
    known = requests_.emplace(call.request_id, KnownRequest{}).first;
    known->second.request = *request;
  }
  known->second.last_round = std::max(known->second.last_round, call.round);
  known->second.seen_round = true;
  if (call.auctioneer == config_.self.str() || call.holder == config_.self.str()) return;
  if (!bids_in_stage(fleet_, known->second.request.type, config_.self.cls, call.stage)) return;  // not asked
  answer(known->second, call.round, call.auctioneer, sim, out);
}

void AgentCore::answer(const KnownRequest& known, unsigned round, const std::string& auctioneer, Millis sim,
                       Outbox& out) {
  const RequestId id = known.request.id;
  // Held reserved for a hand-over, it is neither this robot's to claim nor free to bid on.
  if (reserved_.contains(id)) return;
  const auto& srl = execution_.srl();
  if (std::any_of(srl.begin(), srl.end(), [&](const auto& e) { return e.request.id == id; })) {
    // A new auctioneer took over a request this robot already holds: say so instead of bidding.
    out.replies.push_back({id, round, config_.self.str(), true, auctioneer});
    return;
  }
  const Bid bid = own_bid(sim, known.request);
  msg::Bid m{id, round, config_.self.str(), bid.status, bid.penalty, bid.marginal_penalty,
             bid.completion, bid.efficiency, bid.used_energy_j, bid.remaining_energy_j,
             static_cast<std::uint32_t>(execution_.plan_version()), auctioneer};
  if (const auto swap = own_swap(sim, known.request, bid)) {
    m.swap_request_id = swap->give_up;
    m.swap_marginal_penalty_ms = swap->marginal;
    m.swap_saving_ms = swap->saving;
  }
  out.bids.push_back(std::move(m));
}

std::optional<AgentCore::SwapProposal> AgentCore::own_swap(Millis sim, const ServiceRequest& request,
                                                           const Bid& bid) const {
  if (!config_.hmr_odta_plus || !takes_work() || (bid.feasible() && bid.marginal_penalty == 0)) return std::nullopt;
  std::vector<RequestId> keep;  // a reservation is not this robot's to give
  for (const auto& [id, reservation] : reserved_) keep.push_back(id);
  const auto swap = execution_.best_swap(sim, request, BidMethod::fast, keep);
  // Worth a hand-over only if it does better here than the bid itself.
  if (!swap || (bid.feasible() && swap->floor() >= bid.marginal_penalty)) return std::nullopt;
  return SwapProposal{swap->give_up, swap->bid.marginal_penalty, swap->saving};
}

void AgentCore::on_bid(const msg::Bid& m, Millis sim, WallTime wall, Outbox& out) {
  const auto robot = RobotId::parse(m.robot);
  if (!robot || !fleet_.contains(*robot)) return;
  const auto it = auctions_.find(m.request_id);
  const bool early = it == auctions_.end() || it->second.round < m.round;
  if (!early && (it->second.round != m.round || it->second.offered_to)) return;
  Bid bid;
  bid.robot = *robot;
  bid.status = m.status;
  bid.penalty = m.penalty_ms;
  bid.marginal_penalty = m.marginal_penalty_ms;
  bid.completion = m.completion_ms;
  bid.efficiency = m.efficiency;
  bid.used_energy_j = m.used_energy_j;
  bid.remaining_energy_j = m.remaining_energy_j;
  std::optional<SwapProposal> swap;
  if (m.swap_request_id >= 0) swap = SwapProposal{m.swap_request_id, m.swap_marginal_penalty_ms, m.swap_saving_ms};
  if (early) {
    const auto known = requests_.find(m.request_id);
    if (known != requests_.end() && known->second.resolution != Resolution::open) return;  // settled
    auto [slot, fresh] = early_bids_.try_emplace({m.request_id, m.round});
    if (fresh) slot->second.first_wall = wall;
    slot->second.bids[*robot] = bid;
    if (swap) slot->second.swaps[*robot] = *swap;
    return;
  }
  it->second.bids[*robot] = bid;
  if (swap) it->second.swaps[*robot] = *swap;
  if (all_bids_in(it->second)) end_stage(m.request_id, sim, wall, out);
}

void AgentCore::close_auction(RequestId id, Millis sim, WallTime wall, Outbox& out) {
  Auction& auction = auctions_.at(id);
  KnownRequest& known = requests_.at(id);
  std::vector<Bid> bids;
  for (const auto& [robot, bid] : auction.bids) bids.push_back(bid);
  const auto winner = select_winner(bids, config_.winner);
  if (config_.hmr_odta_plus && !auction.move_tried && auction.round < config_.max_rounds &&
      (!winner || bids[*winner].marginal_penalty > 0) &&
      try_move(id, winner ? bids[*winner].marginal_penalty : kNever, sim, wall, out))
    return;
  if (!winner || auction.round >= config_.max_rounds) {
    Infeasibility reason = Infeasibility::type;
    for (const Bid& b : bids) reason = std::max(reason, b.status);
    // Still a winner after max_rounds: every winner declined, its plan having filled up since it
    // bid; reported as what the robots ran out of.
    if (winner) reason = Infeasibility::capacity;
    out.notes.push_back("request " + std::to_string(id) + " rejected in round " + std::to_string(auction.round) + ": " +
                        to_string(reason) + " (" + std::to_string(bids.size()) + " bids, " +
                        std::to_string(auction.expected.size()) + " expected)");
    out.awards.push_back({id, auction.round, config_.self.str(), "", msg::AwardState::REJECTED, reason, sim});
    known.resolution = Resolution::rejected;
    known.award_round = auction.round;
    known.seen_award = true;
    auctions_.erase(id);
    return;
  }
  const RobotId chosen = bids[*winner].robot;
  if (chosen == config_.self) {
    if (take_offer(known, config_.self.str(), sim, out)) {
      accept(id, chosen, sim, out);
    } else {
      auction.declined.insert(chosen);
      open_auction(id, sim, wall, out);
    }
    return;
  }
  auction.offered_to = chosen;
  auction.offered_wall = wall;
  out.offers.push_back({id, auction.round, config_.self.str(), chosen.str(), sim});
}

namespace {

std::string ms_text(Millis t) { return t == kNever ? "inf" : std::to_string(t / 1000) + " s"; }

}  // namespace

bool AgentCore::try_move(RequestId id, Millis budget, Millis sim, WallTime wall, Outbox& out) {
  Auction& auction = auctions_.at(id);
  auction.move_tried = true;
  // The proposal of least floor whose request this robot knows is still its robot's, unstarted,
  // and not being auctioned here already.
  std::optional<std::pair<RobotId, SwapProposal>> best;
  for (const auto& [robot, proposal] : auction.swaps) {
    if (proposal.floor() >= budget || !alive_.contains(robot) || auctions_.contains(proposal.give_up)) continue;
    const auto held = requests_.find(proposal.give_up);
    if (held == requests_.end() || held->second.resolution != Resolution::assigned ||
        held->second.robot != robot.str() || held->second.picked_up)
      continue;
    if (!best || proposal.floor() < best->second.floor()) best = {robot, proposal};
  }
  if (!best) return false;
  const auto& [holder, proposal] = *best;
  KnownRequest& moved = requests_.at(proposal.give_up);
  Auction& hand_over = auctions_[proposal.give_up];
  hand_over.round = moved.last_round + 1;  // supersedes every award of it so far
  moved.last_round = hand_over.round;
  moved.seen_round = true;
  hand_over.stage = 1;  // every serving class at once: one window, not two
  hand_over.opened_wall = wall;
  hand_over.for_request = id;
  hand_over.holder = holder;
  for (const RobotId& r : alive_)
    if (r != holder && fleet_.robot_class(r.cls).serves(moved.request.type)) hand_over.expected.insert(r);
  for (unsigned stage : {0u, 1u})
    if (!bidding_classes(fleet_, moved.request.type, stage).empty())
      out.calls.push_back({proposal.give_up, hand_over.round, stage, config_.self.str(),
                           closes_at(sim, config_.bid_window), to_message(moved.request, fleet_, map_.distances()),
                           holder.str()});
  auction.move = Move{holder, proposal.give_up, proposal.floor(), budget, std::nullopt, 0};
  out.notes.push_back("request " + std::to_string(id) + ": " + holder.str() + " would take it in place of request " +
                      std::to_string(proposal.give_up) + " (adding " + ms_text(proposal.floor()) +
                      " of penalty before that one's, against " + ms_text(budget) + " directly): auctioning " +
                      std::to_string(proposal.give_up) + " among the others");
  if (holder != config_.self && hand_over.expected.contains(config_.self))
    hand_over.bids[config_.self] = own_bid(sim, moved.request);
  if (all_bids_in(hand_over)) close_hand_over_auction(proposal.give_up, sim, wall, out);
  return true;
}

void AgentCore::close_hand_over_auction(RequestId id, Millis sim, WallTime wall, Outbox& out) {
  Auction& hand_over = auctions_.at(id);
  const RequestId for_request = *hand_over.for_request;
  const auto waiting = auctions_.find(for_request);
  if (waiting == auctions_.end() || !waiting->second.move || waiting->second.move->give_up != id) {
    auctions_.erase(id);  // the request it was for was settled meanwhile
    return;
  }
  const Move& move = *waiting->second.move;
  std::vector<Bid> bids;
  for (const auto& [robot, bid] : hand_over.bids)
    if (robot != move.holder) bids.push_back(bid);
  const auto taker = select_winner(bids, config_.winner);
  if (!taker || move.floor + bids[*taker].marginal_penalty >= move.budget) {
    auctions_.erase(id);
    abandon_move(for_request, "no robot takes request " + std::to_string(id) + " for less", sim, wall, out);
    return;
  }
  const RobotId chosen = bids[*taker].robot;
  hand_over.offered_to = chosen;
  hand_over.offered_wall = wall;
  const msg::Offer reservation{id, hand_over.round, config_.self.str(), chosen.str(), sim, move.holder.str()};
  if (chosen == config_.self) {
    offer_reservation(reservation, sim, wall, out);  // answers itself: see on_reply
    return;
  }
  out.offers.push_back(reservation);
}

void AgentCore::on_reservation_reply(RequestId id, bool accepted, Millis sim, WallTime wall, Outbox& out) {
  Auction& hand_over = auctions_.at(id);
  const RequestId for_request = *hand_over.for_request;
  const RobotId taker = *hand_over.offered_to;
  const unsigned round = hand_over.round;
  const RobotId holder = *hand_over.holder;
  auctions_.erase(id);
  const auto waiting = auctions_.find(for_request);
  const bool still_wanted =
      waiting != auctions_.end() && waiting->second.move && waiting->second.move->give_up == id;
  if (!accepted || !still_wanted) {
    if (accepted) withdraw(id, round, taker, holder, sim, wall, out);  // reserved for nothing: let it go
    if (still_wanted) abandon_move(for_request, taker.str() + " declined request " + std::to_string(id), sim, wall, out);
    return;
  }
  // The taker holds it reserved: the holder may now take the new request in its place.
  Auction& auction = waiting->second;
  auction.move->taker = taker;
  auction.move->give_up_round = round;
  auction.offered_to = holder;
  auction.offered_wall = wall;
  msg::Offer swap{for_request, auction.round, config_.self.str(), holder.str(), sim};
  swap.give_up_request_id = id;
  swap.give_up_to = taker.str();
  swap.give_up_round = round;
  if (holder == config_.self) {
    offer_swap(swap, sim, wall, out);  // answers itself
    return;
  }
  out.offers.push_back(swap);
}

void AgentCore::end_auction(RequestId id, Millis sim, WallTime wall, Outbox& out) {
  const auto it = auctions_.find(id);
  if (it == auctions_.end()) return;
  const std::optional<RequestId> for_request = it->second.for_request;
  const Auction ended = std::move(it->second);
  auctions_.erase(it);
  // The taker may hold it reserved: no longer wanted.
  if (for_request && ended.offered_to) withdraw(id, ended.round, *ended.offered_to, *ended.holder, sim, wall, out);
  // A hand-over auction of a request settled otherwise: the move waiting on it is off.
  if (for_request && auctions_.contains(*for_request) && auctions_.at(*for_request).move &&
      auctions_.at(*for_request).move->give_up == id)
    abandon_move(*for_request, "request " + std::to_string(id) + " was settled otherwise", sim, wall, out);
}

void AgentCore::withdraw(RequestId id, unsigned round, const RobotId& taker, const RobotId& holder, Millis sim,
                         WallTime wall, Outbox& out) {
  const msg::Offer withdrawal{id, round, config_.self.str(), taker.str(), sim, holder.str(), true};
  if (taker == config_.self) offer_reservation(withdrawal, sim, wall, out);
  else out.offers.push_back(withdrawal);
}

void AgentCore::abandon_move(RequestId for_request, const std::string& why, Millis sim, WallTime wall, Outbox& out) {
  Auction& auction = auctions_.at(for_request);
  auction.move.reset();
  auction.offered_to.reset();
  out.notes.push_back("request " + std::to_string(for_request) + ": no move (" + why + "), settled on its bids");
  close_auction(for_request, sim, wall, out);  // move_tried: as hmr-odta
}

void AgentCore::offer_reservation(const msg::Offer& offer, Millis sim, WallTime wall, Outbox& out) {
  const RequestId id = offer.request_id;
  const std::string what = "hand-over of request " + std::to_string(id) + " from " + offer.holder + " (round " +
                           std::to_string(offer.round) + ", " + offer.auctioneer + ")";
  const auto reply = [&](bool accepted) {
    const msg::AwardReply answer{id, offer.round, config_.self.str(), accepted, offer.auctioneer};
    if (offer.auctioneer == config_.self.str()) on_reply(answer, sim, wall, out);
    else out.replies.push_back(answer);
  };
  const auto reservation = reserved_.find(id);
  if (offer.withdrawn) {
    if (reservation != reserved_.end() && held_from_.at(id).auctioneer == offer.auctioneer &&
        held_from_.at(id).round == offer.round)
      release_reservation(id, "withdrawn: " + offer.holder + " kept it", sim, out);
    return;
  }
  const auto known = requests_.find(id);
  const auto holder = RobotId::parse(offer.holder);
  const auto& srl = execution_.srl();
  const bool holds = std::any_of(srl.begin(), srl.end(), [&](const auto& e) { return e.request.id == id; });
  if (known == requests_.end() || !holder || holds || known->second.resolution != Resolution::assigned ||
      known->second.picked_up) {
    out.notes.push_back(what + ": declined");
    reply(false);
    return;
  }
  const Bid fresh = own_bid(sim, known->second.request);
  if (!fresh.feasible()) {
    out.notes.push_back(what + ": declined, no longer fits");
    reply(false);
    return;
  }
  execution_.assign(sim, known->second.request, fresh);
  execution_.hold_pickup(id, true);
  held_from_[id] = {offer.auctioneer, offer.round};
  reserved_[id] = {*holder, wall};
  out.notes.push_back(what + ": reserved");
  command_body(sim, out);
  reply(true);
}

void AgentCore::offer_swap(const msg::Offer& offer, Millis sim, WallTime wall, Outbox& out) {
  const RequestId id = offer.request_id, give_up = offer.give_up_request_id;
  const std::string what = "offer of request " + std::to_string(id) + " round " + std::to_string(offer.round) +
                           " in place of request " + std::to_string(give_up) + " from " + offer.auctioneer;
  const auto reply = [&](bool accepted) {
    const msg::AwardReply answer{id, offer.round, config_.self.str(), accepted, offer.auctioneer};
    out.notes.push_back(what + (accepted ? ": accepted, " + std::to_string(give_up) + " handed to " + offer.give_up_to
                                         : std::string(": declined")));
    if (offer.auctioneer == config_.self.str()) on_reply(answer, sim, wall, out);
    else out.replies.push_back(answer);
  };
  const auto known = requests_.find(id);
  const auto taker = RobotId::parse(offer.give_up_to);
  std::optional<RobotExecution::SwapBid> swap;
  if (known != requests_.end() && known->second.resolution == Resolution::open && taker && takes_work() &&
      held_from_.contains(give_up) && !reserved_.contains(give_up))
    swap = execution_.bid_without(sim, known->second.request, give_up);  // none once picked up
  if (!swap) {
    reply(false);
    return;
  }
  // The hand-over: this robot lets the request go and takes the new one in one step, and its
  // awards tell the taker (whose reservation becomes its own), the fleet and the server.
  execution_.swap(sim, known->second.request, *swap);
  held_from_.erase(give_up);
  held_from_[id] = {offer.auctioneer, offer.round};
  out.awards.push_back({give_up, offer.give_up_round, offer.auctioneer, offer.give_up_to, msg::AwardState::ASSIGNED,
                        Infeasibility::none, sim});
  out.awards.push_back({id, offer.round, offer.auctioneer, config_.self.str(), msg::AwardState::ASSIGNED,
                        Infeasibility::none, sim});
  KnownRequest& moved = requests_.at(give_up);
  moved.robot = offer.give_up_to;
  moved.award_round = std::max(moved.award_round, offer.give_up_round);
  moved.last_round = std::max(moved.last_round, offer.give_up_round);
  known->second.resolution = Resolution::assigned;
  known->second.robot = config_.self.str();
  command_body(sim, out);
  reply(true);
}

void AgentCore::release_reservation(RequestId id, const std::string& why, Millis sim, Outbox& out) {
  const auto reservation = reserved_.find(id);
  if (reservation == reserved_.end()) return;
  released_reservations_[id] = held_from_.at(id).round;
  reserved_.erase(reservation);
  held_from_.erase(id);
  execution_.cancel(sim, id);  // never picked up: its pickup waits for the hand-over
  out.notes.push_back("reservation of request " + std::to_string(id) + " let go: " + why);
  resume_gated_arrival(sim, out);
  command_body(sim, out);
}

void AgentCore::resume_gated_arrival(Millis sim, Outbox& out) {
  if (!gated_ || execution_.pickup_held(gated_->leg.serves_request)) return;
  const GatedArrival arrival = *gated_;
  gated_.reset();
  const auto& plan = execution_.plan();
  if (!plan.empty() && same_segment(plan.front(), arrival.leg)) arrive(arrival.leg, arrival.arrived, arrival.energy_j, sim, out);
}

bool AgentCore::take_offer(const KnownRequest& known, const std::string& auctioneer, Millis sim, Outbox& out) {
  // The plan may have changed since the bid (another auction won meanwhile): bid again on the
  // plan as it is now, and take the request only if it still fits.
  const Bid fresh = own_bid(sim, known.request);
  if (!fresh.feasible()) return false;
  execution_.assign(sim, known.request, fresh);
  held_from_[known.request.id] = {auctioneer, known.last_round};
  command_body(sim, out);
  return true;
}

std::size_t AgentCore::rank(RequestId id, const std::string& auctioneer) const {
  const auto order = auctioneer_succession(id, fleet_);
  for (std::size_t i = 0; i < order.size(); ++i)
    if (order[i].str() == auctioneer) return i;
  return order.size();
}

void AgentCore::accept(RequestId id, const RobotId& robot, Millis sim, Outbox& out) {
  const Auction& auction = auctions_.at(id);
  out.notes.push_back("request " + std::to_string(id) + " assigned to " + robot.str() + " in round " +
                      std::to_string(auction.round));
  out.awards.push_back({id, auction.round, config_.self.str(), robot.str(), msg::AwardState::ASSIGNED,
                        Infeasibility::none, sim});
  end_assigned(id, robot);
}

void AgentCore::end_assigned(RequestId id, const RobotId& robot) {
  KnownRequest& known = requests_.at(id);
  known.resolution = Resolution::assigned;
  known.robot = robot.str();
  known.award_round = auctions_.at(id).round;
  known.seen_award = true;
  auctions_.erase(id);
}

void AgentCore::on_offer(const msg::Offer& offer, Millis sim, WallTime wall, Outbox& out) {
  if (offer.robot != config_.self.str()) return;
  if (!offer.holder.empty()) {
    offer_reservation(offer, sim, wall, out);
    return;
  }
  if (offer.give_up_request_id >= 0) {
    offer_swap(offer, sim, wall, out);
    return;
  }
  const auto it = requests_.find(offer.request_id);
  if (it == requests_.end()) return;  // never bid on it: the auctioneer's reply window runs out
  KnownRequest& known = it->second;
  const std::string what = "offer of request " + std::to_string(offer.request_id) + " round " +
                           std::to_string(offer.round) + " from " + offer.auctioneer;
  if (known.resolution != Resolution::open) {
    out.notes.push_back(what + " ignored: already resolved");
    return;
  }
  if (known.seen_round && offer.round < known.last_round) {  // a later round is on: this one is over
    out.notes.push_back(what + ": declined, round " + std::to_string(known.last_round) + " is on");
    out.replies.push_back({offer.request_id, offer.round, config_.self.str(), false, offer.auctioneer});
    return;
  }
  known.last_round = offer.round;
  known.seen_round = true;
  // An accepting winner writes the award itself, a message hop sooner than its auctioneer could
  // (the reply still tells the auctioneer, which closes its auction). If the auctioneer had
  // moved on (a slow winner, a new round), the later round's outcome supersedes this one
  // everywhere: awards are applied in round order, and this robot lets the request go when it
  // hears a later round given to another robot, or rejected (docs/protocol.md).
  const bool accepted = take_offer(known, offer.auctioneer, sim, out);
  out.notes.push_back(what + (accepted ? ": accepted" : ": declined"));
  if (accepted)
    out.awards.push_back({offer.request_id, offer.round, offer.auctioneer, config_.self.str(), msg::AwardState::ASSIGNED,
                          Infeasibility::none, sim});
  out.replies.push_back({offer.request_id, offer.round, config_.self.str(), accepted, offer.auctioneer});
}

void AgentCore::on_award(const msg::Award& award, Millis sim, WallTime wall, Outbox& out) {
  const auto it = requests_.find(award.request_id);
  if (it == requests_.end()) return;
  KnownRequest& known = it->second;
  // No robot of the fleet would write this: an award to a robot the fleet lacks, or whose class
  // does not serve the type (no such robot bids), would make the holder let go of a request
  // nobody then serves. Dropped, with one line.
  if (award.state == msg::AwardState::ASSIGNED) {
    const auto robot = RobotId::parse(award.robot);
    if (!robot || !fleet_.contains(*robot) || !fleet_.robot_class(robot->cls).serves(known.request.type)) {
      out.notes.push_back("award of request " + std::to_string(award.request_id) + " to " + award.robot +
                          ", which cannot serve it: ignored");
      return;
    }
  }
  // An older round's outcome that arrives after a later one's (a winner that accepted late)
  // changes nothing: the later round superseded it.
  if (known.seen_award && award.round < known.award_round) return;
  known.award_round = award.round;
  known.seen_award = true;
  known.last_round = std::max(known.last_round, award.round);
  known.seen_round = true;
  settle_reservation(award, known, sim, out);
  // Our own auction ends when its round (or a later one) is settled, by us or by its winner.
  const auto settles_ours = [&] {
    const auto a = auctions_.find(award.request_id);
    if (a != auctions_.end() && a->second.round <= award.round) end_auction(award.request_id, sim, wall, out);
  };
  switch (award.state) {
    case msg::AwardState::ASSIGNED: {
      // Two auctioneers may have raced when views of liveness differed for a moment: the one
      // earlier in algorithm 2's order wins, and a robot holding the request from the other
      // lets it go (unless already on board, when the other robot's award is the stale one).
      // A later round given to another robot supersedes ours: the fleet took us for failed
      // (our presence lapsed) and auctioned it again.
      const auto held = held_from_.find(award.request_id);
      if (award.robot != config_.self.str() && held != held_from_.end() &&
          (award.round > held->second.round ||
           (award.round == held->second.round &&
            rank(award.request_id, award.auctioneer) < rank(award.request_id, held->second.auctioneer))) &&
          execution_.cancel(sim, award.request_id)) {
        held_from_.erase(held);
        out.notes.push_back("request " + std::to_string(award.request_id) + " went to " + award.robot + " in round " +
                            std::to_string(award.round) + ": let go");
        command_body(sim, out);
      }
      if (known.resolution != Resolution::delivered) known.resolution = Resolution::assigned;  // not a stale award
      known.robot = award.robot;
      settles_ours();  // its winner wrote it, or a take-over raced ours
      break;
    }
    case msg::AwardState::REJECTED: {
      // A later round found no robot: one that accepted an earlier round's offer too late lets go.
      const auto held = held_from_.find(award.request_id);
      if (held != held_from_.end() && award.round > held->second.round && execution_.cancel(sim, award.request_id)) {
        held_from_.erase(held);
        out.notes.push_back("request " + std::to_string(award.request_id) + " rejected in round " +
                            std::to_string(award.round) + ": let go");
        command_body(sim, out);
      }
      known.resolution = Resolution::rejected;
      settles_ours();
      break;
    }
  }
}

void AgentCore::settle_reservation(const msg::Award& award, const KnownRequest& known, Millis sim, Outbox& out) {
  const RequestId id = award.request_id;
  const std::string outcome = "request " + std::to_string(id) + " round " + std::to_string(award.round);
  const bool to_us = award.state == msg::AwardState::ASSIGNED && award.robot == config_.self.str();
  if (const auto reservation = reserved_.find(id);
      reservation != reserved_.end() && award.round >= held_from_.at(id).round) {
    // Its holder handed it over (or a hand-over to another robot, or a re-auction, settled it).
    if (!to_us) {
      release_reservation(id, outcome + " settled elsewhere", sim, out);
      return;
    }
    out.notes.push_back(outcome + ": handed over by " + reservation->second.holder.str());
    held_from_[id] = {award.auctioneer, award.round};
    execution_.hold_pickup(id, false);
    reserved_.erase(reservation);
    resume_gated_arrival(sim, out);
    command_body(sim, out);
    return;
  }
  const auto released = released_reservations_.find(id);
  if (released == released_reservations_.end() || !to_us || award.round < released->second) return;
  // Handed over after the reservation was let go: take it after all, or hand it back.
  released_reservations_.erase(released);
  const Bid fresh = own_bid(sim, known.request);
  if (!fresh.feasible()) {
    out.notes.push_back(outcome + ": handed over late, no longer fits: dropped");
    publish_dropped(id, sim, out);
    return;
  }
  execution_.assign(sim, known.request, fresh);
  held_from_[id] = {award.auctioneer, award.round};
  out.notes.push_back(outcome + ": handed over late, taken");
  command_body(sim, out);
}

void AgentCore::on_reply(const msg::AwardReply& reply, Millis sim, WallTime wall, Outbox& out) {
  const auto it = auctions_.find(reply.request_id);
  if (it == auctions_.end()) return;
  const auto robot = RobotId::parse(reply.robot);
  if (!robot) return;
  Auction& auction = it->second;
  if (auction.for_request) {  // a hand-over auction: only its taker's answer to the reservation counts
    if (auction.offered_to == robot && reply.round == auction.round)
      on_reservation_reply(reply.request_id, reply.accepted, sim, wall, out);
    return;
  }
  if (auction.move && auction.offered_to == robot && reply.round == auction.round && !reply.accepted) {
    // The holder kept its request (picked up meanwhile, or the new one no longer fits): the
    // taker lets its reservation go, and the request is settled on its bids.
    const Move move = *auction.move;
    withdraw(move.give_up, move.give_up_round, *move.taker, move.holder, sim, wall, out);
    abandon_move(reply.request_id, move.holder.str() + " kept request " + std::to_string(move.give_up), sim, wall, out);
    return;
  }
  if (reply.accepted && auction.offered_to == robot && reply.round == auction.round) {
    end_assigned(reply.request_id, *robot);  // the winner accepted this round's offer and wrote the award
  } else if (reply.accepted && (auction.offered_to == robot || !auction.offered_to)) {
    // Telling a new auctioneer the request is its already (or an older round's acceptance):
    // the auctioneer writes the award.
    accept(reply.request_id, *robot, sim, out);
  } else if (!reply.accepted && auction.offered_to == robot && reply.round == auction.round) {
    auction.declined.insert(*robot);
    open_auction(reply.request_id, sim, wall, out);
  }
}

void AgentCore::on_cancel(const msg::RequestCancel& cancel, Millis sim, WallTime wall, Outbox& out) {
  const auto it = requests_.find(cancel.id);
  if (it != requests_.end()) it->second.resolution = Resolution::cancelled;
  end_auction(cancel.id, sim, wall, out);
  reserved_.erase(cancel.id);
  released_reservations_.erase(cancel.id);
  if (execution_.cancel(sim, cancel.id)) {
    resume_gated_arrival(sim, out);
    command_body(sim, out);
  }
}

bool AgentCore::drop(RequestId id, Millis sim, Outbox& out) {
  // A reservation is not yet this robot's to hand back: its holder may be handing it over.
  if (reserved_.contains(id) || !execution_.cancel(sim, id)) return false;
  publish_dropped(id, sim, out);
  command_body(sim, out);
  return true;
}

void AgentCore::publish_dropped(RequestId id, Millis sim, Outbox& out) {
  publish_events({{ExecutionEvent::Kind::dropped, sim, id, execution_.location(), execution_.energy_j(),
                   execution_.load_kg(), 0}},
                 out);
}

void AgentCore::on_task_event(const msg::TaskEvent& event, Millis sim, WallTime wall, Outbox& out) {
  const auto it = requests_.find(event.request_id);
  if (it == requests_.end()) return;
  if (event.kind == TaskEventKind::picked_up) {
    it->second.picked_up = true;
    // The robot the fleet's latest award names has it on board (both sides of a partition gave
    // it out): not ours any more.
    if (event.robot != config_.self.str() && it->second.robot == event.robot) {
      set_aside_.erase(event.request_id);
      if (const auto held = held_from_.find(event.request_id);
          held != held_from_.end() && execution_.cancel(sim, event.request_id)) {
        held_from_.erase(held);
        out.notes.push_back("request " + std::to_string(event.request_id) + " picked up by " + event.robot +
                            ": let go");
        command_body(sim, out);
      }
    }
  }
  if (event.kind == TaskEventKind::delivered) it->second.resolution = Resolution::delivered;
  if (event.kind != TaskEventKind::dropped) return;
  const bool own = event.robot == config_.self.str();  // already reopened when we dropped it
  if (!own && (it->second.resolution != Resolution::assigned || it->second.robot != event.robot)) return;
  it->second.resolution = Resolution::open;
  it->second.robot.clear();
  // Its holder let it go while we were arranging its hand-over: the move is off, and it is
  // auctioned as any dropped request.
  if (auctions_.contains(event.request_id) && auctions_.at(event.request_id).for_request)
    end_auction(event.request_id, sim, wall, out);
  if (discovered_ && responsible_for(event.request_id) && !auctions_.contains(event.request_id))
    open_auction(event.request_id, sim, wall, out);
}

void AgentCore::on_peer(RobotId robot, bool alive, Millis sim, WallTime wall, Outbox& out) {
  if (robot == config_.self || !fleet_.contains(robot)) return;
  // The view's changes after start-up are logged: a fleet whose robots do not all see each other
  // holds README command 1 at its start (seen once: 48 of 80 robots seeing all for 300 s).
  const auto view = [&] { return std::to_string(alive_.size()) + " of " + std::to_string(fleet_.robot_count()); };
  const bool had_quorum = has_quorum();
  if (alive) {
    lost_.erase(robot);
    if (alive_.insert(robot).second) {
      view_grew_wall_ = wall;
      if (discovered_) out.notes.push_back("peer " + robot.str() + " back: sees " + view());
    }
    if (!discovered_ && alive_.size() == fleet_.robot_count()) {
      discovered_ = true;
      out.notes.push_back("sees the whole fleet: " + view());
    }
    if (!had_quorum && has_quorum()) {
      quorum_back_wall_ = wall;
      if (discovered_) out.notes.push_back("quorum back: sees " + view());
    }
    return;
  }
  if (alive_.erase(robot)) {
    lost_.insert(robot);
    out.notes.push_back("peer " + robot.str() + " gone: sees " + view());
  }
  if (had_quorum && !has_quorum()) {
    out.notes.push_back("quorum lost: sees " + view() + "; takes no work and starts no pickup until it sees a majority");
    quorum_back_wall_.reset();
    set_aside_unpicked(sim, out);
  }
  // What it held and had not picked up goes back to the fleet (the responsible auctioneer among
  // the living opens it below, in a new round); what it had on board is lost with it.
  if (has_quorum()) reopen_requests_of_lost(sim, wall, out);
  // Auctions waiting on it: stop waiting; an offer to it is as good as declined. A hand-over
  // from it, or to it, is given up (what it held goes back to the fleet above).
  std::vector<RequestId> to_close, to_reopen, hand_overs_off;
  for (const auto& [id, auction] : auctions_) {
    if (auction.for_request && (auction.holder == robot || auction.offered_to == robot)) hand_overs_off.push_back(id);
    else if (auction.offered_to == robot) to_reopen.push_back(id);
    else if (!auction.offered_to && !waiting_on_hand_over(auction) && all_bids_in(auction)) to_close.push_back(id);
  }
  for (RequestId id : hand_overs_off) {
    if (!auctions_.contains(id)) continue;
    if (auctions_.at(id).offered_to) {
      on_reservation_reply(id, false, sim, wall, out);
      continue;
    }
    const RequestId for_request = *auctions_.at(id).for_request;
    auctions_.erase(id);
    if (auctions_.contains(for_request)) abandon_move(for_request, robot.str() + " is gone", sim, wall, out);
  }
  for (RequestId id : to_reopen)
    if (auctions_.contains(id)) open_auction(id, sim, wall, out);
  for (RequestId id : to_close)
    if (auctions_.contains(id) && !auctions_.at(id).offered_to) end_stage(id, sim, wall, out);
  if (discovered_ && has_quorum()) take_over_orphans(sim, wall, out);
}

void AgentCore::reopen_requests_of_lost(Millis sim, WallTime wall, Outbox& out) {
  for (auto& [id, known] : requests_) {
    if (known.resolution != Resolution::assigned || known.picked_up) continue;
    const auto holder = RobotId::parse(known.robot);
    if (!holder || !lost_.contains(*holder)) continue;
    known.resolution = Resolution::open;
    known.robot.clear();
    out.notes.push_back("request " + std::to_string(id) + " of " + holder->str() + ", gone: auctioned again");
  }
  if (discovered_) take_over_orphans(sim, wall, out);
}

void AgentCore::set_aside_unpicked(Millis sim, Outbox& out) {
  std::vector<RequestId> unpicked;
  for (const auto& [id, held] : held_from_)
    if (!reserved_.contains(id)) unpicked.push_back(id);
  bool changed = false;
  for (RequestId id : unpicked) {
    if (!execution_.cancel(sim, id)) continue;  // on board: delivered as planned
    changed = true;
    set_aside_[id] = held_from_.at(id);
    held_from_.erase(id);
    out.notes.push_back("request " + std::to_string(id) + " set aside until a majority is seen again");
  }
  if (changed) command_body(sim, out);
}

void AgentCore::settle_quorum_back(Millis sim, WallTime wall, Outbox& out) {
  quorum_back_wall_.reset();
  const auto aside = std::exchange(set_aside_, {});
  for (const auto& [id, held] : aside) {
    const auto it = requests_.find(id);
    if (it == requests_.end()) continue;
    const KnownRequest& known = it->second;
    const bool another = !known.robot.empty() && known.robot != config_.self.str();
    // The other side gave it to another robot in a later round while we were cut off: theirs.
    if (another && known.award_round > held.round) {
      out.notes.push_back("request " + std::to_string(id) + " set aside went to " + known.robot + " meanwhile: let go");
      continue;
    }
    if (known.resolution != Resolution::assigned && known.resolution != Resolution::open) continue;  // settled
    const Bid bid = own_bid(sim, known.request);
    if (!another && bid.feasible()) {
      execution_.assign(sim, known.request, bid);
      held_from_[id] = held;
      out.notes.push_back("request " + std::to_string(id) + " taken back into the plan");
      continue;
    }
    // It no longer fits (or whose it is is unclear): let go (DROPPED), and the fleet auctions it again.
    out.notes.push_back("request " + std::to_string(id) + " set aside no longer fits: let go");
    publish_dropped(id, sim, out);
  }
  reopen_requests_of_lost(sim, wall, out);
  command_body(sim, out);
}

void AgentCore::take_over_orphans(Millis sim, WallTime wall, Outbox& out) {
  for (auto& [id, known] : requests_) {
    if (known.resolution != Resolution::open || auctions_.contains(id)) continue;
    if (responsible_for(id)) open_auction(id, sim, wall, out);
  }
}

Bid AgentCore::own_bid(Millis sim, const ServiceRequest& request) const {
  if (takes_work()) return execution_.bid(sim, request);
  Bid none;
  none.robot = config_.self;
  none.status = Infeasibility::type;  // the least reason: never the one a rejection names
  return none;
}

void AgentCore::watch_battery(const msg::WorldRobot& body, Millis sim, Outbox& out) {
  // A body at 0 J on a dock's slot starts charging within a step of the world: flat is an empty
  // battery for longer than that, away from a charge.
  constexpr double kFlatJ = 1.0;
  constexpr Millis kFlatAfter = 30000;
  const bool empty = body.energy_j <= kFlatJ && !body.charging;
  if (!empty) {
    flat_since_.reset();
    if (flat_) {
      flat_ = false;
      out.notes.push_back("battery holds energy again: bidding again");
      published_version_ = ~std::uint64_t{0};  // the state says so at once
    }
    return;
  }
  if (!flat_since_) flat_since_ = body.time_ms;
  if (flat_ || body.time_ms - *flat_since_ < kFlatAfter) return;
  flat_ = true;
  char where[96];
  std::snprintf(where, sizeof where, "flat: the battery is empty at (%.1f, %.1f), away from a charge", body.x, body.y);
  report_failed(where, sim, body.energy_j, out);
}

void AgentCore::report_failed(const std::string& why, Millis sim, double energy_j, Outbox& out) {
  std::vector<RequestId> unstarted;
  std::size_t on_board = 0;
  for (const ScheduledRequest& e : execution_.srl()) {
    if (e.picked_up) ++on_board;
    else unstarted.push_back(e.request.id);
  }
  out.notes.push_back(why + "; reported failed with " + std::to_string(on_board) + " request(s) on board, handing back " +
                      std::to_string(unstarted.size()) + " not picked up");
  for (RequestId id : unstarted) drop(id, sim, out);
  out.events.push_back({config_.self.str(), ++event_sequence_, TaskEventKind::robot_failed, -1, sim,
                        map_.distances().name(execution_.location()), energy_j, execution_.load_kg(), 0});
  published_version_ = ~std::uint64_t{0};  // the state says so at once
}

void AgentCore::watch_progress(const msg::WorldRobot& body, Millis sim, Outbox& out) {
  const bool driving = commanded_ && commanded_->kind != Segment::Kind::wait && !body.command_done && !body.charging &&
                       body.command_id == command_id_;
  const auto moved = [&] {
    return !progress_at_ || std::hypot(body.x - progress_at_->first, body.y - progress_at_->second) >=
                                config_.blocked_distance_m;
  };
  const auto restart = [&] {
    progress_at_ = {body.x, body.y};
    progress_since_ = body.time_ms;
  };
  const bool was_blocked = blocked_;
  if (moved()) {
    restart();
    blocked_ = false;
  } else if (!driving) {
    // Standing still with nothing to drive is no sign of a jam. A blocked robot left with
    // nothing to drive (what it handed back was all it had) tries again after a while.
    if (!blocked_ || body.time_ms - progress_since_ >= config_.blocked_after_ms) {
      restart();
      blocked_ = false;
    }
  }
  if (was_blocked && !blocked_) {
    out.notes.push_back("no longer blocked: bidding again");
    if (stuck_) published_version_ = ~std::uint64_t{0};  // no longer failed either
    stuck_ = false;
  }
  if (blocked_ && driving && !stuck_ && body.time_ms - blocked_since_ >= config_.stuck_failed_after_ms) {
    stuck_ = true;
    report_failed("stuck: blocked for " + std::to_string(config_.stuck_failed_after_ms / 60000) + " min of driving", sim,
                  body.energy_j, out);
  }
  if (!driving || blocked_ || body.time_ms - progress_since_ < config_.blocked_after_ms) return;
  blocked_ = true;
  blocked_since_ = body.time_ms;
  progress_since_ = body.time_ms;  // from here, "after a while" above
  std::vector<RequestId> unstarted;
  for (const ScheduledRequest& e : execution_.srl())
    if (!e.picked_up) unstarted.push_back(e.request.id);
  char distance[16];
  std::snprintf(distance, sizeof distance, "%.1f", config_.blocked_distance_m);
  out.notes.push_back(std::string("blocked: moved less than ") + distance + " m in " +
                      std::to_string(config_.blocked_after_ms / 1000) + " s of driving; handing back " +
                      std::to_string(unstarted.size()) + " request(s) not picked up");
  for (RequestId id : unstarted) drop(id, sim, out);
}

void AgentCore::monitor(const msg::WorldRobot& body, Millis sim, Outbox& out) {
  if (last_report_sim_) report_gap_ = std::max(sim - *last_report_sim_, report_gap_ - report_gap_ / 8);
  last_report_sim_ = sim;
  if (!commanded_ || commanded_->kind == Segment::Kind::wait || body.command_id != command_id_ || body.command_done)
    return;
  const auto& plan = execution_.plan();
  if (plan.empty() || !same_segment(plan.front(), *commanded_)) return;
  const Segment front = plan.front();  // a copy: delay_front rebuilds the plan
  const RobotClass& cls = planner_->robot_class();
  // The rest of a leg at the expected pace over the straight line to its end (a lower bound on
  // the way left: a body in a jam gets no nearer while the time runs), plus a second to arrive.
  // A charge's end is only known to be later once it is overdue.
  Millis predicted = sim + 1000;
  if (front.kind == Segment::Kind::travel) {
    const Eigen::Vector2d goal = map_.location(front.to).position;
    const double left_m = std::hypot(goal.x() - body.x, goal.y() - body.y);
    predicted += seconds_to_millis(left_m / (cls.speed_mps * planner_->options().travel.expected.pace));
  }
  const Millis delay = predicted - front.end;
  const bool retimed = delay >= config_.retime_step_ms && execution_.delay_front(sim, predicted);
  const Millis margin = planner_->options().hard_deadline_margin;
  const auto quickest = [&](const ServiceRequest& r) { return quickest_delivery(fleet_, map_.distances(), r); };
  // Late at the expected times once re-timed; and late at the bound, when the next report would
  // come too late to release it (at x20 a body reports every 15-20 simulated seconds: a leg
  // that fell behind between two reports was found late only once no robot could make it).
  const std::vector<RequestId> late = retimed ? execution_.late_hard_requests(sim) : std::vector<RequestId>{};
  const std::vector<RequestId> late_at_bound = execution_.late_hard_requests(sim, true);
  const auto named = [](const std::vector<RequestId>& ids, RequestId id) {
    return std::find(ids.begin(), ids.end(), id) != ids.end();
  };
  std::vector<std::pair<ServiceRequest, const char*>> released;
  for (const ScheduledRequest& e : execution_.srl()) {
    const ServiceRequest& r = e.request;
    const bool last_chance = sim + report_gap_ + quickest(r) > r.deadline - margin;
    if (named(late, r.id))
      released.emplace_back(r, "");
    else if (last_chance && named(late_at_bound, r.id))
      released.emplace_back(r, " at the bound, and the next report may come too late to release it");
  }
  for (const auto& [r, why] : released) {
    const RequestId id = r.id;
    // Released only while a robot at the pickup now could still make it; else this one keeps
    // it and delivers it late, which beats not at all.
    if (sim + quickest(r) > r.deadline - margin) continue;
    char line[300];
    std::snprintf(line, sizeof line,
                  "predicted late: the leg to %s now ends at t=%.1f, past what hard request %lld (deadline t=%.1f) "
                  "allows%s; releasing it",
                  map_.distances().name(front.to).c_str(), millis_to_seconds(predicted), static_cast<long long>(id),
                  millis_to_seconds(r.deadline), why);
    out.notes.push_back(line);
    drop(id, sim, out);
  }
  // A leg fallen behind puts a hard deadline of the plan at risk: it goes on with the right of way.
  const auto& now_plan = execution_.plan();
  if (config_.urgent_legs && !commanded_urgent_ && front.kind == Segment::Kind::travel && commanded_ &&
      !now_plan.empty() && same_segment(now_plan.front(), *commanded_) && execution_.hard_deadline_at_risk(sim)) {
    out.notes.push_back("a hard deadline at risk: the leg to " + map_.distances().name(front.to) + " goes on urgent");
    command_body(sim, out, true);
  }
}

void AgentCore::on_body(const msg::WorldRobot& body, Millis sim, Outbox& out) {
  body_x_ = body.x;
  body_y_ = body.y;
  body_yaw_ = body.yaw;
  if (config_.driven_by_body) watch_battery(body, sim, out);
  if (config_.driven_by_body) watch_progress(body, sim, out);
  if (config_.driven_by_body && config_.monitor_execution) monitor(body, sim, out);
  if (config_.driven_by_body && body.command_id == command_id_ && body.command_done && !body.charging &&
      execution_.observe_idle_battery(sim, body.energy_j)) {
    command_body(sim, out);  // gone below the idle threshold: to the dock
    return;
  }
  if (config_.driven_by_body && body.command_id == command_id_ && body.command_done && !body.charging &&
      body.speed_mps < kAtRestMps && execution_.plan().empty() && execution_.srl().empty()) {
    // Parked off a way by the world while idle (seen: a CL3 parked 20 m along the floor from
    // GeneralWard1, in GeneralWard2, bid and was awarded from GeneralWard1 and "drove" the 17 m
    // between them in 8 s): plan and bid from the named place nearest where the body stands.
    const Eigen::Vector2d at(body.x, body.y);
    const LocationId was = execution_.location();
    // The search runs once per place the body rests at, not at every report from there.
    const bool moved = !place_checked_at_ || (at - *place_checked_at_).norm() > 0.1;
    if (moved && (at - map_.location(was).position).norm() > kOffPlaceM) {
      place_checked_at_ = at;
      const auto nearest = map_.nearest_along_floor(at);
      if (nearest && execution_.observe_idle_place(sim, nearest->id, nearest->meters)) {
        char line[160];
        std::snprintf(line, sizeof line, "parked off %s: free at %s, %.1f m from it",
                      map_.distances().name(was).c_str(), map_.distances().name(nearest->id).c_str(),
                      nearest->meters);
        out.notes.push_back(line);
        command_body(sim, out);
        return;
      }
    }
  } else {
    place_checked_at_.reset();  // busy or moving: where it rests next is checked anew
  }
  if (!config_.driven_by_body || body.command_id != command_id_ || !body.command_done || !commanded_) return;
  if (commanded_->kind == Segment::Kind::wait) return;
  const Segment done = *commanded_;
  commanded_.reset();  // a command is completed once
  if (execution_.plan().empty() || !same_segment(execution_.plan().front(), done)) return;
  if (done.serves == StopKind::pickup && execution_.pickup_held(done.serves_request)) {
    gated_ = GatedArrival{done, body.time_ms, body.energy_j};
    out.notes.push_back("at the pickup of request " + std::to_string(done.serves_request) +
                        ", held for its hand-over");
    return;
  }
  arrive(done, body.time_ms, body.energy_j, body.time_ms, out);
  command_body(sim, out);
}

void AgentCore::arrive(const Segment& done, Millis arrived, double energy_j, Millis now, Outbox& out) {
  std::optional<LegObservation> driven;
  if (done.kind == Segment::Kind::travel) driven = record_leg(done, arrived, energy_j, out);
  publish_events(execution_.complete_front(std::max(now, arrived), energy_j), out);
  if (driven) {
    learn_energy(out.legs.back().model_j, out.legs.back().used_j, arrived, out);
    // A leg to a dock ends when a charging slot is free: its wait is the dock's, not travel.
    if (!map_.distances().is_dock(done.to)) learn(*driven, arrived, out);
  }
}

LegObservation AgentCore::record_leg(const Segment& leg, Millis arrived, double energy_j, Outbox& out) {
  const RobotClass& cls = planner_->robot_class();
  const DistanceTable& places = map_.distances();
  const double meters = places.meters(leg.from, leg.to);
  // From when the plan let it leave (the body was told then) to the body's report.
  const Millis actual = arrived - leg.begin;
  // Eq. 3 as the paper has it (no floor factor), and what the battery lost: the leg began with the
  // battery the body reported at its previous arrival (the plan is re-based on it then), or full
  // after a charge.
  const double model_j = EnergyModel(fleet_.energy).travel_energy(cls, meters, leg.load_kg);
  const double used_j = leg.energy_begin_j - energy_j;
  msg::LegRecord record{config_.self.str(), ++leg_sequence_, places.name(leg.from), places.name(leg.to), meters,
                        cls.speed_mps, leg.end - leg.begin, actual, arrived, model_j, used_j};
  char line[200];
  std::snprintf(line, sizeof line, "leg %s -> %s %.1f m: planned %.1f s, drove %.1f s (d/v %.1f s); %.0f J (eq. 3: %.0f J)",
                record.from.c_str(), record.to.c_str(), meters, millis_to_seconds(record.planned_ms),
                millis_to_seconds(actual), meters / cls.speed_mps, record.used_j, model_j);
  out.notes.push_back(line);
  out.legs.push_back(record);
  return {meters / cls.speed_mps, millis_to_seconds(actual), places.is_dock(leg.from)};
}

void AgentCore::on_leg(const msg::LegRecord& leg, Millis sim, Outbox& out) {
  const auto robot = RobotId::parse(leg.robot);
  if (!robot || *robot == config_.self || robot->cls != config_.self.cls || !(leg.speed_mps > 0)) return;
  const LocationId from = map_.distances().find(leg.from), to = map_.distances().find(leg.to);
  if (from == kNoLocation || to == kNoLocation) return;
  learn_energy(leg.model_j, leg.used_j, sim, out);
  if (map_.distances().is_dock(to)) return;  // as in on_body
  learn({leg.meters / leg.speed_mps, millis_to_seconds(leg.actual_ms), map_.distances().is_dock(from)}, sim, out);
}

void AgentCore::learn(const LegObservation& leg, Millis sim, Outbox& out) {
  if (!config_.learn_travel || !travel_.add(leg)) return;
  const TravelModel& learned = travel_.model();
  const RobotClass& cls = planner_->robot_class();
  if (plans_alike(learned, planner_->options().travel, cls.speed_mps)) return;
  PlanningOptions options = planner_->options();
  options.travel = learned;
  replan_with(options, sim, out);
  char line[200];
  std::snprintf(line, sizeof line,
                "travel model from %zu legs: expected %.2f s + d / (%.3f v) (+%.1f s from a dock), bound %.2f s "
                "+ d / (%.3f v) (+%.1f s)",
                travel_.legs(), learned.expected.fixed_s, learned.expected.pace, learned.expected.dock_exit_s,
                learned.bound.fixed_s, learned.bound.pace, learned.bound.dock_exit_s);
  out.notes.push_back(line);
}

void AgentCore::learn_energy(double model_j, double used_j, Millis sim, Outbox& out) {
  if (!config_.learn_travel || !floor_energy_.add(model_j, used_j)) return;
  const double learned = floor_energy_.factor();
  if (std::abs(learned - energy_.floor_factor()) <= 0.03 * energy_.floor_factor()) return;
  energy_ = EnergyModel(fleet_.energy, learned);  // the next planner's tables, and the execution's own sums
  replan_with(planner_->options(), sim, out);
  char line[120];
  std::snprintf(line, sizeof line, "energy factor from %zu legs: %.3f x eq. 3", floor_energy_.legs(), learned);
  out.notes.push_back(line);
}

void AgentCore::replan_with(PlanningOptions options, Millis sim, Outbox& out) {
  auto next = std::make_unique<RobotPlanner>(planner_->robot_class(), planner_->efficiency(), planner_->map(), energy_,
                                             options);
  execution_.use_planner(sim, *next);  // before the old planner goes
  planner_ = std::move(next);
  command_body(sim, out);
}

void AgentCore::tick(Millis sim, WallTime wall, Outbox& out) {
  if (!view_grew_wall_) view_grew_wall_ = wall;
  if (!discovered_ && wall - *view_grew_wall_ >= config_.discovery_grace) discovered_ = true;
  if (discovered_ && !took_over_ && has_quorum()) {
    took_over_ = true;
    take_over_orphans(sim, wall, out);
  }
  if (quorum_back_wall_ && has_quorum() && wall - *quorum_back_wall_ >= config_.discovery_grace)
    settle_quorum_back(sim, wall, out);
  publish_events(config_.driven_by_body ? execution_.finish_waits(sim) : execution_.advance_to(sim), out);
  command_body(sim, out);

  std::vector<RequestId> due_close, due_reoffer;
  for (const auto& [id, auction] : auctions_) {
    if (waiting_on_hand_over(auction)) continue;  // its hand-over auction's timers run
    if (!auction.offered_to && wall - auction.opened_wall >= config_.bid_window) due_close.push_back(id);
    if (auction.offered_to && wall - auction.offered_wall >= config_.reply_window) due_reoffer.push_back(id);
  }
  for (RequestId id : due_close) {
    if (!auctions_.contains(id)) continue;
    Auction& auction = auctions_.at(id);
    const auto others = [&](auto&& test) {
      return std::any_of(auction.expected.begin(), auction.expected.end(),
                         [&](const RobotId& r) { return r != config_.self && test(r); });
    };
    const bool none_heard = !others([&](const RobotId& r) { return auction.bids.contains(r); });
    if (none_heard && others([&](const RobotId& r) { return alive_.contains(r); }) &&
        auction.extensions < config_.silent_stage_extensions) {
      ++auction.extensions;
      auction.opened_wall = wall;
      out.notes.push_back("request " + std::to_string(id) + ": no bid yet from the robots asked, another window");
      continue;
    }
    end_stage(id, sim, wall, out);
  }
  // Early bids whose auction never opened here (another robot ran it, or it was settled).
  std::erase_if(early_bids_, [&](const auto& e) { return wall - e.second.first_wall >= 20 * config_.bid_window; });
  for (RequestId id : due_reoffer) {
    if (!auctions_.contains(id)) continue;
    Auction& auction = auctions_.at(id);
    if (auction.for_request) {
      // No word from the taker: withdrawn in case it reserved it late; the move is off. (An
      // unanswered holder is not withdrawn from: it may have handed the request over.)
      withdraw(id, auction.round, *auction.offered_to, *auction.holder, sim, wall, out);
      on_reservation_reply(id, false, sim, wall, out);
      continue;
    }
    auction.declined.insert(*auction.offered_to);
    open_auction(id, sim, wall, out);
  }
  // Reservations nobody settled: the auctioneer arranging them is gone, or its word was lost.
  std::vector<RequestId> stale;
  for (const auto& [id, reservation] : reserved_)
    if (wall - reservation.since >= config_.reservation_window) stale.push_back(id);
  for (RequestId id : stale) release_reservation(id, "no word of its hand-over", sim, out);

  if (!last_state_wall_ || wall - *last_state_wall_ >= config_.state_period ||
      published_version_ != execution_.plan_version())
    publish_state(sim, wall, out);
}

WallTime AgentCore::next_timer(WallTime wall) const {
  WallTime next = last_state_wall_ ? *last_state_wall_ + config_.state_period : wall;
  if (!discovered_ && view_grew_wall_) next = std::min(next, *view_grew_wall_ + config_.discovery_grace);
  for (const auto& [id, auction] : auctions_)
    if (!waiting_on_hand_over(auction))
      next = std::min(next, auction.offered_to ? auction.offered_wall + config_.reply_window
                                               : auction.opened_wall + config_.bid_window);
  for (const auto& [id, reservation] : reserved_) next = std::min(next, reservation.since + config_.reservation_window);
  if (quorum_back_wall_) next = std::min(next, *quorum_back_wall_ + config_.discovery_grace);
  return std::max(next, wall);
}

std::optional<Millis> AgentCore::next_sim_timer() const {
  const auto& plan = execution_.plan();
  if (plan.empty()) return std::nullopt;
  if (config_.driven_by_body && plan.front().kind != Segment::Kind::wait) return std::nullopt;  // the body reports
  return plan.front().end;
}

void AgentCore::publish_events(const std::vector<ExecutionEvent>& events, Outbox& out) {
  for (const ExecutionEvent& e : events) {
    if (e.kind == ExecutionEvent::Kind::dropped) {  // ours to auction again like anyone's
      held_from_.erase(e.request);
      if (const auto it = requests_.find(e.request); it != requests_.end()) {
        it->second.resolution = Resolution::open;
        it->second.robot.clear();
      }
    }
    out.events.push_back({config_.self.str(), ++event_sequence_, e.kind, e.request, e.time,
                          e.location == kNoLocation ? "" : map_.distances().name(e.location), e.energy_j, e.load_kg,
                          e.penalty});
  }
}

void AgentCore::command_body(Millis sim, Outbox& out, bool renew) {
  if (!config_.driven_by_body || gated_) return;  // held at a pickup: it stays where it arrived
  const auto& plan = execution_.plan();
  if (!renew && !plan.empty() && commanded_ && same_segment(plan.front(), *commanded_)) return;
  if (plan.empty() && !commanded_ && command_id_ > 0 && holding_) return;
  msg::MotionCommand command;
  command.robot = config_.self.str();
  command.command_id = ++command_id_;
  command.max_speed_mps = planner_->robot_class().speed_mps;
  command.charge_ms = 0;
  command.load_kg = execution_.load_kg();
  holding_ = plan.empty();
  commanded_urgent_ = false;
  if (plan.empty()) {
    command.goal = msg::MotionGoal::HOLD;
    commanded_.reset();
    // At its waiting place the robot waits on it, named, as to serve: idle (an empty hold) the
    // world parks it off the ways, up to 25 m away, where it no longer waits where it serves best.
    if (execution_.location() == execution_.waiting_place()) {
      const Eigen::Vector2d here = map_.location(execution_.location()).position;
      command.path.push_back({here.x(), here.y()});
    }
  } else {
    const Segment& front = plan.front();
    commanded_ = front;
    if (front.kind == Segment::Kind::travel) {
      command.goal = msg::MotionGoal::FOLLOW;
      for (const Eigen::Vector2d& p : map_.path(front.from, front.to)) command.path.push_back({p.x(), p.y()});
      command.urgent = commanded_urgent_ = config_.urgent_legs && execution_.hard_deadline_at_risk(sim);
    } else if (front.kind == Segment::Kind::charge) {
      // Charging where it stands still names the dock: the body may be parked off its centre,
      // where the world would not know which dock is meant.
      command.goal = msg::MotionGoal::CHARGE;
      command.charge_ms = front.end - front.begin;
      const Eigen::Vector2d dock = map_.location(front.to).position;
      command.path.push_back({dock.x(), dock.y()});
    } else {
      // Waiting to serve here: the place is named, so the world keeps the robot on it (an idle
      // robot, sent an empty hold, may be moved off the ways). A body parked off it drives
      // back onto it first (the plan gave it the time: RobotExecution::off_place).
      const Eigen::Vector2d here = map_.location(front.to).position;
      const bool off_place = body_x_ && body_y_ && (Eigen::Vector2d(*body_x_, *body_y_) - here).norm() > kOffPlaceM;
      command.goal = off_place ? msg::MotionGoal::FOLLOW : msg::MotionGoal::HOLD;
      command.path.push_back({here.x(), here.y()});
    }
  }
  out.motion = std::move(command);
}

void AgentCore::publish_state(Millis sim, WallTime wall, Outbox& out) {
  last_state_wall_ = wall;
  published_version_ = execution_.plan_version();
  msg::RobotState state;
  state.robot = config_.self.str();
  state.time_ms = sim;
  const Eigen::Vector2d at = map_.location(execution_.location()).position;
  state.x = body_x_.value_or(at.x());
  state.y = body_y_.value_or(at.y());
  state.yaw = body_yaw_;
  state.energy_j = execution_.energy_at(sim);
  state.load_kg = execution_.load_kg();
  state.status = flat_ || stuck_ ? RobotStatus::failed : execution_.status();
  state.location = map_.distances().name(execution_.location());
  for (const Stop& s : execution_.planning_view(sim).sequence)
    if (s.kind == StopKind::dropoff) state.srl.push_back(execution_.srl()[s.request].request.id);
  state.plan_version = static_cast<std::uint32_t>(execution_.plan_version());
  state.fleet_seen = static_cast<std::uint32_t>(alive_.size());
  out.state = std::move(state);
}

}  // namespace hmr::agent
