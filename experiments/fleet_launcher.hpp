// Brings a whole fleet up on this machine as separate processes (sim_world, request_server, one
// robot_agent per robot) and stops it again: shared by hmr_fleet and hmr_latency_benchmark, so
// both start the fleet the same way.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace hmr::launch {

struct FleetOptions {
  std::string fleet_file = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
  std::string map_file = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  std::uint64_t robots_per_class = 0;  // 0: every robot of the fleet file
  double rtf = 20;
  std::uint64_t domain = 42;
  std::uint64_t port = 8080;
  std::string discovery = "multicast";  // a config of deploy/cyclonedds/
  std::filesystem::path run_dir = "hmr-run";  // logs, database, trace, the reduced fleet file
  std::vector<std::string> agent_args;        // given to every robot_agent too
  // Unless `insecure`, DDS Security: credentials made for the run's fleet (run_dir/dds-security,
  // by deploy/dds-security/make-fleet-credentials.sh, with a read-only "monitor" for the caller's
  // own participants) and every process joins with its own. A secured fleet of more than
  // kMaxSecuredRobots is refused: on one machine its secure discovery does not finish
  // (docs/security.md, "One machine").
  bool insecure = false;
};

// The most robots whose secured fleet this launcher starts on one machine. Every pair of DDS
// participants runs an authentication handshake, so one machine carries n² of them; with
// Debian's Cyclone DDS 0.10.2 a handshake still unfinished after 100 s crashes its process
// (upstream issue 1548, fixed after 0.10.2). Measured on 2 cores: 20 robots up in 3 s; 40 in
// 100-120 s, or not within 300 s on a busy machine; 80 never, with crashes.
inline constexpr std::size_t kMaxSecuredRobots = 20;

struct Child {
  std::string name;  // "sim_world", "request_server" or the robot id
  pid_t pid = -1;    // -1 once reaped
  std::filesystem::path log;
};

// Ctrl-C and SIGTERM only set a flag that the caller's loops poll: stopping the children is not
// async-signal-safe work. The children are in a process group of their own, so a terminal's
// Ctrl-C reaches only the launcher, which then stops them in order.
void install_stop_handlers();
bool stop_requested();

// The folder of the running executable: the fleet's executables are built next to it.
std::filesystem::path own_directory();

// Runs `argv` to its end, its output into `log`; returns its exit code (128 + signal if killed).
int run_to_completion(const std::vector<std::string>& argv, const std::filesystem::path& log);

class FleetProcesses {
 public:
  // Sets CYCLONEDDS_URI in this process (so its own participants join the fleet's discovery too),
  // starts a fresh run (no database, tokens or trace of an earlier one), issues an operator's
  // token and spawns every process, each
  // with its output in run_dir/<name>.log. Throws, having stopped what it started, on failure.
  FleetProcesses(const FleetOptions& options, const std::filesystem::path& bin_dir);
  ~FleetProcesses();  // stop()
  FleetProcesses(const FleetProcesses&) = delete;
  FleetProcesses& operator=(const FleetProcesses&) = delete;

  // An operator's token for this run's HTTP clients, and the owner-only file holding it
  // (hmr_load --token-file).
  const std::string& token() const { return token_; }
  const std::filesystem::path& token_file() const { return token_file_; }
  // The run's DDS Security credentials folder, empty when the fleet runs plain DDS: the caller
  // joins the domain as "monitor" with dds::join_domain(domain, dds_security(), "monitor").
  const std::filesystem::path& dds_security() const { return dds_security_; }
  // The fleet file every process was given: the reduced one with robots_per_class.
  const std::string& fleet_file() const { return fleet_file_; }
  const std::vector<Child>& children() const { return children_; }
  std::vector<pid_t> agent_pids() const;
  std::size_t agent_count() const { return agents_; }

  // A child that has exited since the last call (reaped), if any: a fleet missing a part is broken.
  std::optional<Child> exited_child();
  // SIGTERM to the group, SIGKILL to what is left after 5 s; returns how many processes it started.
  std::size_t stop();

 private:
  void spawn(const std::string& name, const std::vector<std::string>& argv);

  std::filesystem::path run_dir_;
  std::string fleet_file_;
  std::string token_;
  std::filesystem::path token_file_;
  std::filesystem::path dds_security_;
  std::vector<Child> children_;
  pid_t group_ = 0;  // the first child's pid, once it exists
  std::size_t agents_ = 0;
};

}  // namespace hmr::launch
