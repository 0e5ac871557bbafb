// The lifecycle rules alone: every transition, and that repeated, late or contradicting fleet
// messages change nothing.
#include "hmr/server/lifecycle.hpp"

#include <gtest/gtest.h>

namespace hmr::server {
namespace {

const RobotId R1{1, 0}, R2{2, 3};

TaskEvent event(TaskEvent::Kind kind, RobotId robot, Millis t, RequestId id = 7) {
  TaskEvent e;
  e.kind = kind;
  e.robot = robot;
  e.request = id;
  e.t = t;
  e.location = "Pharmacy";
  e.energy_j = 3000;
  e.load_kg = 5;
  e.penalty = kind == TaskEvent::Kind::delivered ? 1500 : 0;
  return e;
}

// Applies a transition, failing the test when there is none.
RequestState after(const std::optional<Transition>& t) {
  EXPECT_TRUE(t.has_value());
  return t ? t->next : RequestState{};
}

TEST(ServerLifecycle, StatusNamesRoundTrip) {
  for (const RequestStatus s : kStatuses) EXPECT_EQ(parse_status(to_string(s)), s);
  EXPECT_FALSE(parse_status("done"));
  EXPECT_TRUE(unresolved(RequestStatus::pending));
  EXPECT_TRUE(unresolved(RequestStatus::in_progress));
  EXPECT_FALSE(unresolved(RequestStatus::cancelled));
}

TEST(ServerLifecycle, AwardPickupDeliveryCompletes) {
  RequestState s;
  const auto awarded = lifecycle::award(s, 7, R1, 1000);
  ASSERT_TRUE(awarded);
  EXPECT_EQ(awarded->record.event, "awarded");
  EXPECT_EQ(awarded->record.robot, R1);
  s = awarded->next;
  EXPECT_EQ(s.status, RequestStatus::in_progress);
  EXPECT_EQ(s.awarded, 1000);

  const auto picked = lifecycle::task_event(s, event(TaskEvent::Kind::picked_up, R1, 5000));
  ASSERT_TRUE(picked);
  EXPECT_EQ(picked->record.event, "picked_up");
  EXPECT_EQ(picked->record.location, "Pharmacy");
  EXPECT_EQ(picked->record.energy_j, 3000);
  s = picked->next;
  EXPECT_EQ(s.status, RequestStatus::in_progress);
  EXPECT_EQ(s.picked_up, 5000);

  const auto delivered = lifecycle::task_event(s, event(TaskEvent::Kind::delivered, R1, 9000));
  ASSERT_TRUE(delivered);
  EXPECT_EQ(delivered->record.penalty, 1500);
  s = delivered->next;
  EXPECT_EQ(s.status, RequestStatus::completed);
  EXPECT_EQ(s.delivered, 9000);
  EXPECT_EQ(s.penalty, 1500);
}

TEST(ServerLifecycle, RepeatedEventsChangeNothing) {
  RequestState s = after(lifecycle::award({}, 7, R1, 1000));
  EXPECT_FALSE(lifecycle::award(s, 7, R1, 1000));
  EXPECT_FALSE(lifecycle::award(s, 7, R1, 1200));  // the same robot again: still the first award
  s = after(lifecycle::task_event(s, event(TaskEvent::Kind::picked_up, R1, 5000)));
  EXPECT_FALSE(lifecycle::task_event(s, event(TaskEvent::Kind::picked_up, R1, 5000)));
  s = after(lifecycle::task_event(s, event(TaskEvent::Kind::delivered, R1, 9000)));
  EXPECT_FALSE(lifecycle::task_event(s, event(TaskEvent::Kind::delivered, R1, 9000)));
  EXPECT_FALSE(lifecycle::award(s, 7, R2, 9500));
  EXPECT_FALSE(lifecycle::reject(s, 7, "capacity exceeded", 9500));
  EXPECT_FALSE(lifecycle::task_event(s, event(TaskEvent::Kind::dropped, R1, 9500)));
}

// Two auctioneers raced in round 0 (a live run: R1_0 awarded request 1 to itself at 54.7 s, R1_2
// to itself at 55.4 s; the robots kept R1_0's, the auctioneer earlier in the succession, and the
// server, ordering by time, kept R1_2's: the request stayed in progress for good).
TEST(ServerLifecycle, OfTwoAuctioneersInOneRoundTheEarlierInTheSuccessionWins) {
  const RequestState first = after(lifecycle::award({}, 7, R1, 54700, 0, 1));
  EXPECT_FALSE(lifecycle::award(first, 7, R2, 55400, 0, 3)) << "later, but from a later auctioneer";
  const RequestState other_first = after(lifecycle::award({}, 7, R2, 55400, 0, 3));
  const auto won = lifecycle::award(other_first, 7, R1, 54700, 0, 1);
  ASSERT_TRUE(won) << "heard second and stamped earlier, from the earlier auctioneer";
  EXPECT_EQ(won->next.robot, R1);
  EXPECT_EQ(won->next.award_rank, 1);
  EXPECT_EQ(won->record.event, "reassigned");
  // The winner's events count; a later round supersedes whoever awarded it.
  const RequestState s = after(lifecycle::task_event(won->next, event(TaskEvent::Kind::picked_up, R1, 82000)));
  EXPECT_EQ(s.picked_up, 82000);
  EXPECT_TRUE(lifecycle::award(first, 7, R2, 60000, 1, 5));
  // Without a rank (an award recorded before ranks were kept), times order them as before.
  const RequestState unranked = after(lifecycle::award({}, 7, R2, 55400, 0));
  EXPECT_FALSE(lifecycle::award(unranked, 7, R1, 54700, 0, 1));
}

TEST(ServerLifecycle, EventsFromARobotNotHoldingItAreIgnored) {
  const RequestState s = after(lifecycle::award({}, 7, R1, 1000));
  EXPECT_FALSE(lifecycle::task_event(s, event(TaskEvent::Kind::picked_up, R2, 2000)));
  EXPECT_FALSE(lifecycle::task_event(s, event(TaskEvent::Kind::delivered, R2, 2000)));
  EXPECT_FALSE(lifecycle::task_event(s, event(TaskEvent::Kind::dropped, R2, 2000)));
  EXPECT_FALSE(lifecycle::task_event(s, event(TaskEvent::Kind::charge_start, R1, 2000)));  // not about a request
}

TEST(ServerLifecycle, PickupBeforeItsAwardIsTakenAndTheAwardFillsIn) {
  // Awards and task events travel on different topics: either may come first.
  RequestState s = after(lifecycle::task_event({}, event(TaskEvent::Kind::picked_up, R1, 5000)));
  EXPECT_EQ(s.status, RequestStatus::in_progress);
  EXPECT_EQ(s.robot, R1);
  EXPECT_FALSE(s.awarded);
  const auto award = lifecycle::award(s, 7, R1, 1000);
  ASSERT_TRUE(award);
  EXPECT_EQ(award->record.event, "awarded");
  EXPECT_EQ(award->next.awarded, 1000);
  EXPECT_EQ(award->next.picked_up, 5000);
  EXPECT_FALSE(lifecycle::award(award->next, 7, R1, 1000));
}

TEST(ServerLifecycle, ADeliveryBeforeItsAwardIsCompletedAndTheAwardFillsIn) {
  // A restarted server gets the robots' events and the awards replayed in no fixed order.
  RequestState s = after(lifecycle::task_event({}, event(TaskEvent::Kind::picked_up, R1, 5000)));
  s = after(lifecycle::task_event(s, event(TaskEvent::Kind::delivered, R1, 9000)));
  ASSERT_EQ(s.status, RequestStatus::completed);
  EXPECT_FALSE(lifecycle::award(s, 7, R2, 1000));  // another robot's award changes nothing
  const auto award = lifecycle::award(s, 7, R1, 1000);
  ASSERT_TRUE(award);
  EXPECT_EQ(award->record.event, "awarded");
  EXPECT_EQ(award->next.status, RequestStatus::completed);
  EXPECT_EQ(award->next.awarded, 1000);
  EXPECT_EQ(award->next.delivered, 9000);
  EXPECT_FALSE(lifecycle::award(award->next, 7, R1, 1000));
}

TEST(ServerLifecycle, DropReturnsToPendingAndStaleAwardsAreIgnored) {
  RequestState s = after(lifecycle::award({}, 7, R1, 1000));
  const auto dropped = lifecycle::task_event(s, event(TaskEvent::Kind::dropped, R1, 3000));
  ASSERT_TRUE(dropped);
  EXPECT_EQ(dropped->record.event, "dropped");
  s = dropped->next;
  EXPECT_EQ(s.status, RequestStatus::pending);
  EXPECT_FALSE(s.robot);
  EXPECT_FALSE(s.awarded);
  EXPECT_FALSE(lifecycle::award(s, 7, R2, 2000));  // an auction round from before the drop
  EXPECT_FALSE(lifecycle::reject(s, 7, "capacity exceeded", 2000));
  s = after(lifecycle::award(s, 7, R2, 4000));
  EXPECT_EQ(s.robot, R2);
  EXPECT_EQ(s.awarded, 4000);
}

TEST(ServerLifecycle, AnAwardToAnotherRobotIsAReassignment) {
  const RequestState s = after(lifecycle::award({}, 7, R1, 1000));
  const auto moved = lifecycle::award(s, 7, R2, 6000);
  ASSERT_TRUE(moved);
  EXPECT_EQ(moved->record.event, "reassigned");
  EXPECT_EQ(moved->next.robot, R2);
  EXPECT_EQ(moved->next.awarded, 6000);
  EXPECT_FALSE(lifecycle::award(moved->next, 7, R1, 1000));  // the first award replayed
}

// A winner writes its award itself; one that accepted an offer after its auctioneer had moved
// on to a later round writes an older round's award, heard in any order beside the later one.
TEST(ServerLifecycle, AwardsOfALaterRoundSupersedeEarlierRoundsWhateverTheirTimes) {
  // The later round's award first, the late acceptance of round 0 after it (and later in time).
  const RequestState later = after(lifecycle::award({}, 7, R2, 5000, 1));
  EXPECT_FALSE(lifecycle::award(later, 7, R1, 6000, 0));
  EXPECT_FALSE(lifecycle::reject(later, 7, "capacity exceeded", 6000, 0));
  // The other order: round 0's award stands until round 1's, stamped earlier, moves it on.
  const RequestState early = after(lifecycle::award({}, 7, R1, 6000, 0));
  const auto moved = lifecycle::award(early, 7, R2, 5000, 1);
  ASSERT_TRUE(moved);
  EXPECT_EQ(moved->record.event, "reassigned");
  EXPECT_EQ(moved->next.robot, R2);
  EXPECT_EQ(moved->next.round, 1u);
  // A later round that found nobody (the late winner lets it go) ends it rejected.
  const auto rejected = lifecycle::reject(early, 7, "capacity exceeded", 5000, 1);
  ASSERT_TRUE(rejected);
  EXPECT_EQ(rejected->next.status, RequestStatus::rejected);
}

TEST(ServerLifecycle, RejectionOfAnOpenRequestOnly) {
  const auto rejected = lifecycle::reject({}, 7, "hard deadline missed", 1000);
  ASSERT_TRUE(rejected);
  EXPECT_EQ(rejected->next.status, RequestStatus::rejected);
  EXPECT_EQ(rejected->next.reason, "hard deadline missed");
  EXPECT_EQ(rejected->record.reason, "hard deadline missed");
  EXPECT_FALSE(rejected->record.robot);

  RequestState s = after(lifecycle::award({}, 7, R1, 1000));
  s = after(lifecycle::task_event(s, event(TaskEvent::Kind::picked_up, R1, 2000)));
  EXPECT_FALSE(lifecycle::reject(s, 7, "hard deadline missed", 3000));  // on board: only its robot counts
}

TEST(ServerLifecycle, CancelWhilePendingOrNotPickedUp) {
  const auto pending = lifecycle::cancel({}, 7, 500);
  ASSERT_TRUE(pending.transition);
  EXPECT_EQ(pending.transition->next.status, RequestStatus::cancelled);
  EXPECT_EQ(pending.transition->next.cancelled, 500);
  EXPECT_EQ(pending.transition->record.event, "cancelled");

  RequestState s = after(lifecycle::award({}, 7, R1, 1000));
  const auto awarded = lifecycle::cancel(s, 7, 1500);
  ASSERT_TRUE(awarded.transition);
  EXPECT_EQ(awarded.transition->record.robot, R1);  // the robot that must drop it

  s = after(lifecycle::task_event(s, event(TaskEvent::Kind::picked_up, R1, 2000)));
  const auto picked = lifecycle::cancel(s, 7, 2500);
  EXPECT_FALSE(picked.transition);
  EXPECT_EQ(picked.refusal, "already picked up by R1_0 at 2.000 s");

  s = after(lifecycle::task_event(s, event(TaskEvent::Kind::delivered, R1, 3000)));
  EXPECT_EQ(lifecycle::cancel(s, 7, 3500).refusal, "already completed");
  EXPECT_EQ(lifecycle::cancel(after(lifecycle::reject({}, 7, "x", 1)), 7, 2).refusal, "already rejected");
  EXPECT_EQ(lifecycle::cancel(pending.transition->next, 7, 600).refusal, "already cancelled");
}

TEST(ServerLifecycle, CancelledStaysCancelledExceptForADeliveryAlreadyUnderWay) {
  RequestState s = after(lifecycle::award({}, 7, R1, 1000));
  s = lifecycle::cancel(s, 7, 1500).transition->next;
  EXPECT_FALSE(lifecycle::award(s, 7, R2, 2000));
  EXPECT_FALSE(lifecycle::reject(s, 7, "x", 2000));
  EXPECT_FALSE(lifecycle::task_event(s, event(TaskEvent::Kind::dropped, R1, 2000)));
  EXPECT_FALSE(lifecycle::task_event(s, event(TaskEvent::Kind::picked_up, R2, 1400)));  // not its robot
  // R1 had it on board before the cancel reached it: the pickup is recorded, the status stays...
  s = after(lifecycle::task_event(s, event(TaskEvent::Kind::picked_up, R1, 1400)));
  EXPECT_EQ(s.status, RequestStatus::cancelled);
  EXPECT_EQ(s.picked_up, 1400);
  // ...and the delivery that follows is what happened.
  s = after(lifecycle::task_event(s, event(TaskEvent::Kind::delivered, R1, 4000)));
  EXPECT_EQ(s.status, RequestStatus::completed);
  EXPECT_EQ(s.delivered, 4000);
  EXPECT_EQ(s.cancelled, 1500);
}

}  // namespace
}  // namespace hmr::server
