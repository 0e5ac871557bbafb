// The shipped Cyclone configs between real processes on this machine: 15 dds_peer processes
// must all discover each other (past the 9 Cyclone's default participant-index limit allows), by
// unicast and by multicast, and a killed process's robot must turn no_writers within its lease.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "dds_test_support.hpp"
#include "multicast_probe.hpp"
#include "test_slot.hpp"
#include "hmr/dds/entities.hpp"
#include "hmr/dds/topics.hpp"

extern char** environ;

namespace hmr {
namespace {

using namespace std::chrono_literals;
using test::Clock;

const std::string kConfigDir = std::string(HMR_DATA_DIR) + "/cyclonedds/";
const std::string kUnicast = "file://" + kConfigDir + "unicast.xml";
const std::string kMulticast = "file://" + kConfigDir + "multicast.xml";

// Distinguishes this test's peers from any others on its domain (a previous test's in this process).
std::string run_token() {
  return std::to_string(getpid()) + "x" + std::to_string(Clock::now().time_since_epoch().count() % 100000);
}

// Child processes: spawned with their own CYCLONEDDS_URI, reaped, and SIGKILLed if still running
// when the owner goes (a failed assertion included).
class Processes {
 public:
  Processes() = default;
  Processes(const Processes&) = delete;
  Processes& operator=(const Processes&) = delete;
  ~Processes() {
    for (const auto& [pid, status] : running_) ::kill(pid, SIGKILL);
    for (const auto& [pid, status] : running_) ::waitpid(pid, nullptr, 0);
  }

  pid_t spawn(const std::vector<std::string>& args, const std::string& cyclonedds_uri) {
    std::vector<std::string> env{"CYCLONEDDS_URI=" + cyclonedds_uri};
    for (char** e = environ; *e; ++e)
      if (std::strncmp(*e, "CYCLONEDDS_URI=", 15) != 0) env.emplace_back(*e);
    std::vector<char*> argv, envp;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    for (const auto& e : env) envp.push_back(const_cast<char*>(e.c_str()));
    argv.push_back(nullptr);
    envp.push_back(nullptr);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), envp.data());
    if (rc != 0) throw std::runtime_error(args[0] + ": " + std::strerror(rc));
    running_[pid] = -1;
    return pid;
  }

  // Reaps what has exited; the exit codes (-1 for a signal) of everything reaped so far.
  const std::map<pid_t, int>& reap() {
    for (auto it = running_.begin(); it != running_.end();) {
      int status = 0;
      if (::waitpid(it->first, &status, WNOHANG) == it->first) {
        exited_[it->first] = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        it = running_.erase(it);
      } else {
        ++it;
      }
    }
    return exited_;
  }

  bool all_exited() {
    reap();
    return running_.empty();
  }

  void kill(pid_t pid, int sig) { ::kill(pid, sig); }

 private:
  std::map<pid_t, int> running_;
  std::map<pid_t, int> exited_;
};

// Every test on its process's slot's domain, so that no other test's participants are on it.
std::string domain() { return std::to_string(test::test_slot().domain()); }

std::vector<std::string> peer_args(const std::string& run, int id, int peers, long timeout_ms) {
  return {HMR_DDS_PEER,
          "--domain", domain(),
          "--run", run,
          "--id", std::to_string(id),
          "--peers", std::to_string(peers),
          "--timeout-ms", std::to_string(timeout_ms)};
}

// Starts n peers and waits for all of them; every one must have seen all the others.
void expect_full_discovery(const std::string& uri, int n) {
  Processes peers;
  const std::string run = run_token();
  const auto start = Clock::now();
  for (int id = 0; id < n; ++id) peers.spawn(peer_args(run, id, n, 60000), uri);
  ASSERT_TRUE(test::poll_until([&] { return peers.all_exited(); }, 90000ms, 20ms)) << "peers still running";
  const auto elapsed = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - start);
  int ok = 0;
  for (const auto& [pid, code] : peers.reap()) ok += code == 0;
  EXPECT_EQ(ok, n) << "peers that saw all the others";
  std::cout << n << " processes discovered each other in " << elapsed.count() << " ms\n";
  ::testing::Test::RecordProperty("discovery_ms", static_cast<int>(elapsed.count()));
}

TEST(DdsMultiProcess, UnicastDiscoveryPastNineProcesses) { expect_full_discovery(kUnicast, 15); }

TEST(DdsMultiProcess, MulticastDiscovery) {
  if (const std::string why = test::multicast_unavailable(); !why.empty())
    GTEST_SKIP() << "multicast does not work on this machine (" << why << "); deploy/cyclonedds/multicast.xml "
                 << "needs it, unicast.xml does not";
  expect_full_discovery(kMulticast, 15);
}

// Why unicast.xml raises MaxAutoParticipantIndex: with Cyclone's default of 9 (indices 0..8), the
// 10th process on a host cannot even create its participant.
TEST(DdsMultiProcess, DefaultParticipantIndexLimitRefusesTheTenthProcess) {
  Processes peers;
  const std::string run = run_token();
  const std::string uri = kUnicast + ",<Discovery><MaxAutoParticipantIndex>9</MaxAutoParticipantIndex></Discovery>";
  constexpr int n = 12;
  for (int id = 0; id < n; ++id) peers.spawn({HMR_DDS_PEER, "--domain", domain(), "--run", run, "--id",
                                              std::to_string(id), "--hold"}, uri);
  // Holding peers never exit by themselves; those without an index fail at once.
  const auto failed = [&] {
    int n_failed = 0;
    for (const auto& [pid, code] : peers.reap()) n_failed += code == 1;
    return n_failed;
  };
  EXPECT_TRUE(test::poll_until([&] { return failed() >= n - 9; }, 30000ms, 20ms)) << failed() << " failed";
}

// A robot process killed outright: its participant says nothing, yet its robot turns no_writers
// once the 10 s liveliness lease of hmr/robot_states runs out (multicast.xml's participant lease
// is 30 s; unicast.xml's, used here, 10 s as well).
TEST(DdsMultiProcess, KilledProcessTurnsNoWritersWithinTheLivelinessLease) {
  ASSERT_EQ(setenv("CYCLONEDDS_URI", kUnicast.c_str(), 1), 0);  // before this process's first participant
  dds::Participant server(test::test_slot().domain());
  auto reader = dds::make_reader<msg::RobotState>(server);

  Processes peers;
  const std::string run = run_token();
  const std::string robot = "peer-" + run + "-0";
  const pid_t pid = peers.spawn({HMR_DDS_PEER, "--domain", domain(), "--run", run, "--id", "0", "--hold"}, kUnicast);
  const auto is_alive = [&](const dds::Sample<msg::RobotState>& s) { return s.valid_data && s.data.robot == robot; };
  const auto is_lost = [&](const dds::Sample<msg::RobotState>& s) {
    return !s.valid_data && s.data.robot == robot && s.instance_state == dds::InstanceState::no_writers;
  };
  const auto alive = test::take_samples_until<msg::RobotState>(
      server, reader, [&](const auto& got) { return std::any_of(got.begin(), got.end(), is_alive); }, 30000ms);
  ASSERT_TRUE(std::any_of(alive.begin(), alive.end(), is_alive)) << "never saw the peer";

  peers.kill(pid, SIGKILL);
  const auto killed = Clock::now();
  ASSERT_TRUE(test::poll_until([&] { return peers.all_exited(); }, 5000ms, 1ms));
  const auto lost = test::take_samples_until<msg::RobotState>(
      server, reader, [&](const auto& got) { return std::any_of(got.begin(), got.end(), is_lost); }, 25000ms);
  const auto elapsed = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - killed);
  ASSERT_TRUE(std::any_of(lost.begin(), lost.end(), is_lost)) << "still alive after " << elapsed.count() << " ms";
  EXPECT_LT(elapsed, 13000ms) << "the 10 s lease, plus Cyclone's lease check";
  std::cout << "killed peer seen no_writers after " << elapsed.count() << " ms\n";
  ::testing::Test::RecordProperty("no_writers_ms", static_cast<int>(elapsed.count()));
}

}  // namespace
}  // namespace hmr
