// Telling systemd how a Type=notify service is doing (sd_notify(3)): ready, a status line, the
// watchdog's keep-alive, stopping. The protocol is a datagram of "KEY=value" lines to the unix
// socket in $NOTIFY_SOCKET (a path, or '@' for an abstract name), written here directly rather
// than through libsystemd: a dozen lines, documented as stable, and no library for the images
// and the build to carry. Without $NOTIFY_SOCKET (not under systemd) every call does nothing.
#pragma once

#include <chrono>
#include <optional>
#include <string>
#include <string_view>

namespace hmr {

class ServiceManager {
 public:
  using Clock = std::chrono::steady_clock;

  // Reads NOTIFY_SOCKET, WATCHDOG_USEC and WATCHDOG_PID from the environment and opens the socket.
  ServiceManager();
  ~ServiceManager();
  ServiceManager(const ServiceManager&) = delete;
  ServiceManager& operator=(const ServiceManager&) = delete;

  // Under a service manager that listens (NOTIFY_SOCKET set and usable).
  bool supervised() const { return fd_ >= 0; }
  // READY=1 with a STATUS= line: for Type=notify, `systemctl start` returns and units ordered
  // after this one start only now.
  void ready(std::string_view status);
  // STATUS=, what `systemctl status` shows.
  void status(std::string_view text);
  // STOPPING=1 with a STATUS= line: the stop was asked for, not a crash.
  void stopping(std::string_view status);
  // WATCHDOG=1, when the unit's watchdog (WatchdogSec=) is on for this process.
  void watchdog();
  // The watchdog's timeout: set when WATCHDOG_USEC is, and WATCHDOG_PID is unset or this process.
  std::optional<std::chrono::microseconds> watchdog_timeout() const { return watchdog_timeout_; }
  // WATCHDOG=1 when half the timeout has passed since the last one (sd_watchdog_enabled(3)'s
  // advice): for a main loop that wakes more often than that. From that one thread only.
  void feed_watchdog(Clock::time_point now = Clock::now());

  // The raw message, e.g. "READY=1\nSTATUS=up"; false when not supervised or not sent.
  bool notify(std::string_view message);

 private:
  int fd_ = -1;
  std::string address_;  // sockaddr_un's sun_path bytes ('\0' first for an abstract name)
  std::optional<std::chrono::microseconds> watchdog_timeout_;
  std::optional<Clock::time_point> last_fed_;
};

// Journald's log priorities (sd-daemon(3): SD_ERR "<3>" ...), for lines written to stderr.
enum class LogPriority { err = 3, warning = 4, notice = 5, info = 6 };
// "<N>" when stderr is the journal's stream ($JOURNAL_STREAM names its device and inode), so
// journald records the line's priority (the unit's SyslogLevelPrefix=, on by default); "" on a
// terminal or a file, where it would be noise.
const char* log_prefix(LogPriority priority);

}  // namespace hmr
