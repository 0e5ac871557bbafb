// The server core between users and fleet, without HTTP: what reaches the link, what the fleet's
// reports do, restart and replay, the trace file.
#include "hmr/server/request_service.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "hmr/validation.hpp"
#include "server_support.hpp"

namespace hmr::server {
namespace {

using nlohmann::json;
using test::RecordingLink;
using test::TempDir;

struct Core {
  explicit Core(const std::filesystem::path& db, RecordingLink& link, std::filesystem::path trace = {})
      : store(db, test::fleet(), test::map().distances()),
        service(test::fleet(), test::map(), store, link, ServiceOptions{std::move(trace), nullptr}) {}
  RequestStore store;
  RequestService service;
};

TaskEvent event(TaskEvent::Kind kind, RobotId robot, RequestId id, Millis t) {
  TaskEvent e;
  e.kind = kind;
  e.robot = robot;
  e.request = id;
  e.t = t;
  e.location = kind == TaskEvent::Kind::picked_up ? "Pharmacy" : "ICU";
  e.energy_j = 2500;
  e.load_kg = kind == TaskEvent::Kind::picked_up ? 5 : 0;
  e.penalty = 0;
  return e;
}

std::vector<std::string> lines_of(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

const RobotId R1{1, 0}, R2{2, 5};  // both serve good_request()'s T1

// The fleet side of one request's life, as the link would deliver it.
void play_lifecycle(RequestService& s, RequestId id) {
  s.on_awarded(id, R1, 3000);
  s.on_task_event(event(TaskEvent::Kind::picked_up, R1, id, 8000));
  s.on_task_event(event(TaskEvent::Kind::delivered, R1, id, 20000));
}

TEST(ServerService, SubmitStampsTheFleetClockAndPublishesAfterCommit) {
  TempDir dir;
  RecordingLink link;
  Core core(dir / "q.db", link);
  link.time = 12345;
  const StoredRequest r = core.service.submit(test::good_request());
  EXPECT_EQ(r.request.id, 1);
  EXPECT_EQ(r.request.arrival, 12345);
  EXPECT_EQ(r.request.earliest, 12345);  // defaults to the arrival
  EXPECT_EQ(r.state.status, RequestStatus::pending);
  ASSERT_EQ(link.published().size(), 1u);
  EXPECT_EQ(link.published()[0], r.request);
  EXPECT_TRUE(core.store.get(1));
}

TEST(ServerService, AnInvalidRequestIsNeitherStoredNorPublished) {
  TempDir dir;
  RecordingLink link;
  Core core(dir / "q.db", link);
  link.time = 500000;  // after the 400 s deadline
  EXPECT_THROW(core.service.submit(test::good_request()), ValidationError);
  EXPECT_TRUE(link.published().empty());
  EXPECT_EQ(core.store.counts().total(), 0u);
  EXPECT_EQ(core.store.last_seq(), 0);
}

TEST(ServerService, FleetReportsMoveTheRequestAndResolvedOnesAreRetracted) {
  TempDir dir;
  RecordingLink link;
  Core core(dir / "q.db", link);
  core.service.submit(test::good_request());
  EXPECT_TRUE(core.service.on_awarded(1, R1, 3000));
  EXPECT_EQ(core.service.find(1)->state.status, RequestStatus::in_progress);
  EXPECT_TRUE(core.service.on_task_event(event(TaskEvent::Kind::picked_up, R1, 1, 8000)));
  EXPECT_TRUE(link.retracted().empty());
  TaskEvent delivered = event(TaskEvent::Kind::delivered, R1, 1, 420000);
  delivered.penalty = 20000;
  EXPECT_TRUE(core.service.on_task_event(delivered));
  const auto done = core.service.find(1);
  EXPECT_EQ(done->state.status, RequestStatus::completed);
  EXPECT_EQ(done->state.penalty, 20000);
  EXPECT_EQ(link.retracted(), (std::vector<RequestId>{1}));

  core.service.submit(test::good_request());
  EXPECT_TRUE(core.service.on_rejected(2, "hard deadline missed", 4000));
  EXPECT_EQ(core.service.find(2)->state.reason, "hard deadline missed");
  EXPECT_EQ(link.retracted(), (std::vector<RequestId>{1, 2}));

  EXPECT_FALSE(core.service.on_awarded(99, R1, 3000));           // unknown request
  EXPECT_FALSE(core.service.on_awarded(1, RobotId{9, 9}, 3000));  // not a robot of the fleet
}

// Receivers distrust what they receive (issue 14, item 5): an award of a request to a robot
// whose class does not serve its type, which no robot of the fleet would write, changes nothing.
TEST(ServerService, AnAwardToARobotThatCannotServeTheRequestIsIgnored) {
  TempDir dir;
  RecordingLink link;
  Core core(dir / "q.db", link);
  core.service.submit(test::good_request());  // T1: classes CL0-CL2
  EXPECT_FALSE(core.service.on_awarded(1, RobotId{3, 0}, 3000, 7));
  EXPECT_EQ(core.service.find(1)->state.status, RequestStatus::pending);
  EXPECT_FALSE(core.service.find(1)->state.robot);
  EXPECT_TRUE(core.service.on_awarded(1, R1, 3000));
  EXPECT_FALSE(core.service.on_awarded(1, RobotId{3, 0}, 4000, 7)) << "nor does it take it from its robot";
  EXPECT_EQ(core.service.find(1)->state.robot, R1);
}

TEST(ServerService, ADroppedRequestIsOfferedAgain) {
  TempDir dir;
  RecordingLink link;
  Core core(dir / "q.db", link);
  core.service.submit(test::good_request());
  core.service.on_awarded(1, R1, 3000);
  EXPECT_TRUE(core.service.on_task_event(event(TaskEvent::Kind::dropped, R1, 1, 4000)));
  EXPECT_EQ(core.service.find(1)->state.status, RequestStatus::pending);
  EXPECT_EQ(link.published_ids(), (std::vector<RequestId>{1, 1}));
  EXPECT_TRUE(core.service.on_awarded(1, R2, 5000));
  EXPECT_EQ(core.service.find(1)->state.robot, R2);
}

TEST(ServerService, CancelPublishesTheCancelAndRetracts) {
  TempDir dir;
  RecordingLink link;
  Core core(dir / "q.db", link);
  core.service.submit(test::good_request());
  core.service.submit(test::good_request());
  core.service.on_awarded(2, R1, 3000);
  core.service.on_task_event(event(TaskEvent::Kind::picked_up, R1, 2, 8000));
  link.time = 9000;
  const auto ok = core.service.cancel(1);
  EXPECT_EQ(ok.outcome, RequestService::CancelResult::Outcome::cancelled);
  EXPECT_EQ(ok.request->state.status, RequestStatus::cancelled);
  EXPECT_EQ(ok.request->state.cancelled, 9000);
  const auto refused = core.service.cancel(2);
  EXPECT_EQ(refused.outcome, RequestService::CancelResult::Outcome::refused);
  EXPECT_EQ(refused.refusal, "already picked up by R1_0 at 8.000 s");
  EXPECT_EQ(core.service.cancel(1).refusal, "already cancelled");
  EXPECT_EQ(core.service.cancel(3).outcome, RequestService::CancelResult::Outcome::unknown_request);
  EXPECT_EQ(link.cancels(), (std::vector<std::pair<RequestId, Millis>>{{1, 9000}}));
  EXPECT_EQ(link.retracted(), (std::vector<RequestId>{1}));
}

TEST(ServerService, ChargingAndFailuresAreTracedOnce) {
  TempDir dir;
  RecordingLink link;
  Core core(dir / "q.db", link);
  TaskEvent charge = event(TaskEvent::Kind::charge_start, R1, -1, 7000);
  charge.location = "Dock2";
  EXPECT_TRUE(core.service.on_task_event(charge));
  EXPECT_FALSE(core.service.on_task_event(charge));
  EXPECT_TRUE(core.service.on_task_event(event(TaskEvent::Kind::robot_failed, R2, -1, 9000)));
  const auto trace = core.service.trace(0, 10);
  ASSERT_EQ(trace.size(), 2u);
  EXPECT_EQ(trace[0].record.event, "charge_start");
  EXPECT_EQ(trace[0].record.location, "Dock2");
  EXPECT_EQ(trace[1].record.event, "robot_failed");
  EXPECT_EQ(trace[1].record.robot, R2);
}

TEST(ServerService, RestartRepublishesTheUnresolvedAndAReplayChangesNothing) {
  TempDir dir;
  std::vector<StoredRequest> before;
  {
    RecordingLink link;
    Core core(dir / "q.db", link, dir / "t.jsonl");
    for (int i = 0; i < 4; ++i) core.service.submit(test::good_request());
    play_lifecycle(core.service, 1);                       // completed
    core.service.on_awarded(2, R2, 3500);                  // in progress
    core.service.cancel(3);                                // cancelled; 4 stays pending
    before = core.service.list(std::nullopt, 100, 0);
  }
  RecordingLink link;
  Core core(dir / "q.db", link, dir / "t.jsonl");
  EXPECT_EQ(core.service.list(std::nullopt, 100, 0).size(), 4u);
  for (const auto& r : before) {
    const auto now = core.service.find(r.request.id);
    ASSERT_TRUE(now);
    EXPECT_EQ(now->request, r.request);
    EXPECT_EQ(now->state, r.state);
  }
  EXPECT_EQ(core.service.republish_unresolved(), 2u);
  EXPECT_EQ(link.published_ids(), (std::vector<RequestId>{2, 4}));

  // The fleet replays everything it ever said (e.g. a late joiner's history).
  const std::int64_t seq = core.service.last_seq();
  const auto lines = lines_of(dir / "t.jsonl").size();
  play_lifecycle(core.service, 1);
  EXPECT_FALSE(core.service.on_awarded(2, R2, 3500));
  EXPECT_FALSE(core.service.on_awarded(3, R1, 3000));  // cancelled stays cancelled
  EXPECT_EQ(core.service.last_seq(), seq);
  EXPECT_EQ(lines_of(dir / "t.jsonl").size(), lines);
  EXPECT_TRUE(link.retracted().empty());
}

TEST(ServerService, TheTraceFileHoldsEveryLineOfDocsTraceMd) {
  TempDir dir;
  RecordingLink link;
  Core core(dir / "q.db", link, dir / "t.jsonl");
  link.time = 1500;
  core.service.submit(test::good_request());
  play_lifecycle(core.service, 1);
  const auto lines = lines_of(dir / "t.jsonl");
  ASSERT_EQ(lines.size(), 4u);
  const char* events[] = {"received", "awarded", "picked_up", "delivered"};
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const json j = json::parse(lines[i]);
    EXPECT_EQ(j["seq"], static_cast<int>(i + 1));
    EXPECT_EQ(j["event"], events[i]);
    EXPECT_EQ(j["request"], 1);
    for (const char* key : {"t", "event", "request", "robot", "location", "energy_j", "load_kg", "penalty_s", "reason"})
      EXPECT_TRUE(j.contains(key)) << key << " missing in " << lines[i];
    // The same line as the store gives (and GET /api/v1/trace serves).
    EXPECT_EQ(j, to_json(core.service.trace(static_cast<std::int64_t>(i), 1).at(0)));
  }
  EXPECT_EQ(json::parse(lines[0])["t"], 1.5);
  EXPECT_EQ(json::parse(lines[0])["location"], "Pharmacy");
  EXPECT_EQ(json::parse(lines[1])["robot"], "R1_0");
  EXPECT_EQ(json::parse(lines[2])["load_kg"], 5.0);
  EXPECT_EQ(json::parse(lines[3])["penalty_s"], 0.0);
}

TEST(ServerService, TheTraceFileCatchesUpWithTheDatabase) {
  TempDir dir;
  {
    RecordingLink link;
    Core core(dir / "q.db", link, dir / "t.jsonl");
    core.service.submit(test::good_request());
    play_lifecycle(core.service, 1);
  }
  // The server died after committing the last two changes but before writing them, in the
  // middle of a line.
  auto lines = lines_of(dir / "t.jsonl");
  {
    std::ofstream out(dir / "t.jsonl", std::ios::trunc);
    out << lines[0] << '\n' << lines[1] << '\n' << lines[2].substr(0, 20);
  }
  RecordingLink link;
  Core core(dir / "q.db", link, dir / "t.jsonl");
  const auto after = lines_of(dir / "t.jsonl");
  ASSERT_EQ(after.size(), 5u);
  EXPECT_EQ(after[2], lines[2].substr(0, 20));  // the torn line stays, on a line of its own
  EXPECT_EQ(after[3], lines[2]);
  EXPECT_EQ(after[4], lines[3]);
}

TEST(ServerService, ARobotThatIsGoneIsTracedAndWhatItHadOnBoardRejected) {
  TempDir dir;
  RecordingLink link;
  Core core(dir / "q.db", link);
  core.service.submit(test::good_request());
  core.service.submit(test::good_request());
  core.service.on_awarded(1, R1, 3000);
  core.service.on_task_event(event(TaskEvent::Kind::picked_up, R1, 1, 8000));
  core.service.on_awarded(2, R1, 4000);  // held, not picked up: the fleet auctions it again
  EXPECT_TRUE(core.service.on_robot_state({{"robot", "R1_0"}, {"alive", true}, {"time_s", 9.0}, {"location", "Pharmacy"},
                                           {"energy_j", 2400}, {"load_kg", 5}}));
  EXPECT_TRUE(core.service.on_robot_state({{"robot", "R1_0"}, {"alive", false}}));
  EXPECT_TRUE(core.service.on_robot_state({{"robot", "R1_0"}, {"alive", false}}));  // a repeat: no second failure
  const auto trace = core.service.trace(0, 20);
  std::vector<std::string> events;
  for (const auto& e : trace) events.push_back(e.record.event);
  EXPECT_EQ(std::count(events.begin(), events.end(), "robot_failed"), 1);
  const auto failed = std::find_if(trace.begin(), trace.end(), [](const auto& e) { return e.record.event == "robot_failed"; });
  ASSERT_NE(failed, trace.end());
  EXPECT_EQ(failed->record.robot, R1);
  EXPECT_EQ(failed->record.location, "Pharmacy");
  EXPECT_EQ(failed->record.load_kg, 5);
  EXPECT_EQ(events.back(), "rejected");
  EXPECT_EQ(trace.back().record.request, 1);
  EXPECT_EQ(core.store.get(1)->state.status, RequestStatus::rejected);
  EXPECT_EQ(core.store.get(1)->state.reason, "robot R1_0 failed with it on board");
  EXPECT_EQ(core.store.get(2)->state.status, RequestStatus::in_progress);
  // The fleet gives request 2 to another robot: traced as a reassignment.
  EXPECT_TRUE(core.service.on_awarded(2, R2, 12000));
  EXPECT_EQ(core.service.trace(0, 20).back().record.event, "reassigned");
}

// A robot whose battery ran flat says so: what it has on board is lost with it, what it has not
// picked up it hands back (the fleet auctions that again).
TEST(ServerService, ARobotReportedFailedLosesWhatItHasOnBoard) {
  TempDir dir;
  RecordingLink link;
  Core core(dir / "q.db", link);
  core.service.submit(test::good_request());
  core.service.on_awarded(1, R1, 3000);
  core.service.on_task_event(event(TaskEvent::Kind::picked_up, R1, 1, 8000));
  TaskEvent flat = event(TaskEvent::Kind::robot_failed, R1, -1, 9000);
  flat.location = "Pharmacy";
  EXPECT_TRUE(core.service.on_task_event(flat));
  EXPECT_FALSE(core.service.on_task_event(flat));  // heard twice, recorded once
  EXPECT_EQ(core.store.get(1)->state.status, RequestStatus::rejected);
  EXPECT_EQ(core.store.get(1)->state.reason, "robot R1_0 failed with it on board");
  const auto trace = core.service.trace(0, 20);
  EXPECT_EQ(std::count_if(trace.begin(), trace.end(), [](const auto& e) { return e.record.event == "robot_failed"; }), 1);
}

// A robot taken for gone was cut off (a network partition) and delivers what it had on board:
// the delivery is what happened, and the request ends completed.
TEST(ServerService, ARequestLostWithARobotThatComesBackAndDeliversItIsCompleted) {
  TempDir dir;
  RecordingLink link;
  Core core(dir / "q.db", link);
  core.service.submit(test::good_request());
  core.service.on_awarded(1, R1, 3000);
  core.service.on_task_event(event(TaskEvent::Kind::picked_up, R1, 1, 8000));
  core.service.on_robot_state({{"robot", "R1_0"}, {"alive", true}, {"time_s", 9.0}});
  core.service.on_robot_state({{"robot", "R1_0"}, {"alive", false}});
  ASSERT_EQ(core.store.get(1)->state.status, RequestStatus::rejected);
  EXPECT_FALSE(core.service.on_task_event(event(TaskEvent::Kind::delivered, R2, 1, 20000))) << "not its robot";
  EXPECT_TRUE(core.service.on_task_event(event(TaskEvent::Kind::delivered, R1, 1, 20000)));
  const auto state = core.store.get(1)->state;
  EXPECT_EQ(state.status, RequestStatus::completed);
  EXPECT_EQ(state.robot, R1);
  EXPECT_FALSE(state.reason);
  EXPECT_EQ(core.service.trace(0, 20).back().record.event, "delivered");
}

TEST(ServerService, RobotStatesKeepTheLatest) {
  TempDir dir;
  RecordingLink link;
  Core core(dir / "q.db", link);
  EXPECT_TRUE(core.service.on_robot_state({{"robot", "R0_1"}, {"time_s", 2.0}, {"energy_j", 3000}}));
  EXPECT_FALSE(core.service.on_robot_state({{"robot", "R0_1"}, {"time_s", 1.0}, {"energy_j", 3500}}));
  EXPECT_TRUE(core.service.on_robot_state({{"robot", "R3_19"}, {"time_s", 1.0}}));
  EXPECT_FALSE(core.service.on_robot_state({{"robot", "R7_0"}}));  // not in the fleet
  EXPECT_FALSE(core.service.on_robot_state({{"energy_j", 1}}));
  const json robots = core.service.robots();
  EXPECT_EQ(robots.size(), 2u);
  EXPECT_EQ(robots["R0_1"]["energy_j"], 3000);
  EXPECT_EQ(core.service.robots_reporting(), 2u);
}

}  // namespace
}  // namespace hmr::server
