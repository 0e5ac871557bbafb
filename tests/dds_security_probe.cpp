// A process of the DDS Security tests: one participant on a domain, with the credentials of NAME
// in DIR or none ("-"), doing one thing and printing what happened, one line each:
//   dds_security_probe DOMAIN DIR|- NAME writers TOPIC[@PARTITION]...   "TOPIC allowed|denied"
//   dds_security_probe DOMAIN DIR|- NAME write-award ID SECONDS          "matched N", "wrote ID"
//   dds_security_probe DOMAIN DIR|- NAME read-awards SECONDS             "award ID" per award
// Cyclone applies one security configuration per domain in a process, so each identity of a
// test is a process of its own, as in a deployment.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <thread>

#include "hmr/dds/topics.hpp"

namespace {

using namespace hmr;
using Clock = std::chrono::steady_clock;

template <class M>
void try_writer(dds::Participant& p, const std::string& partition) {
  if (partition.empty())
    (void)dds::make_writer<M>(p);
  else
    (void)dds::make_writer<M>(p, partition);
}

const std::map<std::string, std::function<void(dds::Participant&, const std::string&)>> kWriters = {
    {"hmr/requests", try_writer<msg::ServiceRequest>},   {"hmr/cancels", try_writer<msg::RequestCancel>},
    {"hmr/awards", try_writer<msg::Award>},              {"hmr/task_events", try_writer<msg::TaskEvent>},
    {"hmr/clock", try_writer<msg::Clock>},               {"hmr/motion_commands", try_writer<msg::MotionCommand>},
    {"hmr/world_robots", try_writer<msg::WorldRobot>},   {"hmr/bids", try_writer<msg::Bid>},
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: dds_security_probe DOMAIN DIR|- NAME writers|write-award|read-awards ...\n");
    return 2;
  }
  const auto domain = static_cast<std::uint32_t>(std::stoul(argv[1]));
  const std::string dir = argv[2], name = argv[3], action = argv[4];
  try {
    std::optional<dds::Participant> participant;
    if (dir == "-")
      participant.emplace(domain);
    else
      participant.emplace(domain, dds::SecurityFiles::of(dir, name));
    if (action == "writers") {
      for (int i = 5; i < argc; ++i) {
        const std::string arg = argv[i];
        const auto at = arg.find('@');
        const std::string topic = arg.substr(0, at), partition = at == std::string::npos ? "" : arg.substr(at + 1);
        try {
          kWriters.at(topic)(*participant, partition);
          std::printf("%s allowed\n", arg.c_str());
        } catch (const dds::Error&) {
          std::printf("%s denied\n", arg.c_str());
        }
      }
      return 0;
    }
    const double seconds = std::stod(argv[action == "write-award" ? 6 : 5]);
    const auto until = Clock::now() + std::chrono::duration<double>(seconds);
    if (action == "write-award") {
      auto writer = dds::make_writer<msg::Award>(*participant);
      while (writer.matched_readers() == 0 && Clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      std::printf("matched %zu\n", writer.matched_readers());
      writer.write({std::stoll(argv[5]), 0, name, name, msg::AwardState::ASSIGNED, Infeasibility::none, 1000});
      writer.wait_for_acks(std::chrono::milliseconds(2000));
      std::printf("wrote %s\n", argv[5]);
      std::fflush(stdout);
      return 0;
    }
    if (action == "read-awards") {
      auto reader = dds::make_reader<msg::Award>(*participant);
      std::printf("reading\n");
      std::fflush(stdout);
      while (Clock::now() < until) {
        for (const msg::Award& a : reader.take()) {
          std::printf("award %lld\n", static_cast<long long>(a.request_id));
          std::fflush(stdout);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      return 0;
    }
  } catch (const std::exception& e) {
    std::printf("failed: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "dds_security_probe: unknown action %s\n", action.c_str());
  return 2;
}
