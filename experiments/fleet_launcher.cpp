#include "fleet_launcher.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "hmr/fleet.hpp"
#include "hmr/server/access.hpp"

namespace hmr::launch {

namespace fs = std::filesystem;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

}  // namespace

void install_stop_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

bool stop_requested() { return g_stop != 0; }

fs::path own_directory() { return fs::canonical("/proc/self/exe").parent_path(); }

FleetProcesses::FleetProcesses(const FleetOptions& options, const fs::path& bin_dir)
    : run_dir_(options.run_dir), fleet_file_(options.fleet_file) {
  hmr::Fleet fleet = hmr::Fleet::load(fleet_file_);
  fs::create_directories(run_dir_);
  if (options.robots_per_class > 0) {
    // A smaller fleet of the same classes, as its own file: every process then agrees on who
    // belongs to it (algorithm 2 counts robots per class).
    for (auto& c : fleet.classes) c.robot_count = std::min<int>(c.robot_count, static_cast<int>(options.robots_per_class));
    fleet_file_ = (run_dir_ / "fleet.json").string();
    std::ofstream(fleet_file_) << fleet.to_json().dump(2) << "\n";
  }
  // A fresh run: the server would resume an old queue, and it appends to an old trace only the
  // lines whose seq exceeds that trace's last one, i.e. none of a new database's first ones; the
  // world would resume an old run's clock and bodies.
  for (const char* stale : {"requests.db", "requests.db-wal", "requests.db-shm", "trace.jsonl", "tokens.db",
                            "tokens.db-wal", "tokens.db-shm", "operator.token", "world-state.json"})
    fs::remove(run_dir_ / stale);
  // The server asks for tokens here as everywhere: one operator's, for this run's clients
  // (hmr_load reads the whole trace). Kept in an owner-only file, never on a command line.
  const fs::path tokens_file = run_dir_ / "tokens.db";
  token_ = hmr::server::TokenStore(tokens_file).add(hmr::server::Role::operator_role, "hmr_fleet").token;
  token_file_ = run_dir_ / "operator.token";
  {
    const int fd = open(token_file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (fd < 0 || write(fd, (token_ + "\n").data(), token_.size() + 1) != static_cast<ssize_t>(token_.size() + 1))
      throw std::runtime_error("cannot write " + token_file_.string() + ": " + std::strerror(errno));
    close(fd);
  }
  if (!options.insecure) {
    if (fleet.robot_count() > kMaxSecuredRobots)
      throw std::invalid_argument(std::to_string(fleet.robot_count()) + " robots with DDS Security on one machine: more than " +
                                  std::to_string(kMaxSecuredRobots) +
                                  ", whose secure discovery does not finish here (docs/security.md, \"One machine\"); "
                                  "give --insecure, or --robots-per-class 5");
    dds_security_ = run_dir_ / "dds-security";
    fs::remove_all(dds_security_);
    const fs::path log = run_dir_ / "dds-security.log";
    const int status = run_to_completion({std::string(HMR_DATA_DIR) + "/dds-security/make-fleet-credentials.sh", "--fleet",
                                          fleet_file_, "--out", dds_security_.string(), "--extra", "monitor"},
                                         log);
    if (status != 0) throw std::runtime_error("making the DDS Security credentials failed: see " + log.string());
  }
  const std::string uri = "file://" + std::string(HMR_DATA_DIR) + "/cyclonedds/" + options.discovery + ".xml";
  setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  const std::string domain = std::to_string(options.domain);

  // Every process joins with its own credentials when the run is secured, else says it joins plain.
  const auto secured = [this](std::vector<std::string> argv) {
    if (dds_security_.empty())
      argv.push_back("--insecure");
    else
      argv.insert(argv.end(), {"--dds-security", dds_security_.string()});
    return argv;
  };
  try {
    spawn("sim_world", secured({(bin_dir / "sim_world").string(), "--fleet", fleet_file_, "--map", options.map_file,
                                "--domain", domain, "--rtf", std::to_string(options.rtf), "--record",
                                (run_dir_ / "world-commands.jsonl").string(), "--state",
                                (run_dir_ / "world-state.json").string()}));
    spawn("request_server",
          secured({(bin_dir / "request_server").string(), "--fleet", fleet_file_, "--map", options.map_file, "--domain",
                   domain, "--port", std::to_string(options.port), "--db", (run_dir_ / "requests.db").string(),
                   "--tokens", tokens_file.string(), "--trace", (run_dir_ / "trace.jsonl").string()}));
    for (const hmr::RobotId& id : fleet.robots()) {
      std::vector<std::string> command = {(bin_dir / "robot_agent").string(), "--robot", id.str(), "--fleet",
                                          fleet_file_, "--map", options.map_file, "--domain", domain};
      command.insert(command.end(), options.agent_args.begin(), options.agent_args.end());
      spawn(id.str(), secured(command));
      ++agents_;
    }
  } catch (...) {
    stop();
    throw;
  }
}

FleetProcesses::~FleetProcesses() { stop(); }

namespace {

// In a forked child: stdout and stderr into `log`, then `argv`; never returns.
[[noreturn]] void exec_into_log(const std::vector<std::string>& argv, const fs::path& log) {
  const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    close(fd);
  }
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  execv(args[0], args.data());
  std::fprintf(stderr, "cannot start %s: %s\n", args[0], std::strerror(errno));
  _exit(127);
}

}  // namespace

int run_to_completion(const std::vector<std::string>& argv, const fs::path& log) {
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed: " + std::string(std::strerror(errno)));
  if (pid == 0) {
    exec_into_log(argv, log);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Starts `argv` with stdout and stderr into its log, in the fleet's process group (founded by the
// first child), so one signal to the group reaches every part and none gets the terminal's Ctrl-C.
void FleetProcesses::spawn(const std::string& name, const std::vector<std::string>& argv) {
  const fs::path log = run_dir_ / (name + ".log");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed: " + std::string(std::strerror(errno)));
  if (pid == 0) {
    setpgid(0, group_);  // 0 for the first child: it founds the group
    exec_into_log(argv, log);
  }
  if (group_ == 0) group_ = pid;
  setpgid(pid, group_);  // also from the parent, whichever runs first
  children_.push_back({name, pid, log});
}

std::vector<pid_t> FleetProcesses::agent_pids() const {
  std::vector<pid_t> pids;
  // sim_world and request_server come first, then the agents in fleet order.
  for (std::size_t i = children_.size() - agents_; i < children_.size(); ++i) pids.push_back(children_[i].pid);
  return pids;
}

std::optional<Child> FleetProcesses::exited_child() {
  for (auto& c : children_) {
    if (c.pid > 0 && waitpid(c.pid, nullptr, WNOHANG) == c.pid) {
      Child gone = c;
      c.pid = -1;
      return gone;
    }
  }
  return std::nullopt;
}

namespace {

// Waits for `child` until `deadline`, then kills it.
void reap(Child& child, std::chrono::steady_clock::time_point deadline) {
  while (child.pid > 0) {
    const pid_t r = waitpid(child.pid, nullptr, WNOHANG);
    if (r == child.pid || r < 0) {
      child.pid = -1;
    } else if (std::chrono::steady_clock::now() > deadline) {
      kill(child.pid, SIGKILL);
      waitpid(child.pid, nullptr, 0);
      child.pid = -1;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
}

}  // namespace

std::size_t FleetProcesses::stop() {
  // The request server first: it records a robot whose process goes as failed and rejects what
  // it had on board, so stopping the agents under it would end every run with such rejections.
  for (auto& c : children_)
    if (c.name == "request_server" && c.pid > 0) {
      kill(c.pid, SIGTERM);
      reap(c, std::chrono::steady_clock::now() + std::chrono::seconds(5));
    }
  if (group_ > 0) kill(-group_, SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  for (auto& c : children_) reap(c, deadline);
  group_ = 0;  // the group is gone; a second stop() must not signal a recycled group id
  return children_.size();
}

}  // namespace hmr::launch
