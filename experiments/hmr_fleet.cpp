// hmr_fleet: brings a whole fleet up on this machine, each part its own process (sim_world,
// request_server, one robot_agent per robot), plays a scenario through hmr_load, prints the
// outcome and stops everything. Ctrl-C stops every process it started.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "hmr/command_line.hpp"
#include "hmr/fleet.hpp"

namespace {

namespace fs = std::filesystem;
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct Child {
  std::string name;
  pid_t pid = -1;
};

// Starts `argv` with stdout and stderr into `log`, in the launcher's process group's child group.
Child spawn(const std::string& name, const std::vector<std::string>& argv, const fs::path& log, pid_t& group) {
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed: " + std::string(std::strerror(errno)));
  if (pid == 0) {
    setpgid(0, group);  // 0 for the first child: it founds the group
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
  if (group == 0) group = pid;
  setpgid(pid, group);  // also from the parent, whichever runs first
  return {name, pid};
}

void stop_all(std::vector<Child>& children, pid_t group) {
  if (group > 0) kill(-group, SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  for (auto& c : children) {
    while (c.pid > 0) {
      const pid_t r = waitpid(c.pid, nullptr, WNOHANG);
      if (r == c.pid || r < 0) {
        c.pid = -1;
      } else if (std::chrono::steady_clock::now() > deadline) {
        kill(c.pid, SIGKILL);
        waitpid(c.pid, nullptr, 0);
        c.pid = -1;
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
  }
}

fs::path own_directory() { return fs::canonical("/proc/self/exe").parent_path(); }

}  // namespace

int main(int argc, char** argv) {
  std::string fleet_file = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
  std::string map_file = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  std::string scenario, run_dir = "hmr-run", discovery = "multicast", deadlines = "E-10E";
  std::uint64_t requests = 120, seed = 1, domain = 42, port = 8080, robots_per_class = 0;
  double rtf = 20;
  bool keep_running = false;
  hmr::CommandLine cli("hmr_fleet",
                       "Brings the whole fleet up on this machine: sim_world, request_server and one robot_agent\n"
                       "process per robot over Cyclone DDS; plays a scenario over HTTP with hmr_load and prints\n"
                       "the outcome. Ctrl-C stops every process it started. Logs go to the run folder.");
  cli.option("fleet", "FILE", "Fleet file", fleet_file);
  cli.option("map", "FILE", "Map file", map_file);
  cli.option("robots-per-class", "N", "Start only the first N robots of each class (0: all)", robots_per_class);
  cli.option("scenario", "FILE", "Scenario to play; else requests are generated", scenario);
  cli.option("requests", "N", "Generated requests", requests);
  cli.option("seed", "N", "Seed of the generated requests", seed);
  cli.choice("deadlines", {"E", "2E", "5E-10E", "E-10E"}, "Deadline configuration of generated requests", deadlines);
  cli.option("rtf", "X", "Real-time factor of the simulated world", rtf);
  cli.option("domain", "N", "DDS domain id", domain);
  cli.option("port", "N", "HTTP port of the request server", port);
  cli.choice("discovery", {"multicast", "unicast"}, "Cyclone DDS discovery config (deploy/cyclonedds)", discovery);
  cli.option("run-dir", "DIR", "Folder for logs, the database and the trace", run_dir);
  cli.flag("keep-running", "After the scenario, keep the fleet up until Ctrl-C", keep_running);
  cli.parse_or_exit(argc, argv);

  std::vector<Child> children;
  pid_t group = 0;
  int rc = 0;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    hmr::Fleet fleet = hmr::Fleet::load(fleet_file);
    const fs::path bin = own_directory();
    fs::create_directories(run_dir);
    if (robots_per_class > 0) {
      // A smaller fleet of the same classes, as its own file: every process then agrees on who
      // belongs to it (algorithm 2 counts robots per class).
      for (auto& c : fleet.classes) c.robot_count = std::min<int>(c.robot_count, static_cast<int>(robots_per_class));
      fleet_file = (fs::path(run_dir) / "fleet.json").string();
      std::ofstream(fleet_file) << fleet.to_json().dump(2) << "\n";
    }
    fs::remove(fs::path(run_dir) / "requests.db");
    const std::string uri = "file://" + std::string(HMR_DATA_DIR) + "/cyclonedds/" + discovery + ".xml";
    setenv("CYCLONEDDS_URI", uri.c_str(), 1);
    const std::string dom = std::to_string(domain);

    children.push_back(spawn("sim_world",
                             {(bin / "sim_world").string(), "--fleet", fleet_file, "--map", map_file, "--domain", dom,
                              "--rtf", std::to_string(rtf)},
                             fs::path(run_dir) / "sim_world.log", group));
    children.push_back(spawn("request_server",
                             {(bin / "request_server").string(), "--fleet", fleet_file, "--map", map_file, "--domain",
                              dom, "--port", std::to_string(port), "--db", (fs::path(run_dir) / "requests.db").string(),
                              "--trace", (fs::path(run_dir) / "trace.jsonl").string()},
                             fs::path(run_dir) / "request_server.log", group));
    std::size_t agents = 0;
    for (const hmr::RobotId& id : fleet.robots()) {
      children.push_back(spawn(id.str(),
                               {(bin / "robot_agent").string(), "--robot", id.str(), "--fleet", fleet_file, "--map",
                                map_file, "--domain", dom},
                               fs::path(run_dir) / (id.str() + ".log"), group));
      ++agents;
    }
    std::printf("started sim_world, request_server and %zu robot agents (domain %s, %s discovery, x%.0f); logs in %s\n",
                agents, dom.c_str(), discovery.c_str(), rtf, run_dir.c_str());

    std::vector<std::string> load = {(bin / "hmr_load").string(), "--server", "http://127.0.0.1:" + std::to_string(port),
                                     "--fleet", fleet_file, "--map", map_file, "--wait-robots", std::to_string(agents)};
    if (!scenario.empty()) {
      load.insert(load.end(), {"--scenario", scenario});
    } else {
      load.insert(load.end(), {"--requests", std::to_string(requests), "--seed", std::to_string(seed), "--deadlines",
                               deadlines});
    }
    // hmr_load runs in the foreground, its output on ours.
    const pid_t loader = fork();
    if (loader == 0) {
      std::vector<char*> args;
      for (const auto& a : load) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
    int status = 0;
    while (!g_stop) {
      const pid_t r = waitpid(loader, &status, WNOHANG);
      if (r == loader) break;
      for (const auto& c : children)
        if (waitpid(c.pid, nullptr, WNOHANG) == c.pid) {
          std::fprintf(stderr, "hmr_fleet: %s exited early (see %s/%s.log)\n", c.name.c_str(), run_dir.c_str(),
                       c.name.c_str());
          g_stop = 1;
        }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (g_stop) {
      kill(loader, SIGTERM);
      waitpid(loader, &status, 0);
      rc = 130;
    } else {
      rc = WIFEXITED(status) ? WEXITSTATUS(status) : 1;
      if (keep_running) {
        std::printf("fleet still up; Ctrl-C to stop\n");
        while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(200));
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "hmr_fleet: " << e.what() << "\n";
    rc = 1;
  }
  stop_all(children, group);
  std::printf("stopped %zu processes\n", children.size());
  return rc;
}
