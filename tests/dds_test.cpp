// The DDS layer within one process: every message type end to end, durability, history, instance
// states, WaitSet, errors. Every test on its process's test slot's domain (test_slot.hpp).
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <latch>
#include <limits>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include <gtest/gtest.h>

#include "dds_test_support.hpp"
#include "hmr/dds/entities.hpp"
#include "hmr/dds/topics.hpp"
#include "test_slot.hpp"

namespace hmr {
namespace {

using namespace std::chrono_literals;
using dds::InstanceState;
using dds::Participant;
using dds::Qos;

// Participants here only talk within this process: loopback, no multicast, no peers. So a second
// run of these tests on the same machine (another build dir) cannot leak samples into this one.
// Set before main, before Cyclone starts any thread.
const bool isolated = [] {
  return setenv("CYCLONEDDS_URI",
                "<General><Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces>"
                "<AllowMulticast>false</AllowMulticast></General>"
                "<Discovery><ParticipantIndex>none</ParticipantIndex></Discovery>",
                1) == 0;
}();

// Two requests with every field set, keys distinct: what the durability and instance tests send.
std::vector<msg::ServiceRequest> two_requests() {
  return {{.id = 42,
           .pickup = "Pharmacy",
           .dropoff = "GeneralWard1",
           .type = "T3",
           .demand_kg = 4.5,
           .arrival_ms = 1000,
           .earliest_ms = 2000,
           .deadline_ms = 90000,
           .constraint = TimeConstraint::soft,
           .priority = Priority::stat},
          {.id = -7, .pickup = "", .dropoff = "Salle d'opération", .type = std::string(5000, 'x')}};
}

std::uint32_t domain() { return test::test_slot().domain(); }

// ---- Round trip of every message type between two participants (serialized to CDR and back)

// Sets every member of `value` by type to a value unlike `unlike` (the member's default) and
// unlike the other members' (`next` counts them), so a member the conversion drops, leaves
// out or swaps shows. Strings and sequences get `length` characters or elements.
template <class T>
void fill(T& value, const T& unlike, std::int64_t& next, std::size_t length) {
  const std::int64_t k = ++next;
  if constexpr (msg::HasFields<T>) {
    msg::Fields<T>::visit(value, unlike, [&](const char*, auto& member, const auto& default_member) {
      fill(member, default_member, next, length);
    });
  } else if constexpr (std::is_same_v<T, std::string>) {
    value = "m" + std::to_string(k) + " é";
    value.resize(std::max(length, value.size()), 'x');
  } else if constexpr (requires { typename T::value_type; }) {  // a std::vector
    value.resize(length);
    for (auto& element : value) fill(element, typename T::value_type{}, next, length);
  } else if constexpr (std::is_same_v<T, bool>) {
    value = !unlike;
  } else if constexpr (std::is_enum_v<T>) {
    value = static_cast<T>(static_cast<int>(unlike) == 1 ? 0 : 1);
  } else if constexpr (std::is_integral_v<T>) {  // the far ends of the range: the wire keeps every bit
    value = std::is_signed_v<T> && k % 2 ? static_cast<T>(std::numeric_limits<T>::min() + k)
                                          : static_cast<T>(std::numeric_limits<T>::max() - k);
  } else {
    static_assert(std::is_floating_point_v<T>, "a member type this test cannot fill");
    value = (k % 2 ? -1 : 1) * (static_cast<T>(k) + 0.125);
  }
}

// The default message, then two filled ones (keys differ), the second with long strings and
// sequences that Cyclone must fragment.
template <class M>
std::vector<M> samples() {
  std::int64_t next = 0;
  std::vector<M> out(3);
  fill(out[1], M{}, next, 3);
  fill(out[2], M{}, next, 2000);
  return out;
}

template <class M>
std::string differing_members(const M& a, const M& b) {
  std::string names;
  msg::Fields<M>::visit(a, b, [&](const char* name, const auto& x, const auto& y) {
    if (!(x == y)) names += std::string(names.empty() ? "" : ", ") + name;
  });
  return names;
}

template <class M>
void expect_round_trip() {
  ASSERT_TRUE(isolated);
  Participant sender(domain()), receiver(domain());
  auto reader = dds::make_reader<M>(receiver);
  auto writer = dds::make_writer<M>(sender);
  ASSERT_TRUE(test::poll_until([&] { return writer.matched_readers() == 1 && reader.matched_writers() == 1; }));

  const std::vector<M> sent = samples<M>();
  for (std::size_t i = 0; i < sent.size(); ++i) {
    std::optional<M> last;
    bool arrived = false;
    // One at a time, so that an unkeyed topic's keep-last 1 keeps it; a best-effort topic may
    // lose a sample, so it is written again until it arrives.
    for (int attempt = 0; attempt < 20 && !arrived; ++attempt) {
      writer.write(sent[i]);
      for (const M& got : test::take_at_least(receiver, reader, 1, 500ms)) {
        arrived |= got == sent[i];
        last = got;
      }
    }
    EXPECT_TRUE(arrived) << "sample " << i << (last ? " came back changed in " + differing_members(*last, sent[i])
                                                    : std::string(" never arrived"));
  }
}

#define HMR_ROUND_TRIP_TEST(M) \
  TEST(DdsRoundTrip, M) { expect_round_trip<msg::M>(); }
HMR_MESSAGE_TOPICS(HMR_ROUND_TRIP_TEST)
#undef HMR_ROUND_TRIP_TEST

// The member lists see every member: a struct's list counts as many as its aggregate has.
TEST(MessageFields, CountEveryMember) {
  struct Three {
    int a = 0;
    std::string b;
    std::vector<msg::Waypoint> c;
  };
  EXPECT_EQ(msg::detail::member_count<Three>(), 3u);
  EXPECT_EQ(msg::detail::member_count<msg::ServiceRequest>(), 10u);
  EXPECT_EQ(msg::Fields<msg::RequestNotice>::count, 2u);
}

// ---- Topic table: the choices of docs/protocol.md.

TEST(DdsTopics, NamesAndQosAreTheDocumentedOnes) {
  using R = Qos::Reliability;
  using D = Qos::Durability;
  const auto expect = [](auto spec, const char* name, R reliability, D durability, int depth,
                         std::optional<std::chrono::milliseconds> lease = std::nullopt) {
    using Spec = decltype(spec);
    SCOPED_TRACE(name);
    EXPECT_STREQ(Spec::name(), name);
    for (const Qos& q : {Spec::reader_qos(), Spec::writer_qos()}) {
      EXPECT_EQ(q.reliability(), reliability);
      EXPECT_EQ(q.durability(), durability);
      EXPECT_EQ(q.history(), Qos::History::keep_last);
      EXPECT_EQ(q.history_depth(), depth);
      EXPECT_EQ(q.liveliness_lease(), lease);
      EXPECT_FALSE(q.deadline());
    }
    EXPECT_FALSE(Spec::writer_qos().autodispose_unregistered());
  };
  expect(dds::TopicSpec<msg::ServiceRequest>{}, "hmr/requests", R::reliable, D::transient_local, 1);
  expect(dds::TopicSpec<msg::RequestNotice>{}, "hmr/request_notices", R::reliable, D::volatile_, 1);
  expect(dds::TopicSpec<msg::RequestCancel>{}, "hmr/cancels", R::reliable, D::transient_local, 1);
  expect(dds::TopicSpec<msg::AuctionCall>{}, "hmr/auction_calls", R::reliable, D::volatile_, 1);
  expect(dds::TopicSpec<msg::Bid>{}, "hmr/bids", R::reliable, D::volatile_, 1);
  expect(dds::TopicSpec<msg::Offer>{}, "hmr/offers", R::reliable, D::volatile_, 1);
  expect(dds::TopicSpec<msg::Award>{}, "hmr/awards", R::reliable, D::transient_local, 1);
  expect(dds::TopicSpec<msg::AwardReply>{}, "hmr/award_replies", R::reliable, D::volatile_, 1);
  expect(dds::TopicSpec<msg::TaskEvent>{}, "hmr/task_events", R::reliable, D::transient_local, 256);
  expect(dds::TopicSpec<msg::LegRecord>{}, "hmr/legs", R::reliable, D::transient_local, 64);
  expect(dds::TopicSpec<msg::RobotState>{}, "hmr/robot_states", R::reliable, D::volatile_, 1, 10000ms);
  expect(dds::TopicSpec<msg::RobotPresence>{}, "hmr/robot_presence", R::reliable, D::transient_local, 1, 10000ms);
  expect(dds::TopicSpec<msg::MotionCommand>{}, "hmr/motion_commands", R::reliable, D::transient_local, 1);
  expect(dds::TopicSpec<msg::WorldRobot>{}, "hmr/world_robots", R::best_effort, D::volatile_, 1);
  expect(dds::TopicSpec<msg::Clock>{}, "hmr/clock", R::best_effort, D::volatile_, 1);
}

// A new message's topic needs a name of its own: two types on one name would not match.
TEST(DdsTopics, EveryTypeHasATopicNameOfItsOwn) {
  std::vector<std::string> names;
#define HMR_TOPIC_NAME(M) names.push_back(dds::TopicSpec<msg::M>::name());
  HMR_MESSAGE_TOPICS(HMR_TOPIC_NAME)
#undef HMR_TOPIC_NAME
  std::sort(names.begin(), names.end());
  EXPECT_EQ(std::adjacent_find(names.begin(), names.end()), names.end());
  for (const auto& name : names) EXPECT_EQ(name.rfind("hmr/", 0), 0u) << name;
}

TEST(DdsQos, BuilderKeepsEverySetting) {
  const Qos q = Qos{}
                    .best_effort()
                    .transient_local()
                    .keep_all()
                    .liveliness_automatic(1500ms)
                    .deadline(250ms)
                    .resource_limits({.max_samples = 10, .max_instances = 5, .max_samples_per_instance = 2})
                    .autodispose_unregistered(true);
  EXPECT_EQ(q.reliability(), Qos::Reliability::best_effort);
  EXPECT_EQ(q.durability(), Qos::Durability::transient_local);
  EXPECT_EQ(q.history(), Qos::History::keep_all);
  EXPECT_EQ(q.liveliness_lease(), 1500ms);
  EXPECT_EQ(q.deadline(), 250ms);
  EXPECT_EQ(q.resource_limits().max_samples_per_instance, 2);
  EXPECT_TRUE(q.autodispose_unregistered());
  EXPECT_EQ(Qos{}.reliable(20ms).max_blocking(), 20ms);
  EXPECT_THROW(Qos{}.keep_last(0), std::invalid_argument);
}

// Cyclone accepts a keep-all reader with limits and refuses inconsistent limits.
TEST(DdsQos, CycloneChecksTheCombination) {
  ASSERT_TRUE(isolated);
  Participant p(domain());
  dds::Topic<msg::Bid> topic(p, "test/qos");
  const auto limited = Qos{}.keep_all().resource_limits({.max_samples = 100, .max_instances = 10,
                                                         .max_samples_per_instance = 10});
  EXPECT_NO_THROW(dds::Reader<msg::Bid>(p, topic, limited));
  const auto inconsistent = Qos{}.keep_last(5).resource_limits({.max_samples_per_instance = 2});
  EXPECT_THROW(dds::Reader<msg::Bid>(p, topic, inconsistent), dds::Error);
}

// ---- Durability

TEST(DdsDurability, TransientLocalLateJoinerGetsTheHistory) {
  Participant server(domain()), agent(domain());
  auto writer = dds::make_writer<msg::ServiceRequest>(server);
  const auto sent = two_requests();
  for (const auto& m : sent) writer.write(m);

  auto late = dds::make_reader<msg::ServiceRequest>(agent);  // joins after the writes
  const auto got = test::take_at_least(agent, late, sent.size());
  ASSERT_EQ(got.size(), sent.size());
  EXPECT_TRUE(std::is_permutation(got.begin(), got.end(), sent.begin()));
}

TEST(DdsDurability, VolatileLateJoinerGetsOnlyWhatFollows) {
  Participant auctioneer(domain()), robot(domain());
  auto writer = dds::make_writer<msg::AuctionCall>(auctioneer);
  writer.write({.request_id = 1, .auctioneer = "R1_0"});

  auto late = dds::make_reader<msg::AuctionCall>(robot);
  ASSERT_TRUE(test::poll_until([&] { return writer.matched_readers() == 1; }));
  writer.write({.request_id = 2, .auctioneer = "R1_0"});  // ordered after the first from the same writer
  const auto got = test::take_at_least(robot, late, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].request_id, 2);
  EXPECT_TRUE(late.take().empty());
}

// ---- History

TEST(DdsHistory, KeepLastOneKeepsTheLatestPerKey) {
  Participant robots(domain()), server(domain());
  auto reader = dds::make_reader<msg::RobotState>(server);
  auto writer = dds::make_writer<msg::RobotState>(robots);
  ASSERT_TRUE(test::poll_until([&] { return writer.matched_readers() == 1; }));
  for (int t = 1; t <= 3; ++t) writer.write({.robot = "A", .time_ms = t});
  for (int t = 1; t <= 2; ++t) writer.write({.robot = "B", .time_ms = t});

  // In order from one writer: once B's second is in, so is everything before it.
  ASSERT_TRUE(test::poll_until([&] {
    for (const auto& s : reader.read())
      if (s.robot == "B" && s.time_ms == 2) return true;
    return false;
  }));
  auto got = reader.take();
  std::sort(got.begin(), got.end(), [](const auto& a, const auto& b) { return a.robot < b.robot; });
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].robot, "A");
  EXPECT_EQ(got[0].time_ms, 3);
  EXPECT_EQ(got[1].robot, "B");
  EXPECT_EQ(got[1].time_ms, 2);
}

// A restarted server replays each robot's last 256 task events from the robots' writers.
TEST(DdsHistory, TaskEventsKeep256PerRobotForLateJoiners) {
  Participant robots(domain()), server(domain());
  auto writer = dds::make_writer<msg::TaskEvent>(robots);
  for (std::uint64_t seq = 1; seq <= 300; ++seq) writer.write({.robot = "R1_0", .sequence = seq});
  for (std::uint64_t seq = 1; seq <= 5; ++seq) writer.write({.robot = "R1_1", .sequence = seq});

  auto late = dds::make_reader<msg::TaskEvent>(server);
  // read() leaves the samples in place, so it must grow its buffer past the first 64.
  ASSERT_TRUE(test::poll_until([&] { return late.read().size() == 256 + 5; }));
  const auto got = late.take();
  ASSERT_EQ(got.size(), 256u + 5u);
  EXPECT_TRUE(late.take().empty());
  std::vector<std::uint64_t> r0, r1;
  for (const auto& e : got) (e.robot == "R1_0" ? r0 : r1).push_back(e.sequence);
  ASSERT_EQ(r0.size(), 256u);
  EXPECT_EQ(r0.front(), 300u - 256u + 1u);  // oldest kept, samples of an instance in write order
  EXPECT_EQ(r0.back(), 300u);
  EXPECT_TRUE(std::is_sorted(r0.begin(), r0.end()));
  EXPECT_EQ(r1, (std::vector<std::uint64_t>{1, 2, 3, 4, 5}));
}

// ---- Instance states

TEST(DdsInstances, DisposeIsSeenAsDisposedWithTheKey) {
  Participant server(domain()), agent(domain());
  auto reader = dds::make_reader<msg::ServiceRequest>(agent);
  auto writer = dds::make_writer<msg::ServiceRequest>(server);
  const auto sent = two_requests();
  for (const auto& m : sent) writer.write(m);
  ASSERT_EQ(test::take_at_least(agent, reader, sent.size()).size(), sent.size());

  writer.dispose(sent[0]);
  const auto got = test::take_samples_until<msg::ServiceRequest>(agent, reader,
                                                                 [](const auto& g) { return !g.empty(); });
  ASSERT_EQ(got.size(), 1u);
  EXPECT_FALSE(got[0].valid_data);
  EXPECT_EQ(got[0].instance_state, InstanceState::disposed);
  EXPECT_EQ(got[0].data.id, sent[0].id);  // the key is filled in, the rest is default
  EXPECT_EQ(got[0].data.pickup, "");
}

// Disposing alone keeps the instance in the writer's history: a late joiner gets it as an invalid
// "disposed" sample (take() skips it), and the history holds one such entry per retired request.
TEST(DdsInstances, LateJoinerGetsADisposedRequestOnlyAsDisposed) {
  Participant server(domain()), agent(domain());
  auto writer = dds::make_writer<msg::ServiceRequest>(server);
  const auto sent = two_requests();
  for (const auto& m : sent) writer.write(m);
  writer.dispose(sent[0]);

  auto late = dds::make_reader<msg::ServiceRequest>(agent);
  const auto got = test::take_samples_until<msg::ServiceRequest>(agent, late,
                                                                 [](const auto& g) { return g.size() >= 2; });
  ASSERT_EQ(got.size(), 2u);
  for (const auto& s : got) {
    if (s.data.id == sent[0].id) {
      EXPECT_FALSE(s.valid_data);
      EXPECT_EQ(s.instance_state, InstanceState::disposed);
    } else {
      EXPECT_EQ(s.data, sent[1]);
    }
  }
}

// The request server's way to retire a request: dispose, then unregister so the writer's
// history forgets it. A late joiner then gets only the live requests.
TEST(DdsInstances, LateJoinerDoesNotGetADisposedAndUnregisteredRequest) {
  Participant server(domain()), agent(domain());
  auto writer = dds::make_writer<msg::ServiceRequest>(server);
  const auto sent = two_requests();
  for (const auto& m : sent) writer.write(m);
  writer.dispose(sent[0]);
  writer.unregister(sent[0]);

  auto late = dds::make_reader<msg::ServiceRequest>(agent);
  const auto got = test::take_at_least(agent, late, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], sent[1]);
  for (const auto& s : late.take_samples()) EXPECT_NE(s.data.id, sent[0].id) << "a retired request came back";
}

TEST(DdsInstances, LostWriterParticipantLeavesNoWriters) {
  std::optional<Participant> robot(std::in_place, domain());
  Participant server(domain());
  auto reader = dds::make_reader<msg::RobotState>(server);
  auto writer = dds::make_writer<msg::RobotState>(*robot);
  const auto before = std::chrono::system_clock::now();
  writer.write({.robot = "R1_0", .time_ms = 1});
  writer.write({.robot = "R1_1", .time_ms = 1});
  const auto after = std::chrono::system_clock::now();
  const auto alive = test::take_samples_until<msg::RobotState>(server, reader,
                                                               [](const auto& g) { return g.size() >= 2; });
  ASSERT_EQ(alive.size(), 2u);
  for (const auto& s : alive) {
    EXPECT_TRUE(s.valid_data);
    EXPECT_EQ(s.instance_state, InstanceState::alive);
    EXPECT_GE(s.source_timestamp, before - 1ms);
    EXPECT_LE(s.source_timestamp, after + 1ms);
  }

  const auto lost = test::Clock::now();
  robot.reset();  // the writer goes with its participant, without disposing
  const auto gone = test::take_samples_until<msg::RobotState>(server, reader,
                                                              [](const auto& g) { return g.size() >= 2; }, 5000ms);
  EXPECT_LT(test::Clock::now() - lost, 3000ms);  // within the liveliness lease
  ASSERT_EQ(gone.size(), 2u);
  std::vector<std::string> robots;
  for (const auto& s : gone) {
    EXPECT_FALSE(s.valid_data);
    EXPECT_EQ(s.instance_state, InstanceState::no_writers);
    robots.push_back(s.data.robot);
  }
  std::sort(robots.begin(), robots.end());
  EXPECT_EQ(robots, (std::vector<std::string>{"R1_0", "R1_1"}));
  EXPECT_THROW(writer.write({.robot = "R1_0"}), dds::Error);  // an inert owner now
}

// ---- WaitSet

TEST(DdsWaitSet, WakesOnDataUntilTakenOrRead) {
  Participant a(domain()), b(domain());
  auto reader = dds::make_reader<msg::Award>(b);
  auto writer = dds::make_writer<msg::Award>(a);
  dds::GuardCondition guard(b);
  dds::WaitSet waitset(b);
  const auto data = waitset.attach(reader);
  const auto stop = waitset.attach(guard);
  EXPECT_NE(data, stop);
  EXPECT_TRUE(waitset.wait(0ms).empty());

  writer.write({.request_id = 1});
  EXPECT_EQ(waitset.wait(10000ms), (std::vector<dds::WaitSet::Id>{data}));
  EXPECT_EQ(reader.read().size(), 1u);
  EXPECT_TRUE(waitset.wait(0ms).empty()) << "read() marks the samples read";
  EXPECT_EQ(reader.read().size(), 1u) << "and leaves them in place";
  EXPECT_EQ(reader.take().size(), 1u);
  EXPECT_TRUE(reader.take().empty());

  writer.write({.request_id = 2});
  guard.trigger();
  EXPECT_EQ(waitset.wait(10000ms), (std::vector<dds::WaitSet::Id>{data, stop}));
  EXPECT_EQ(reader.take().size(), 1u);
  EXPECT_TRUE(guard.take());
  EXPECT_FALSE(guard.triggered());
  EXPECT_TRUE(waitset.wait(0ms).empty());
}

// Cyclone's multicast sockets are bound to INADDR_ANY: with Linux's default IP_MULTICAST_ALL each
// would receive every group joined anywhere on the host (every other agent's bid groups). The
// participant turns it off on the process's IPv4 UDP sockets (docs/protocol.md, "multicast.xml").
TEST(DdsParticipant, SocketsReceiveOnlyTheMulticastGroupsTheyJoined) {
  Participant p(domain());
  int udp = 0, receiving_all = 0;
  for (const auto& entry : std::filesystem::directory_iterator("/proc/self/fd")) {
    const int fd = std::atoi(entry.path().filename().c_str());
    int type = 0, domain = 0, all = 1;
    socklen_t length = sizeof type;
    if (getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &length) != 0 || type != SOCK_DGRAM) continue;
    length = sizeof domain;
    if (getsockopt(fd, SOL_SOCKET, SO_DOMAIN, &domain, &length) != 0 || domain != AF_INET) continue;
    ++udp;
    length = sizeof all;
    if (getsockopt(fd, IPPROTO_IP, IP_MULTICAST_ALL, &all, &length) == 0 && all != 0) ++receiving_all;
  }
  EXPECT_GT(udp, 0) << "Cyclone made no UDP socket";
  EXPECT_EQ(receiving_all, 0) << receiving_all << " of " << udp << " UDP sockets receive every group of the host";
}

// What a reader's data listener got, from whichever thread it runs on.
struct Heard {
  std::mutex mutex;
  std::condition_variable arrived;
  std::vector<std::int64_t> ids;  // as heard
  std::set<std::int64_t> distinct;
  bool on_test_thread = false;
  bool after_destruction = false;  // a call came once the reader was gone
  bool reader_gone = false;

  dds::Reader<msg::Award>::Listener listener() {
    return [this, test_thread = std::this_thread::get_id()](std::vector<msg::Award> awards) {
      std::lock_guard lock(mutex);
      on_test_thread |= std::this_thread::get_id() == test_thread;
      after_destruction |= reader_gone;
      for (const auto& m : awards) {
        ids.push_back(m.request_id);
        distinct.insert(m.request_id);
      }
      arrived.notify_all();
    };
  }
  // Until `n` distinct ids are heard, or 10 s pass; those ids, sorted.
  std::vector<std::int64_t> wait_for(std::size_t n) {
    std::unique_lock lock(mutex);
    arrived.wait_for(lock, 10000ms, [&] { return distinct.size() >= n; });
    return {distinct.begin(), distinct.end()};
  }
};

std::vector<std::int64_t> ids_from(std::int64_t first, std::int64_t last) {
  std::vector<std::int64_t> ids;
  for (std::int64_t id = first; id <= last; ++id) ids.push_back(id);
  return ids;
}

// A listening reader is handed its samples as they arrive, no WaitSet of ours woken: what the
// robot agents handle auction messages with. From another process they come on Cyclone's
// receive thread; from a writer in the same process, on the writing thread itself, inside
// write() (why robot_agent's core lock is recursive).
TEST(DdsListener, IsHandedTheSamplesOnCyclonesThreadAsTheyArrive) {
  Participant a(domain()), b(domain());
  auto writer = dds::make_writer<msg::Award>(a);
  Heard heard;
  auto reader = dds::make_reader<msg::Award>(b, heard.listener());
  for (std::int64_t id = 1; id <= 3; ++id) writer.write({.request_id = id});
  EXPECT_EQ(heard.wait_for(3), ids_from(1, 3));
  std::lock_guard lock(heard.mutex);
  EXPECT_TRUE(heard.on_test_thread);
  EXPECT_TRUE(reader.take().empty()) << "the listener took them";
}

// The listener is the reader's from its creation: what a writer's history holds for it
// (transient-local awards), delivered as the reader matches the writer, reaches the listener
// with nothing written after it to wake it again.
TEST(DdsListener, IsHandedTheHistoryItsReaderGetsAsItIsMade) {
  Participant a(domain()), b(domain());
  auto writer = dds::make_writer<msg::Award>(a);
  for (std::int64_t id = 1; id <= 5; ++id) writer.write({.request_id = id});
  Heard heard;
  auto reader = dds::make_reader<msg::Award>(b, heard.listener());
  EXPECT_EQ(heard.wait_for(5), ids_from(1, 5));
  EXPECT_TRUE(reader.take().empty());
}

// All that a writer writes before, while and after the reader is made, and while it is moved,
// reaches the listener, with none missed or left in the reader.
TEST(DdsListener, MissesNothingWrittenBeforeOrWhileTheReaderIsMade) {
  Participant a(domain()), b(domain());
  auto writer = dds::make_writer<msg::Award>(a);
  constexpr std::int64_t kBefore = 50;
  for (std::int64_t id = 1; id <= kBefore; ++id) writer.write({.request_id = id});
  std::latch writing(1);
  std::atomic<bool> made = false;
  std::int64_t last = kBefore;
  std::thread more([&] {
    for (std::int64_t after = 0; after < 50; ++last) {  // until 50 more once the reader is made
      writer.write({.request_id = last + 1});
      if (last == kBefore) writing.count_down();
      if (made) ++after;
    }
  });
  writing.wait();
  Heard heard;
  std::optional<dds::Reader<msg::Award>> reader(dds::make_reader<msg::Award>(b, heard.listener()));
  auto moved = std::move(*reader);  // the listener does not depend on the Reader's address
  reader.reset();
  made = true;
  more.join();
  // Cyclone may deliver the sample written just as the reader matched twice, from the writer's
  // history and live (same instance and sequence number): counted once. None may be missing.
  EXPECT_EQ(heard.wait_for(static_cast<std::size_t>(last)), ids_from(1, last));
  EXPECT_TRUE(moved.take().empty());
}

// Destroying a listening reader waits for a call in progress, and no call follows: the listener
// may use what outlives the reader and nothing else.
TEST(DdsListener, IsNotCalledOnceItsReaderIsGone) {
  Participant a(domain()), b(domain());
  auto writer = dds::make_writer<msg::Award>(a);
  Heard heard;
  std::optional<dds::Reader<msg::Award>> reader(dds::make_reader<msg::Award>(b, heard.listener()));
  std::atomic<bool> stop = false;
  std::thread writing([&] {
    for (std::int64_t id = 1; !stop; ++id) writer.write({.request_id = id});
  });
  ASSERT_GE(heard.wait_for(20).size(), 20u);
  reader.reset();  // while samples keep coming
  {
    std::lock_guard lock(heard.mutex);
    heard.reader_gone = true;
  }
  for (std::int64_t id = -1; id >= -100; --id) writer.write({.request_id = id});
  stop = true;
  writing.join();
  std::lock_guard lock(heard.mutex);
  EXPECT_FALSE(heard.after_destruction);
  EXPECT_TRUE(std::none_of(heard.ids.begin(), heard.ids.end(), [](std::int64_t id) { return id < 0; }));
}

TEST(DdsWaitSet, WakesOnAGuardTriggeredFromAnotherThread) {
  Participant p(domain());
  auto reader = dds::make_reader<msg::Award>(p);
  dds::GuardCondition guard(p);
  dds::WaitSet waitset(p);
  waitset.attach(reader);
  const auto stop = waitset.attach(guard);

  const auto start = test::Clock::now();
  std::thread other([&] { guard.trigger(); });
  const auto ready = waitset.wait(10000ms);
  other.join();
  EXPECT_EQ(ready, (std::vector<dds::WaitSet::Id>{stop}));
  EXPECT_LT(test::Clock::now() - start, 5000ms);
  EXPECT_TRUE(guard.triggered()) << "stays triggered until reset";
  guard.reset();
  EXPECT_TRUE(waitset.wait(0ms).empty());
}

TEST(DdsWaitSet, TimesOutWhenNothingIsReady) {
  Participant p(domain());
  dds::GuardCondition guard(p);
  dds::WaitSet waitset(p);
  waitset.attach(guard);
  const auto start = test::Clock::now();
  EXPECT_TRUE(waitset.wait(50ms).empty());
  EXPECT_GE(test::Clock::now() - start, 45ms);
}

// ---- Errors and owners

// ---- Addressed readers

TEST(DdsAddressed, AReaderKeepsOnlyWhatIsAddressedToItsRobot) {
  Participant auctioneer(domain()), bidder(domain());
  const std::string group = dds::auctioneer_partition(1, 0);
  auto mine = dds::make_addressed_reader<msg::Bid>(auctioneer, "R1_0", group);
  auto every = dds::make_reader<msg::Bid>(auctioneer, group);
  auto other_class = dds::make_reader<msg::Bid>(auctioneer, dds::auctioneer_partition(2, 0));
  auto writer = dds::make_writer<msg::Bid>(bidder, group);
  ASSERT_TRUE(test::poll_until([&] { return writer.matched_readers() == 2; }));
  writer.write({.request_id = 1, .robot = "R2_0", .auctioneer = "R1_4"});
  writer.write({.request_id = 2, .robot = "R2_0", .auctioneer = "R1_0"});
  ASSERT_EQ(test::take_at_least(auctioneer, every, 2).size(), 2u);
  const auto got = test::take_at_least(auctioneer, mine, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].request_id, 2);
  EXPECT_TRUE(mine.take().empty());  // the bid for R1_4, of the same group, never reached it
  dds::Reader<msg::Bid> moved = std::move(mine);  // the filter's argument moves along
  writer.write({.request_id = 3, .robot = "R2_0", .auctioneer = "R1_0"});
  EXPECT_EQ(test::take_at_least(auctioneer, moved, 1).size(), 1u);
  EXPECT_TRUE(other_class.take().empty());  // another class's auctioneers never see these bids
}

TEST(DdsAddressed, GroupPartitionsSplitAClassByRobotIndex) {
  EXPECT_EQ(dds::auctioneer_partition(1, 2), "auctioneers/CL1/G2");
  ASSERT_EQ(dds::kAuctioneerGroups, 4);  // the paper's 20 robots per class: 5 per group
  EXPECT_EQ(dds::auctioneer_group(0), 0);
  EXPECT_EQ(dds::auctioneer_group(3), 3);
  EXPECT_EQ(dds::auctioneer_group(4), 0);
  EXPECT_EQ(dds::auctioneer_group(19), 3);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(dds::auctioneer_group(i), i % dds::kAuctioneerGroups) << i;
}

// A bid travels only to its auctioneer's group: the other groups of the class, which read the
// same topic with their own addressed readers, neither receive nor match it.
TEST(DdsAddressed, ABidReachesItsAuctioneersGroupAndNoOtherOfItsClass) {
  Participant bidder(domain());
  std::vector<Participant> agents;  // R1_0 .. R1_7, two per group
  for (int i = 0; i < 8; ++i) agents.emplace_back(domain());
  std::vector<dds::Reader<msg::Bid>> readers;
  for (int i = 0; i < 8; ++i)
    readers.push_back(dds::make_addressed_reader<msg::Bid>(agents[static_cast<std::size_t>(i)], "R1_" + std::to_string(i),
                                                           dds::auctioneer_partition(1, dds::auctioneer_group(i))));
  std::vector<dds::Writer<msg::Bid>> writers;
  for (int g = 0; g < dds::kAuctioneerGroups; ++g) writers.push_back(dds::make_writer<msg::Bid>(bidder, dds::auctioneer_partition(1, g)));
  ASSERT_TRUE(test::poll_until([&] {
    return std::all_of(writers.begin(), writers.end(), [](const auto& w) { return w.matched_readers() == 2; });
  }));  // each group's writer matches its two robots' readers only
  const int target = 6;  // group 2, with R1_2
  writers[static_cast<std::size_t>(dds::auctioneer_group(target))].write({.request_id = 7, .robot = "R0_0", .auctioneer = "R1_6"});
  const auto got = test::take_at_least(agents[target], readers[target], 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].request_id, 7);
  std::this_thread::sleep_for(50ms);
  for (int i = 0; i < 8; ++i) {
    if (i == target) continue;
    EXPECT_TRUE(readers[static_cast<std::size_t>(i)].take().empty()) << "R1_" << i;
  }
}

TEST(DdsFiltered, ComplementaryFiltersSplitATopicAndOnlyTheAttachedHalfWakes) {
  Participant agent(domain()), winner(domain());
  // Awards of R0_1's auctions with a winner wake it; every other award it takes when it wakes anyway.
  const auto accepts_mine = [](const msg::Award& a) {
    return a.state == msg::AwardState::ASSIGNED && a.auctioneer == "R0_1" && a.robot != "R0_1";
  };
  auto accepted = dds::make_filtered_reader<msg::Award>(agent, accepts_mine);
  auto rest = dds::make_filtered_reader<msg::Award>(agent, [accepts_mine](const msg::Award& a) { return !accepts_mine(a); });
  auto writer = dds::make_writer<msg::Award>(winner);
  ASSERT_TRUE(test::poll_until([&] { return writer.matched_readers() == 2; }));
  dds::WaitSet waitset(agent);
  waitset.attach(accepted);  // `rest` is only taken, never waited for
  writer.write({.request_id = 1, .auctioneer = "R0_2", .robot = "R0_3", .state = msg::AwardState::ASSIGNED});
  writer.write({.request_id = 2, .auctioneer = "R0_1", .robot = "", .state = msg::AwardState::REJECTED});
  ASSERT_EQ(test::take_at_least(agent, rest, 2).size(), 2u);
  EXPECT_TRUE(waitset.wait(50ms).empty());  // nothing for R0_1 to act on
  writer.write({.request_id = 3, .auctioneer = "R0_1", .robot = "R0_3", .state = msg::AwardState::ASSIGNED});
  EXPECT_EQ(waitset.wait(5s).size(), 1u);
  const auto got = accepted.take();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].request_id, 3);
  EXPECT_TRUE(rest.take().empty());  // every sample reached exactly one of the two
}

// An offer is for its winner alone: the other robots of the winner's class, in the same
// partition, drop it on reception.
TEST(DdsAddressed, AnOfferReachesItsWinnerOnly) {
  Participant auctioneer(domain()), winner(domain()), neighbour(domain());
  auto to_winner = dds::make_addressed_reader<msg::Offer>(winner, "R2_1", dds::auctioneer_partition(2));
  auto to_neighbour = dds::make_addressed_reader<msg::Offer>(neighbour, "R2_2", dds::auctioneer_partition(2));
  auto writer = dds::make_writer<msg::Offer>(auctioneer, dds::auctioneer_partition(2));
  ASSERT_TRUE(test::poll_until([&] { return writer.matched_readers() == 2; }));
  writer.write({.request_id = 5, .round = 1, .auctioneer = "R0_0", .robot = "R2_1"});
  const auto got = test::take_at_least(winner, to_winner, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].request_id, 5);
  writer.write({.request_id = 6, .round = 0, .auctioneer = "R0_0", .robot = "R2_2"});
  const auto theirs = test::take_at_least(neighbour, to_neighbour, 1);
  ASSERT_EQ(theirs.size(), 1u);
  EXPECT_EQ(theirs[0].request_id, 6) << "the neighbour never got the winner's offer";
  EXPECT_TRUE(to_winner.take().empty());
}

// ---- Partitions

TEST(DdsPartitions, ARobotsReaderGetsOnlyItsRobotAndAFleetReaderGetsAll) {
  Participant world(domain()), agent(domain()), server(domain());
  auto own = dds::make_writer<msg::WorldRobot>(world, dds::robot_partition("R0_1"));
  auto other = dds::make_writer<msg::WorldRobot>(world, dds::robot_partition("R0_2"));
  auto agent_reader = dds::make_reader<msg::WorldRobot>(agent, dds::robot_partition("R0_1"));
  auto every_robot = dds::make_reader<msg::WorldRobot>(server, dds::kEveryRobotPartition);
  ASSERT_TRUE(test::poll_until([&] { return own.matched_readers() == 2 && other.matched_readers() == 1; }))
      << own.matched_readers() << " and " << other.matched_readers() << " matched";
  other.write({.robot = "R0_2", .time_ms = 1});
  own.write({.robot = "R0_1", .time_ms = 2});

  const auto fleet = test::take_at_least(server, every_robot, 2);
  ASSERT_EQ(fleet.size(), 2u);
  const auto mine = test::take_at_least(agent, agent_reader, 1);
  ASSERT_EQ(mine.size(), 1u);
  EXPECT_EQ(mine[0].robot, "R0_1");
  EXPECT_TRUE(agent_reader.take().empty());  // R0_2's sample, written first, never arrived
}

TEST(DdsErrors, CarryCyclonesText) {
  Participant p(domain());
  try {
    dds::Topic<msg::Bid> bad(p, "no spaces allowed");
    FAIL() << "Cyclone accepted an invalid topic name";
  } catch (const dds::Error& e) {
    EXPECT_LT(e.code(), 0);
    EXPECT_NE(std::string(e.what()).find("dds_create_topic: Bad Parameter"), std::string::npos) << e.what();
  }
}

TEST(DdsOwners, MoveTransfersTheEntity) {
  Participant p(domain());
  auto reader = dds::make_reader<msg::RequestCancel>(p);
  std::vector<dds::Writer<msg::RequestCancel>> writers;
  {
    auto w = dds::make_writer<msg::RequestCancel>(p);
    writers.push_back(std::move(w));
  }  // the moved-from owner deletes nothing
  writers.front().write({.id = 5});
  dds::Reader<msg::RequestCancel> moved = std::move(reader);
  const auto got = test::take_at_least(p, moved, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].id, 5);

  Participant other(domain());
  auto orphan = dds::make_writer<msg::RequestCancel>(other);
  other = Participant(domain());  // move-assignment deletes the old participant, and its writer
  EXPECT_THROW(orphan.write({.id = 6}), dds::Error);
  EXPECT_NO_THROW(dds::make_writer<msg::RequestCancel>(other).write({.id = 7}));
}

}  // namespace
}  // namespace hmr
