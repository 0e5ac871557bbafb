// hmr_fleet: brings a whole fleet up on this machine, each part its own process (sim_world,
// request_server, one robot_agent per robot), plays a scenario through hmr_load, prints the
// outcome and stops everything. Ctrl-C stops every process it started.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <optional>
#include <thread>
#include <vector>

#include "fleet_launcher.hpp"
#include "hmr/process/command_line.hpp"
#include "hmr/travel_model.hpp"

namespace fs = std::filesystem;

namespace {

struct Options {
  hmr::launch::FleetOptions launch;
  std::string scenario, run_dir = "hmr-run", deadlines = "E-10E", travel = "learned", idle_wait = "spread", monitor = "on";
  std::string urgent_legs = "on";
  std::string bound_sum = "quadrature", allocator = "hmr-odta", floor;
  double hard_margin = -1, bound_quantile = hmr::TravelEstimator::Options{}.bound_quantile;
  std::uint64_t requests = 120, seed = 1;
  std::string max_gap_s;  // empty: hmr_load's default
  bool keep_running = false;
};

// The options, or exit 0 on --help and 2 on misuse.
Options parse_options(int argc, char** argv) {
  Options o;
  hmr::launch::FleetOptions& launch = o.launch;
  hmr::CommandLine cli("hmr_fleet",
                       "Brings the whole fleet up on this machine: sim_world, request_server and one robot_agent\n"
                       "process per robot over Cyclone DDS; plays a scenario over HTTP with hmr_load and prints\n"
                       "the outcome. Ctrl-C stops every process it started. Logs go to the run folder.");
  cli.option("fleet", "FILE", "Fleet file", launch.fleet_file);
  cli.option("map", "FILE", "Map file", launch.map_file);
  cli.option("robots-per-class", "N", "Start only the first N robots of each class (0: all)", launch.robots_per_class);
  cli.option("scenario", "FILE", "Scenario to play; else requests are generated", o.scenario);
  cli.option("requests", "N", "Generated requests", o.requests);
  cli.option("max-gap-s", "S", "Generated requests arrive with uniform gaps in [0, S] seconds of fleet time (hmr_load --max-gap-s;\n"
             "      default 10)", o.max_gap_s);
  cli.option("seed", "N", "Seed of the generated requests", o.seed);
  cli.choice("deadlines", {"E", "2E", "5E-10E", "E-10E"}, "Deadline configuration of generated requests", o.deadlines);
  cli.option("rtf", "X", "Real-time factor of the simulated world", launch.rtf);
  cli.option("domain", "N", "DDS domain id", launch.domain);
  cli.option("port", "N", "HTTP port of the request server", launch.port);
  cli.choice("discovery", {"multicast", "unicast"}, "Cyclone DDS discovery config (deploy/cyclonedds)", launch.discovery);
  cli.flag("insecure",
           "Plain DDS. Without it the fleet runs with DDS Security: credentials made for the run, every process\n"
           "      joins authenticated, data encrypted, writes access-controlled (docs/security.md); on one machine\n"
           "      only up to 20 robots (--robots-per-class 5), as more do not finish their secure discovery",
           launch.insecure);
  cli.choice("allocator", {"hmr-odta", "hmr-odta+"}, "The agents' allocator (robot_agent --allocator)", o.allocator);
  cli.choice("travel", {"learned", "fleet", "nominal"}, "The agents' leg times (robot_agent --travel)", o.travel);
  cli.choice("idle-wait", {"stay", "spread"}, "Where free robots wait (robot_agent --idle-wait)", o.idle_wait);
  cli.choice("monitor", {"on", "off"}, "The agents' execution monitoring (robot_agent --monitor)", o.monitor);
  cli.choice("urgent-legs", {"on", "off"}, "Right of way for legs whose hard deadline is at risk (robot_agent --urgent-legs)",
             o.urgent_legs);
  cli.option("hard-margin-s", "S", "The agents' hard deadline margin; negative: the fleet file's (robot_agent --hard-margin-s)",
             o.hard_margin);
  cli.option("bound-quantile", "Q", "The agents' quantile of leg times hard deadlines hold for (robot_agent --bound-quantile)",
             o.bound_quantile);
  cli.choice("bound-sum", {"linear", "quadrature"}, "How the agents add leg bounds up for hard deadlines (robot_agent --bound-sum)",
             o.bound_sum);
  cli.option("floor", "FILE",
             "Floor model of the in-process prediction printed beside the live outcome (hmr_fit_floor);\n"
             "      empty: floor-<name>.json beside a fleet file fleet-<name>.json, when there is one; 'none': no prediction",
             o.floor);
  cli.option("run-dir", "DIR", "Folder for logs, the database and the trace", o.run_dir);
  cli.flag("keep-running", "After the scenario, keep the fleet up until Ctrl-C", o.keep_running);
  cli.parse_or_exit(argc, argv);
  launch.run_dir = o.run_dir;
  if (const fs::path fleet_file(launch.fleet_file); o.floor.empty() && fleet_file.filename().string().starts_with("fleet-")) {
    const fs::path beside = fleet_file.parent_path() / ("floor-" + fleet_file.filename().string().substr(6));
    if (fs::exists(beside)) o.floor = beside.string();
  }
  if (o.floor == "none") o.floor.clear();
  launch.agent_args = {"--allocator", o.allocator, "--travel", o.travel, "--idle-wait", o.idle_wait, "--monitor", o.monitor,
                       "--urgent-legs", o.urgent_legs,
                       "--hard-margin-s", std::to_string(o.hard_margin), "--bound-quantile",
                       std::to_string(o.bound_quantile), "--bound-sum", o.bound_sum};
  return o;
}

// hmr_load against the fleet's server, once every robot of it is seen.
std::vector<std::string> loader_command(const Options& o, const fs::path& bin,
                                        const hmr::launch::FleetProcesses& fleet) {
  std::vector<std::string> load = {(bin / "hmr_load").string(), "--server",
                                   "http://127.0.0.1:" + std::to_string(o.launch.port), "--token-file",
                                   fleet.token_file().string(), "--fleet", fleet.fleet_file(),
                                   "--map", o.launch.map_file, "--wait-robots", std::to_string(fleet.agent_count()),
                                   "--promise"};
  if (!o.floor.empty())
    load.insert(load.end(),
                {"--floor", o.floor, "--allocator", o.allocator, "--idle-wait", o.idle_wait, "--bound-sum", o.bound_sum});
  if (!o.scenario.empty()) {
    load.insert(load.end(), {"--scenario", o.scenario});
  } else {
    load.insert(load.end(), {"--requests", std::to_string(o.requests), "--seed", std::to_string(o.seed),
                             "--deadlines", o.deadlines});
    if (!o.max_gap_s.empty()) load.insert(load.end(), {"--max-gap-s", o.max_gap_s});
  }
  return load;
}

// hmr_load runs in the foreground, its output on ours.
pid_t start_loader(const std::vector<std::string>& command) {
  const pid_t loader = fork();
  if (loader == 0) {
    std::vector<char*> args;
    for (const auto& a : command) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  return loader;
}

// The loader's exit code; nothing when Ctrl-C or a fleet process exiting early cut it short
// (the loader is then stopped).
std::optional<int> wait_for_loader(pid_t loader, hmr::launch::FleetProcesses& fleet) {
  int status = 0;
  bool broken = false;
  while (!hmr::launch::stop_requested() && !broken) {
    const pid_t r = waitpid(loader, &status, WNOHANG);
    if (r == loader) break;
    if (const auto gone = fleet.exited_child()) {
      std::fprintf(stderr, "hmr_fleet: %s exited early (see %s)\n", gone->name.c_str(), gone->log.c_str());
      broken = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (hmr::launch::stop_requested() || broken) {
    kill(loader, SIGTERM);
    waitpid(loader, &status, 0);
    return std::nullopt;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_options(argc, argv);
  std::optional<hmr::launch::FleetProcesses> fleet;
  int rc = 0;
  hmr::launch::install_stop_handlers();
  try {
    const fs::path bin = hmr::launch::own_directory();
    fleet.emplace(o.launch, bin);
    std::printf("started sim_world, request_server and %zu robot agents (domain %llu, %s discovery, %s, x%.0f); logs in %s\n",
                fleet->agent_count(), static_cast<unsigned long long>(o.launch.domain), o.launch.discovery.c_str(),
                o.launch.insecure ? "plain DDS" : "DDS Security", o.launch.rtf, o.run_dir.c_str());
    std::fflush(stdout);  // before hmr_load's output, also into a file or pipe

    const std::optional<int> loaded = wait_for_loader(start_loader(loader_command(o, bin, *fleet)), *fleet);
    rc = loaded.value_or(130);
    if (loaded && o.keep_running) {
      std::printf("fleet still up; Ctrl-C to stop\n");
      while (!hmr::launch::stop_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  } catch (const std::exception& e) {
    std::cerr << "hmr_fleet: " << e.what() << "\n";
    rc = 1;
  }
  const std::size_t stopped = fleet ? fleet->stop() : 0;
  std::printf("stopped %zu processes\n", stopped);
  return rc;
}
