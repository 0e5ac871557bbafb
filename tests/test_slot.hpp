// The DDS domain and HTTP ports of one test process, unique on this machine while it runs, so
// that ctest -jN (and another build tree's ctest beside it) can start fleets side by side.
//
// A process takes the first free one of kTestSlots slots by flock() on the slot's lock file in
// $TMPDIR/hmr-test-slots and holds it for its life; children inherit the descriptor, so the slot
// stays taken until everything started on it has exited too. The kernel drops the lock when the
// last of them goes, a crash or SIGKILL included: there is nothing to clean up.
//
// Slot k: DDS domain 71 + k, HTTP ports 20000 + 10 k .. 20009 + 10 k. Domains 71..100 keep
// Cyclone's UDP ports (7400 + 250 d .. 7649 + 250 d) below Linux's ephemeral range (32768 on),
// clear of the fleet's default domain 42 and the latency benchmark's 70; the HTTP ports are clear
// of the server's default 8080, the benchmark's 18970 and the ephemeral range.
#pragma once

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>

namespace hmr::test {

inline constexpr int kTestSlots = 30;
inline constexpr std::uint32_t kFirstTestDomain = 71;
inline constexpr int kFirstTestPort = 20000;
inline constexpr int kPortsPerTestSlot = 10;
static_assert(7649 + 250 * (kFirstTestDomain + kTestSlots - 1) < 32768, "Cyclone's ports of the last slot's domain");
static_assert(kFirstTestPort + kPortsPerTestSlot * kTestSlots <= 32768, "HTTP ports below the ephemeral range");

class TestSlot {
 public:
  int index() const { return index_; }
  std::uint32_t domain() const { return kFirstTestDomain + static_cast<std::uint32_t>(index_); }
  // The i-th of this slot's HTTP ports, 0 <= i < kPortsPerTestSlot.
  int port(int i = 0) const {
    if (i < 0 || i >= kPortsPerTestSlot) throw std::out_of_range("test slot port " + std::to_string(i));
    return kFirstTestPort + kPortsPerTestSlot * index_ + i;
  }

  // Takes the first free slot, waiting up to `patience` for one while all are taken. The lock
  // file's descriptor is left open (and inheritable) on purpose: it is the slot.
  static TestSlot take(std::chrono::seconds patience = std::chrono::seconds(600)) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "hmr-test-slots";
    // Shared like /tmp itself, so that every user's tests on this machine draw from the same
    // slots; a lock file needs only reading to be locked.
    if (std::filesystem::create_directories(dir))
      std::filesystem::permissions(dir, std::filesystem::perms::all | std::filesystem::perms::sticky_bit);
    const auto deadline = std::chrono::steady_clock::now() + patience;
    for (;;) {
      for (int k = 0; k < kTestSlots; ++k) {
        const std::string file = (dir / ("slot-" + std::to_string(k) + ".lock")).string();
        const int fd = ::open(file.c_str(), O_RDONLY | O_CREAT, 0644);
        if (fd < 0) throw std::runtime_error("test slot: cannot open " + file + ": " + std::strerror(errno));
        if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return TestSlot(k);
        const int error = errno;
        ::close(fd);
        if (error != EWOULDBLOCK) throw std::runtime_error("test slot: flock " + file + ": " + std::strerror(error));
      }
      if (std::chrono::steady_clock::now() >= deadline)
        throw std::runtime_error("test slot: all " + std::to_string(kTestSlots) + " slots in " + dir.string() +
                                 " stayed taken for " + std::to_string(patience.count()) + " s");
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }

 private:
  explicit TestSlot(int index) : index_(index) {}
  int index_;
};

// This process's slot, taken on first use.
inline const TestSlot& test_slot() {
  static const TestSlot slot = TestSlot::take();
  return slot;
}

}  // namespace hmr::test
