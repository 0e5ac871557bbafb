#include "hmr/process/service_manager.hpp"

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace hmr {

namespace {

const char* env(const char* name) {
  const char* value = std::getenv(name);
  return value && *value ? value : nullptr;
}

std::optional<unsigned long long> parse_number(const char* text) {
  if (!text) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const unsigned long long value = std::strtoull(text, &end, 10);
  if (errno != 0 || end == text || *end != '\0') return std::nullopt;
  return value;
}

}  // namespace

ServiceManager::ServiceManager() {
  if (const char* socket_name = env("NOTIFY_SOCKET")) {
    const std::size_t length = std::strlen(socket_name);
    // A path or an abstract name; systemd 254's vsock: addresses are not taken (Debian 12 has 252).
    if ((socket_name[0] == '/' || socket_name[0] == '@') && length < sizeof(sockaddr_un::sun_path)) {
      address_.assign(socket_name, length);
      if (address_[0] == '@') address_[0] = '\0';
      fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    } else {
      std::fprintf(stderr, "%sNOTIFY_SOCKET=%s is not a unix socket this process can write to: not notifying\n",
                   log_prefix(LogPriority::warning), socket_name);
    }
  }
  const auto usec = parse_number(env("WATCHDOG_USEC"));
  const auto pid = parse_number(env("WATCHDOG_PID"));
  // WATCHDOG_PID names the process the watchdog is for: a child that inherited it is not.
  if (usec && *usec > 0 && (!env("WATCHDOG_PID") || (pid && *pid == static_cast<unsigned long long>(::getpid()))))
    watchdog_timeout_ = std::chrono::microseconds(*usec);
}

ServiceManager::~ServiceManager() {
  if (fd_ >= 0) ::close(fd_);
}

bool ServiceManager::notify(std::string_view message) {
  if (fd_ < 0) return false;
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::memcpy(address.sun_path, address_.data(), address_.size());
  const auto length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + address_.size());
  // The kernel attaches this process's credentials, which NotifyAccess=main checks.
  const ssize_t sent = ::sendto(fd_, message.data(), message.size(), MSG_NOSIGNAL,
                                reinterpret_cast<const sockaddr*>(&address), length);
  return sent == static_cast<ssize_t>(message.size());
}

namespace {
// A status is one line: systemd would take a newline in it as the start of another assignment.
std::string one_line(std::string_view text) {
  std::string line(text);
  for (char& c : line)
    if (c == '\n') c = ' ';
  return line;
}
}  // namespace

void ServiceManager::ready(std::string_view status) { notify("READY=1\nSTATUS=" + one_line(status)); }

void ServiceManager::status(std::string_view text) { notify("STATUS=" + one_line(text)); }

void ServiceManager::stopping(std::string_view status) { notify("STOPPING=1\nSTATUS=" + one_line(status)); }

void ServiceManager::watchdog() {
  if (watchdog_timeout_) notify("WATCHDOG=1");
}

void ServiceManager::feed_watchdog(Clock::time_point now) {
  if (!watchdog_timeout_ || (last_fed_ && now - *last_fed_ < *watchdog_timeout_ / 2)) return;
  watchdog();
  last_fed_ = now;
}

const char* log_prefix(LogPriority priority) {
  // Decided once: stderr is the journal's for the life of the process, or not at all.
  static const bool to_journal = [] {
    const char* stream = std::getenv("JOURNAL_STREAM");
    unsigned long long device = 0, inode = 0;
    struct stat st {};
    return stream && std::sscanf(stream, "%llu:%llu", &device, &inode) == 2 && ::fstat(STDERR_FILENO, &st) == 0 &&
           static_cast<unsigned long long>(st.st_dev) == device && static_cast<unsigned long long>(st.st_ino) == inode;
  }();
  if (!to_journal) return "";
  switch (priority) {
    case LogPriority::err: return "<3>";
    case LogPriority::warning: return "<4>";
    case LogPriority::notice: return "<5>";
    case LogPriority::info: return "<6>";
  }
  return "";
}

}  // namespace hmr
