// A whole fleet for tests: sim_world, request_server and one robot_agent process per robot, over
// real Cyclone DDS (plain: --insecure; the DDS Security tests start their own processes) (the domain of the test process's slot, test_slot.hpp; unicast discovery on
// loopback, or multicast where it works) and real HTTP (the slot's first port). Shared by the
// fleet test suites so that they start the fleet one way; one fleet at a time per process.
#pragma once

#include <fcntl.h>
#include <sched.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <exception>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "hmr/fleet.hpp"
#include "multicast_probe.hpp"
#include "process_harness.hpp"
#include "test_slot.hpp"

// After Eigen-free headers only: httplib pulls in <resolv.h> (see experiments/hmr_load.cpp).
// A test including this header must include any Eigen-using header before it.
#include <httplib.h>

namespace hmr::test {

// A fleet of `per_class` robots of each of the paper's classes, written for this test.
inline std::filesystem::path small_fleet(const std::filesystem::path& dir, int per_class) {
  Fleet fleet = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  for (auto& c : fleet.classes) c.robot_count = per_class;
  const auto path = dir / "fleet.json";
  std::ofstream(path) << fleet.to_json().dump(2);
  return path;
}

// Which of deploy/cyclonedds's configs a test fleet discovers itself with.
enum class Discovery {
  // unicast.xml: loopback only, so the test meets no other fleet on this machine or network.
  unicast,
  // multicast.xml, as README command 1 runs the fleet, where the kernel passes multicast; else
  // unicast.xml. For the 80-agent fleet: on a slow 2-core machine its 82 processes found each
  // other by multicast in about a minute, by unicast in under two (every announcement, heartbeat
  // and acknowledgement goes to each peer apart; docs/protocol.md, "Discovery configs").
  multicast_where_it_works,
  // multicast.xml, always: for fleets on a network of namespaces of their own (netns_prefix).
  multicast,
};

// How a test fleet starts, beyond its size and clock.
struct FleetOptions {
  std::vector<std::string> agent_args = {};  // more options for every robot_agent (its planning settings, say)
  Discovery discovery = Discovery::unicast;
  bool world_later = false;  // sim_world only on start_world(): the agents wait for its clock
  // Each process in a network namespace of its own, <netns_prefix>-<name> (names: world,
  // server, and each robot's id), made beforehand (tests/faults/split_network.sh). This test
  // process reaches the server's HTTP from within its namespace (in_server_network).
  std::string netns_prefix = {};
};

// Runs `fn` on a thread of its own in network namespace `name` (/run/netns/<name>): sockets it
// opens are that namespace's. Throws if the namespace cannot be entered.
inline void in_netns(const std::string& name, const std::function<void()>& fn) {
  std::exception_ptr failure;
  std::thread thread([&] {
    try {
      const int fd = ::open(("/run/netns/" + name).c_str(), O_RDONLY | O_CLOEXEC);
      if (fd < 0 || ::setns(fd, CLONE_NEWNET) != 0)
        throw std::runtime_error("cannot enter network namespace " + name + ": " + std::strerror(errno));
      ::close(fd);
      fn();
    } catch (...) {
      failure = std::current_exception();
    }
  });
  thread.join();
  if (failure) std::rethrow_exception(failure);
}

// Where program `name` is among the system's folders (ip and bridge of iproute2, nsenter of
// util-linux), or "".
inline std::string system_program(const std::string& name) {
  for (const char* dir : {"/usr/sbin/", "/sbin/", "/usr/bin/", "/bin/"})
    if (const std::string path = dir + name; ::access(path.c_str(), X_OK) == 0) return path;
  return {};
}

class RunningFleet {
 public:
  using json = nlohmann::json;

  RunningFleet(const std::string& name, int per_class, double rtf, FleetOptions options = {})
      : port_(test_slot().port()), domain_(std::to_string(test_slot().domain())), rtf_(rtf) {
    dir_ = test_dir(name);
    fleet_file_ = small_fleet(dir_, per_class);
    discovery_config_ = "unicast.xml";
    if (options.discovery == Discovery::multicast) {
      discovery_config_ = "multicast.xml";
    } else if (options.discovery == Discovery::multicast_where_it_works) {
      if (const std::string why = multicast_unavailable(); why.empty())
        discovery_config_ = "multicast.xml";
      else
        std::cout << name << ": multicast does not work here (" << why << "), discovery by unicast\n";
    }
    env_ = {"CYCLONEDDS_URI=file://" + std::string(HMR_DATA_DIR) + "/cyclonedds/" + discovery_config_};
    const auto bin = bin_dir();
    netns_prefix_ = options.netns_prefix;
    // Tokens on, as in every deployment: one operator's, for the tests' client and any hmr_load
    // started with env() ($HMR_TOKEN).
    token_ = issue_token(bin / "request_server", dir_ / "tokens.db", "operator", "fleet-test", dir_ / "token-add.log");
    if (token_.empty()) throw std::runtime_error("request_server token add failed: see " + (dir_ / "token-add.log").string());
    env_.push_back("HMR_TOKEN=" + token_);
    if (!options.world_later) start_world();
    start_server();
    fleet_ = Fleet::load(fleet_file_);
    for (const RobotId& id : fleet_.robots()) {
      std::vector<std::string> argv{(bin / "robot_agent").string(), "--robot", id.str(), "--fleet", fleet_file_.string(),
                                    "--domain", domain_, "--insecure"};
      argv.insert(argv.end(), options.agent_args.begin(), options.agent_args.end());
      agents_.push_back(std::make_unique<ChildProcess>(in_own_netns(id.str(), argv), dir_ / (id.str() + ".log"), env_));
    }
  }

  // The server first: agents stopping under a live server would be traced as robot failures,
  // which would clutter the run folder's trace for anyone reading it after a failure.
  ~RunningFleet() {
    if (server_) server_->stop();
  }
  RunningFleet(const RunningFleet&) = delete;
  RunningFleet& operator=(const RunningFleet&) = delete;

  const Fleet& fleet() const { return fleet_; }
  const std::filesystem::path& fleet_file() const { return fleet_file_; }
  const std::filesystem::path& dir() const { return dir_; }
  const std::vector<std::string>& env() const { return env_; }  // for more processes on this fleet
  int port() const { return port_; }
  const std::string& token() const { return token_; }  // the operator's
  const std::string& discovery_config() const { return discovery_config_; }  // unicast.xml or multicast.xml
  // The agents' process ids, in the fleet's robot order.
  std::vector<pid_t> agent_pids() const {
    std::vector<pid_t> pids;
    for (const auto& a : agents_) pids.push_back(a->pid());
    return pids;
  }

  // Called by the constructor unless FleetOptions::world_later; again after kill_world(), when
  // the world resumes from its state file (world_state_file()). Each start logs to its own file
  // (sim_world.log, sim_world.2.log, ...).
  void start_world() {
    const auto log = dir_ / (world_starts_ == 0 ? std::string("sim_world.log")
                                                : "sim_world." + std::to_string(world_starts_ + 1) + ".log");
    ++world_starts_;
    world_ = std::make_unique<ChildProcess>(
        in_own_netns("world", {(bin_dir() / "sim_world").string(), "--fleet", fleet_file_.string(), "--domain", domain_,
                               "--rtf", std::to_string(rtf_), "--state", world_state_file().string(), "--insecure"}),
        log, env_);
  }
  // SIGKILL, as a crash of the world's process.
  void kill_world() { world_->kill_hard(); }
  std::filesystem::path world_state_file() const { return dir_ / "world-state.json"; }

  // (Re)starts the request server on this fleet's database, trace file and port. Each start
  // logs to its own file (request_server.log, request_server.2.log, ...), so a restart keeps
  // what the previous server wrote.
  void start_server() {
    const auto log = dir_ / (server_logs_.empty() ? std::string("request_server.log")
                                                  : "request_server." + std::to_string(server_logs_.size() + 1) + ".log");
    server_logs_.push_back(log);
    server_ = std::make_unique<ChildProcess>(
        in_own_netns("server", {(bin_dir() / "request_server").string(), "--fleet", fleet_file_.string(), "--domain",
                                domain_, "--port", std::to_string(port_), "--db", (dir_ / "requests.db").string(),
                                "--tokens", (dir_ / "tokens.db").string(), "--trace", (dir_ / "trace.jsonl").string(),
                                "--insecure"}),
        log, env_);
  }
  // SIGKILL: the server gets no chance to finish a request, flush or close anything, as in a
  // crash or a power cut of its process.
  void kill_server() { server_->kill_hard(); }
  // The server answers HTTP (after a start or restart) within the deadline.
  bool server_ready(std::chrono::milliseconds timeout) const {
    bool ready = false;
    in_server_network([&] {
      auto http = client();
      ready = eventually(
          [&] {
            const auto r = http.Get("/healthz");
            return r && r->status == 200;
          },
          timeout, std::chrono::milliseconds(100));
    });
    return ready;
  }
  // Runs `fn` where the server's port is reached: here, or in its namespace (netns_prefix).
  void in_server_network(const std::function<void()>& fn) const {
    if (netns_prefix_.empty()) fn();
    else in_netns(netns_prefix_ + "-server", fn);
  }

  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_bearer_token_auth(token_.c_str());
    c.set_tcp_nodelay(true);
    c.set_keep_alive(true);
    return c;
  }
  // Every robot is alive at the server and sees every other (the fleet has discovered itself:
  // /healthz) within the deadline.
  bool up(std::chrono::milliseconds timeout) {
    return eventually(
        [&] {
          const json health = get("/healthz");
          return !health.is_null() && health.value("robots_alive", std::size_t{0}) == fleet_.robot_count() &&
                 health.value("robots_seeing_all", std::size_t{0}) == fleet_.robot_count();
        },
        timeout, std::chrono::milliseconds(200));
  }
  // The body of a 200 answer, or null.
  json get(const std::string& path) {
    json body;
    in_server_network([&] {
      auto http = client();
      const auto r = http.Get(path);
      if (r && r->status == 200) body = json::parse(r->body);
    });
    return body;
  }
  // The server's whole trace (GET /api/v1/trace), in seq order.
  std::vector<json> http_trace() {
    std::vector<json> lines;
    in_server_network([&] {
      auto http = client();
      const auto r = http.Get("/api/v1/trace?limit=100000");
      if (!r || r->status != 200) return;
      std::istringstream in(r->body);
      for (std::string line; std::getline(in, line);) lines.push_back(json::parse(line));
    });
    return lines;
  }
  // The --trace file's lines. A crash may cut the last line it was writing (docs/trace.md): with
  // `skip_cut_lines` such lines are left out, otherwise any line that is not JSON throws.
  std::vector<json> trace(bool skip_cut_lines = false) const {
    std::vector<json> lines;
    std::ifstream in(dir_ / "trace.jsonl");
    for (std::string line; std::getline(in, line);) {
      json j = json::parse(line, nullptr, !skip_cut_lines);
      if (!j.is_discarded()) lines.push_back(std::move(j));
    }
    return lines;
  }
  // Names of the fleet's processes that have exited (none should, unless a test stops them).
  std::vector<std::string> exited() {
    std::vector<std::string> gone;
    if (world_ && !world_->running()) gone.push_back("sim_world");
    if (!server_->running()) gone.push_back("request_server");
    for (std::size_t i = 0; i < agents_.size(); ++i)
      if (!agents_[i]->running()) gone.push_back(fleet_.robots()[i].str());
    return gone;
  }
  std::string logs() const {
    std::string all = "--- sim_world\n" + (world_ ? world_->log() : "(not started)\n");
    for (const auto& path : server_logs_) {
      std::ifstream in(path);
      std::stringstream s;
      s << in.rdbuf();
      all += "--- " + path.filename().string() + "\n" + s.str();
    }
    for (const auto& a : agents_) all += "--- agent\n" + a->log();
    return all;
  }

 private:
  // `argv` as run in the process's own network namespace, when the fleet has them.
  std::vector<std::string> in_own_netns(const std::string& name, std::vector<std::string> argv) const {
    if (netns_prefix_.empty()) return argv;
    // nsenter enters the namespace's network alone; `ip netns exec` also remounts / (not in a chroot).
    std::vector<std::string> wrapped{system_program("nsenter"), "--net=/run/netns/" + netns_prefix_ + "-" + name};
    wrapped.insert(wrapped.end(), argv.begin(), argv.end());
    return wrapped;
  }

  std::string netns_prefix_;
  int port_;
  std::string domain_;
  std::string token_;  // an operator's, issued before the server starts
  double rtf_;
  std::filesystem::path dir_, fleet_file_;
  std::string discovery_config_;
  std::vector<std::string> env_;
  Fleet fleet_;
  std::unique_ptr<ChildProcess> world_, server_;
  std::vector<std::filesystem::path> server_logs_;
  int world_starts_ = 0;
  std::vector<std::unique_ptr<ChildProcess>> agents_;
};

}  // namespace hmr::test
