// request_server: the users' interface to the fleet (handheld devices over HTTP). Validates
// requests, keeps the global queue durably in SQLite, offers requests to the robots through a
// FleetLink and records each request's outcome. API: docs/http_api.md.
#include <pthread.h>
#include <signal.h>

#include <cstdint>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <mutex>
#include <future>
#include <optional>
#include <string>

#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/process/command_line.hpp"
#include "hmr/process/stop_signals.hpp"
#include "hmr/server/dds_fleet_link.hpp"
#include "hmr/server/fleet_link.hpp"
#include "hmr/server/http_server.hpp"
#include "hmr/server/request_service.hpp"
#include "hmr/server/request_store.hpp"

namespace {

struct Options {
  std::uint64_t port = 8080;
  std::string bind = "127.0.0.1";
  std::string db = "hmr-requests.db";
  std::string fleet = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
  std::string map = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  std::string trace;
  std::uint64_t http_threads = 64;
  std::uint64_t keep_alive_s = 5;
  std::uint64_t domain = 0;
  bool standalone = false;
};

std::mutex log_mutex;
void log_line(const std::string& message) {
  const std::lock_guard lock(log_mutex);
  std::cerr << "request_server: " << message << std::endl;
}

// The options, or exit 0 on --help and 2 on misuse.
Options parse_options(int argc, char** argv) {
  Options o;
  hmr::CommandLine cli(
      "request_server",
      "The users' HTTP interface to the robot fleet: validates service requests, keeps the global queue\n"
      "durably in an SQLite file, serves their status, the fleet state, the map and the lifecycle trace.\n"
      "Publishes requests to the robots over DDS and records their outcome from the fleet's messages;\n"
      "the fleet clock is sim_world's (continuing from the last time in the database until heard).\n"
      "--standalone runs without DDS (no robots: requests are stored and served, published to no one).\n"
      "API: docs/http_api.md. Stops cleanly on SIGTERM or SIGINT.");
  cli.option("port", "N", "TCP port to listen on (0: any free port, printed at start)", o.port);
  cli.option("bind", "ADDRESS", "Address to listen on (0.0.0.0 for every interface)", o.bind);
  cli.option("db", "FILE", "SQLite database of the request queue, created if missing", o.db);
  cli.option("fleet", "FILE", "Fleet file (robot classes, request types)", o.fleet);
  cli.option("map", "FILE", "Map: our .map text format or a ROS map_server .yaml", o.map);
  cli.option("trace", "FILE", "Also append the lifecycle trace to this JSON Lines file (docs/trace.md)", o.trace);
  cli.option("http-threads", "N", "HTTP worker threads: connections served at once (kept-alive ones hold one)",
             o.http_threads);
  cli.option("keep-alive", "SECONDS", "Idle time before a kept-alive connection is closed", o.keep_alive_s);
  cli.option("domain", "N", "DDS domain id of the fleet (CYCLONEDDS_URI selects the discovery config)", o.domain);
  cli.flag("standalone", "Run without DDS: no robots", o.standalone);
  cli.parse_or_exit(argc, argv);
  if (o.port > 65535) cli.usage_error("--port must be from 0 to 65535");
  if (o.http_threads < 1 || o.http_threads > 4096) cli.usage_error("--http-threads must be from 1 to 4096");
  if (o.keep_alive_s < 1 || o.keep_alive_s > 3600) cli.usage_error("--keep-alive must be from 1 to 3600 seconds");
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_options(argc, argv);
  hmr::block_stop_signals();  // before any thread exists, so every thread inherits the mask

  try {
    const hmr::Map map = hmr::Map::load(o.map);
    const hmr::Fleet fleet = hmr::Fleet::load(o.fleet);
    fleet.check_against(map.distances(), o.fleet);

    hmr::server::RequestStore store(o.db, fleet, map.distances());
    std::unique_ptr<hmr::server::FleetLink> link;
    hmr::server::DdsFleetLink* dds_link = nullptr;
    if (o.standalone) {
      link = std::make_unique<hmr::server::StandaloneLink>(store.last_time());
    } else {
      auto fleet_link = std::make_unique<hmr::server::DdsFleetLink>(static_cast<std::uint32_t>(o.domain), fleet,
                                                                    map.distances(), store.last_time());
      dds_link = fleet_link.get();
      link = std::move(fleet_link);
    }
    hmr::server::ServiceOptions service_options;
    service_options.trace_file = o.trace;
    service_options.log = log_line;
    hmr::server::RequestService service(fleet, map, store, *link, service_options);
    if (dds_link) {
      dds_link->attach(service);
      if (!dds_link->wait_for_world(std::chrono::seconds(5)))
        log_line("no clock from sim_world within 5 s: fleet time counts on from the database's latest");
    }
    const std::size_t republished = service.republish_unresolved();

    hmr::server::HttpOptions http;
    http.bind = o.bind;
    http.port = static_cast<int>(o.port);
    http.threads = o.http_threads;
    http.keep_alive_timeout = std::chrono::seconds(o.keep_alive_s);
    http.log = log_line;
    hmr::server::HttpServer server(service, http);
    const int port = server.start();
    if (!server.wait_until_ready(std::chrono::seconds(10))) throw std::runtime_error("the HTTP server did not start");

    const auto counts = store.counts();
    log_line("listening on http://" + o.bind + ":" + std::to_string(port) + " (db " + o.db + ": " +
             std::to_string(counts.total()) + " requests, " + std::to_string(republished) +
             " unresolved re-published; " +
             (o.standalone ? std::string("standalone, no robots)") : "fleet on DDS domain " + std::to_string(o.domain) + ")"));

    std::promise<std::string> stop;
    hmr::on_stop_signal([&stop](const char* signal) { stop.set_value(signal); });
    log_line("stopping on " + stop.get_future().get());
    server.stop();
    return 0;
  } catch (const std::exception& e) {  // a bad fleet, map or database, or a port in use
    log_line(e.what());
  }
  return 1;
}
