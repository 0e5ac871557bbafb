// Test slots (test_slot.hpp): two live processes never share one, and a slot stays taken while
// a program started on it runs, after the process that took it has gone.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "test_slot.hpp"

namespace hmr::test {
namespace {

// Whether some process holds slot k's lock: asked by trying to take it (and giving it back).
bool slot_taken(int k) {
  const auto file = std::filesystem::temp_directory_path() / "hmr-test-slots" / ("slot-" + std::to_string(k) + ".lock");
  const int fd = ::open(file.c_str(), O_RDONLY);
  if (fd < 0) return false;
  const bool taken = ::flock(fd, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);  // drops the lock if this call took it
  return taken;
}

struct Pipe {
  int read_end = -1, write_end = -1;
  Pipe() {
    int fds[2];
    if (pipe(fds) == 0) read_end = fds[0], write_end = fds[1];
  }
  ~Pipe() {
    close_write();
    if (read_end >= 0) ::close(read_end);
  }
  void close_write() {
    if (write_end >= 0) ::close(write_end);
    write_end = -1;
  }
};

// A child process: takes a slot and writes its index to `report`; it then waits until `hold`
// is closed by the parent. With `hand_on`, it starts a program instead that does the waiting
// (cat, reading `hold` to its end) and exits itself, as with_test_slot hands its slot on.
pid_t child_taking_a_slot(const Pipe& report, const Pipe& hold, bool hand_on) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  ::close(report.read_end);
  ::close(hold.write_end);
  int index = -1;
  try {
    index = TestSlot::take(std::chrono::seconds(10)).index();
  } catch (...) {
  }
  if (hand_on) {
    // Reports only once cat runs: the close-on-exec pipe's end closes when exec succeeds.
    int exec_done[2];
    if (pipe2(exec_done, O_CLOEXEC) != 0) _exit(1);
    const pid_t program = fork();
    if (program == 0) {
      dup2(hold.read_end, STDIN_FILENO);
      execlp("cat", "cat", static_cast<char*>(nullptr));
      _exit(127);
    }
    ::close(exec_done[1]);
    char byte;
    while (read(exec_done[0], &byte, 1) > 0) {
    }
    _exit(program > 0 && write(report.write_end, &index, sizeof index) == sizeof index ? 0 : 1);
  }
  const bool reported = write(report.write_end, &index, sizeof index) == sizeof index;
  char byte;
  while (read(hold.read_end, &byte, 1) > 0) {
  }
  _exit(reported ? 0 : 1);
}

int read_index(const Pipe& report) {
  int index = -1;
  return read(report.read_end, &index, sizeof index) == sizeof index ? index : -1;
}

TEST(TestSlot, TwoLiveProcessesNeverShareOne) {
  const TestSlot& mine = test_slot();
  Pipe report, hold;
  ASSERT_TRUE(report.read_end >= 0 && hold.read_end >= 0);
  const pid_t child = child_taking_a_slot(report, hold, false);
  ASSERT_GT(child, 0);
  const int theirs = read_index(report);
  ASSERT_GE(theirs, 0) << "the child took no slot";
  EXPECT_NE(theirs, mine.index());
  EXPECT_TRUE(slot_taken(mine.index()));
  EXPECT_TRUE(slot_taken(theirs));
  hold.close_write();
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}

TEST(TestSlot, StaysTakenWhileAProgramStartedOnItRuns) {
  Pipe report, hold;
  ASSERT_TRUE(report.read_end >= 0 && hold.read_end >= 0);
  const pid_t child = child_taking_a_slot(report, hold, true);
  ASSERT_GT(child, 0);
  const int slot = read_index(report);
  ASSERT_GE(slot, 0) << "the child took no slot";
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);  // the process that took the slot is gone...
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_TRUE(slot_taken(slot));  // ...the program it started still holds it
  hold.close_write();  // cat exits (reaped by init)
}

TEST(TestSlot, DomainAndPortsFollowTheIndex) {
  const TestSlot& slot = test_slot();
  EXPECT_EQ(slot.domain(), kFirstTestDomain + static_cast<std::uint32_t>(slot.index()));
  EXPECT_EQ(slot.port(), kFirstTestPort + kPortsPerTestSlot * slot.index());
  EXPECT_EQ(slot.port(kPortsPerTestSlot - 1), slot.port() + kPortsPerTestSlot - 1);
  EXPECT_THROW(slot.port(kPortsPerTestSlot), std::out_of_range);
  EXPECT_THROW(slot.port(-1), std::out_of_range);
}

}  // namespace
}  // namespace hmr::test
