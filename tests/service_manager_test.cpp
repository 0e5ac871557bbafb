// ServiceManager speaks sd_notify's datagram protocol: the test plays systemd's side, a datagram
// socket named in NOTIFY_SOCKET (abstract and path), and reads what the process sends.
#include "hmr/process/service_manager.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>

namespace {

using namespace std::chrono_literals;

// systemd's end: a bound datagram socket; `name` as NOTIFY_SOCKET spells it.
class Listener {
 public:
  explicit Listener(const std::string& name) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::memcpy(address.sun_path, name.data(), name.size());
    if (name[0] == '@') address.sun_path[0] = '\0';
    const auto length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size());
    bound_ = ::bind(fd_, reinterpret_cast<const sockaddr*>(&address), length) == 0;
  }
  ~Listener() { ::close(fd_); }
  bool bound() const { return bound_; }
  // The next datagram, if one came.
  std::optional<std::string> next() {
    char buffer[4096];
    const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
    if (n < 0) return std::nullopt;
    return std::string(buffer, static_cast<std::size_t>(n));
  }

 private:
  int fd_ = -1;
  bool bound_ = false;
};

class ServiceManagerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* name : {"NOTIFY_SOCKET", "WATCHDOG_USEC", "WATCHDOG_PID"}) ::unsetenv(name);
  }
  void TearDown() override { SetUp(); }
  static std::string abstract_name() { return "@hmr-service-manager-test-" + std::to_string(::getpid()); }
};

TEST_F(ServiceManagerTest, DoesNothingWithoutNotifySocket) {
  ::setenv("WATCHDOG_USEC", "1000000", 1);
  hmr::ServiceManager manager;
  EXPECT_FALSE(manager.supervised());
  EXPECT_FALSE(manager.notify("READY=1"));
  manager.ready("up");  // nothing to send to, and no failure
  manager.feed_watchdog();
}

TEST_F(ServiceManagerTest, SendsReadyStatusAndStoppingToAnAbstractSocket) {
  Listener systemd(abstract_name());
  ASSERT_TRUE(systemd.bound());
  ::setenv("NOTIFY_SOCKET", abstract_name().c_str(), 1);
  hmr::ServiceManager manager;
  ASSERT_TRUE(manager.supervised());
  manager.ready("listening on :8080\nwith 3 requests");
  EXPECT_EQ(systemd.next(), "READY=1\nSTATUS=listening on :8080 with 3 requests");  // one line
  manager.status("serving 12 requests, 8 robots");
  EXPECT_EQ(systemd.next(), "STATUS=serving 12 requests, 8 robots");
  manager.stopping("stopping on SIGTERM");
  EXPECT_EQ(systemd.next(), "STOPPING=1\nSTATUS=stopping on SIGTERM");
  EXPECT_EQ(systemd.next(), std::nullopt);
}

TEST_F(ServiceManagerTest, SendsToASocketPath) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("hmr-notify-" + std::to_string(::getpid()))).string();
  std::filesystem::remove(path);
  {
    Listener systemd(path);
    ASSERT_TRUE(systemd.bound());
    ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
    hmr::ServiceManager manager;
    manager.ready("up");
    EXPECT_EQ(systemd.next(), "READY=1\nSTATUS=up");
  }
  std::filesystem::remove(path);
}

TEST_F(ServiceManagerTest, FeedsTheWatchdogAtHalfItsTimeout) {
  Listener systemd(abstract_name());
  ASSERT_TRUE(systemd.bound());
  ::setenv("NOTIFY_SOCKET", abstract_name().c_str(), 1);
  ::setenv("WATCHDOG_USEC", "30000000", 1);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  hmr::ServiceManager manager;
  ASSERT_EQ(manager.watchdog_timeout(), std::chrono::microseconds(30s));
  const auto t0 = hmr::ServiceManager::Clock::now();
  manager.feed_watchdog(t0);
  EXPECT_EQ(systemd.next(), "WATCHDOG=1");  // the first at once
  manager.feed_watchdog(t0 + 14s);
  EXPECT_EQ(systemd.next(), std::nullopt);
  manager.feed_watchdog(t0 + 15s);
  EXPECT_EQ(systemd.next(), "WATCHDOG=1");
  manager.feed_watchdog(t0 + 20s);
  EXPECT_EQ(systemd.next(), std::nullopt);
}

TEST_F(ServiceManagerTest, LeavesTheWatchdogOfAnotherProcessAlone) {
  Listener systemd(abstract_name());
  ASSERT_TRUE(systemd.bound());
  ::setenv("NOTIFY_SOCKET", abstract_name().c_str(), 1);
  ::setenv("WATCHDOG_USEC", "30000000", 1);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid() + 1).c_str(), 1);  // a parent's, inherited
  hmr::ServiceManager manager;
  EXPECT_EQ(manager.watchdog_timeout(), std::nullopt);
  manager.watchdog();
  manager.feed_watchdog();
  EXPECT_EQ(systemd.next(), std::nullopt);
}

TEST_F(ServiceManagerTest, NoWatchdogWithoutWatchdogUsec) {
  Listener systemd(abstract_name());
  ASSERT_TRUE(systemd.bound());
  ::setenv("NOTIFY_SOCKET", abstract_name().c_str(), 1);
  hmr::ServiceManager manager;
  EXPECT_EQ(manager.watchdog_timeout(), std::nullopt);
  manager.watchdog();
  EXPECT_EQ(systemd.next(), std::nullopt);
}

TEST(LogPrefix, IsEmptyWhenStderrIsNotTheJournal) {
  ::setenv("JOURNAL_STREAM", "1:1", 1);  // not stderr's device and inode
  EXPECT_STREQ(hmr::log_prefix(hmr::LogPriority::err), "");
  ::unsetenv("JOURNAL_STREAM");
}

}  // namespace
