// One process of the multi-process DDS tests (dds_multiprocess_test.cpp). It joins a domain,
// configured as usual by CYCLONEDDS_URI, and publishes on hmr/robot_states, every 100 ms (or P),
// a RobotState named "peer-<run>-<id>": status FREE while it has not yet seen all the other
// peers of its run, BUSY once it has. It exits 0 once every other peer has been seen BUSY (so
// nobody leaves before everyone has seen it), 1 at the deadline. The run token keeps concurrent
// runs on the same domain apart. It prints how long it took and its VmRSS.
//
//   dds_peer --domain D --run TOKEN --id K --peers N [--timeout-ms T] [--period-ms P]
//   dds_peer --domain D --run TOKEN --id K --hold    publishes until killed
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <string>

#include "hmr/dds/entities.hpp"
#include "hmr/dds/topics.hpp"

namespace {

using namespace hmr;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

long vm_rss_kb() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmRSS:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  return -1;
}

int usage() {
  std::fprintf(stderr,
               "usage: dds_peer --domain D --run TOKEN --id K (--peers N [--timeout-ms T] | --hold) [--period-ms P]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  long domain = -1, id = -1, peers = 0, timeout_ms = 60000, period_ms = 100;
  std::string run;
  bool hold = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--hold") hold = true;
    else if (a == "--domain" && has_value) domain = std::strtol(argv[++i], nullptr, 10);
    else if (a == "--run" && has_value) run = argv[++i];
    else if (a == "--id" && has_value) id = std::strtol(argv[++i], nullptr, 10);
    else if (a == "--peers" && has_value) peers = std::strtol(argv[++i], nullptr, 10);
    else if (a == "--timeout-ms" && has_value) timeout_ms = std::strtol(argv[++i], nullptr, 10);
    else if (a == "--period-ms" && has_value) period_ms = std::strtol(argv[++i], nullptr, 10);
    else return usage();
  }
  if (domain < 0 || id < 0 || run.empty() || (!hold && peers < 1) || period_ms < 1) return usage();

  const std::string prefix = "peer-" + run + "-";
  const std::string self = prefix + std::to_string(id);
  const auto start = Clock::now();
  const auto deadline = start + milliseconds(timeout_ms);
  try {
    dds::Participant participant(static_cast<std::uint32_t>(domain));
    auto writer = dds::make_writer<msg::RobotState>(participant);
    auto reader = dds::make_reader<msg::RobotState>(participant);
    dds::WaitSet waitset(participant);
    waitset.attach(reader);

    std::set<std::string> seen, seen_done;
    const auto others = static_cast<std::size_t>(peers - 1);
    long seen_all_ms = -1;
    msg::RobotState state{.robot = self, .status = RobotStatus::free};
    auto next_publish = Clock::now();
    while (hold || Clock::now() < deadline) {
      const bool done = !hold && seen.size() >= others;
      if (done && seen_all_ms < 0) {
        seen_all_ms = static_cast<long>(std::chrono::duration_cast<milliseconds>(Clock::now() - start).count());
        state.status = RobotStatus::busy;
        next_publish = Clock::now();  // tell the others at once
      }
      if (Clock::now() >= next_publish) {
        state.time_ms = std::chrono::duration_cast<milliseconds>(Clock::now() - start).count();
        writer.write(state);
        next_publish = Clock::now() + milliseconds(period_ms);
      }
      // Everyone has seen everyone; the others may still wait for this peer's BUSY, written above.
      if (done && seen_done.size() >= others) {
        writer.wait_for_acks(milliseconds(2000));
        std::printf("dds_peer %ld: saw %zu peers after %ld ms, all done after %ld ms, VmRSS %ld kB\n", id,
                    seen.size(), seen_all_ms,
                    static_cast<long>(std::chrono::duration_cast<milliseconds>(Clock::now() - start).count()),
                    vm_rss_kb());
        return 0;
      }
      const auto until = hold ? next_publish : std::min(next_publish, deadline);
      waitset.wait(std::max(milliseconds(0), std::chrono::duration_cast<milliseconds>(until - Clock::now())));
      for (const auto& s : reader.take()) {
        if (s.robot == self || s.robot.rfind(prefix, 0) != 0) continue;
        seen.insert(s.robot);
        if (s.status == RobotStatus::busy) seen_done.insert(s.robot);
      }
    }
    std::printf("dds_peer %ld: deadline passed having seen %zu of %zu peers (%zu done), VmRSS %ld kB\n", id,
                seen.size(), others, seen_done.size(), vm_rss_kb());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_peer %ld: %s\n", id, e.what());
    return 1;
  }
}
