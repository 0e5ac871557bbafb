// request_server: the users' interface to the fleet (handheld devices over HTTP). Validates
// requests, keeps the global queue durably in SQLite, offers requests to the robots through a
// FleetLink and records each request's outcome. API: docs/http_api.md.
#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <exception>
#include <iostream>
#include <mutex>
#include <future>
#include <optional>
#include <string>
#include <string_view>

#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/process/command_line.hpp"
#include "hmr/process/dds_security_option.hpp"
#include "hmr/process/memory.hpp"
#include "hmr/process/service_manager.hpp"
#include "hmr/process/stop_signals.hpp"
#include "hmr/server/access.hpp"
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
  std::string tokens = "hmr-tokens.db";
  std::string tls_cert, tls_key;
  hmr::DdsJoin dds;
  bool no_auth = false;
  std::string fleet = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
  std::string map = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  std::string trace;
  std::string web_root = std::string(HMR_DATA_DIR) + "/web";
  std::uint64_t max_connections = 512;
  std::uint64_t max_in_flight = 64;
  std::uint64_t max_event_streams = 64;
  std::uint64_t keep_alive_s = 5;
  std::uint64_t domain = 0;
  bool standalone = false;
};

std::mutex log_mutex;
void log_line(const std::string& message, hmr::LogPriority priority) {
  const std::lock_guard lock(log_mutex);
  std::cerr << hmr::log_prefix(priority) << "request_server: " << message << std::endl;
}
void log_line(const std::string& message) { log_line(message, hmr::LogPriority::info); }
void log_warning(const std::string& message) { log_line(message, hmr::LogPriority::warning); }

// What `systemctl status` says of the server: the queue (read from the database, so a database
// that no longer answers stops the status and the watchdog with it) and the robots.
std::string service_status(const hmr::server::RequestStore& store, const hmr::server::RequestService& service,
                           const std::string& endpoint) {
  using hmr::server::RequestStatus;
  const auto counts = store.counts();
  const auto view = service.fleet_view();
  return "serving " + endpoint + ": " + std::to_string(counts.total()) + " requests (" +
         std::to_string(counts.of(RequestStatus::pending)) + " pending, " +
         std::to_string(counts.of(RequestStatus::in_progress)) + " in progress), " + std::to_string(view.alive) +
         " robots alive, " + std::to_string(service.robots_reporting()) + " reporting";
}

bool is_loopback(std::string_view address) {
  return address == "localhost" || address == "::1" || address.substr(0, 4) == "127.";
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
      "Every endpoint but /healthz asks for a bearer token from --tokens: issue one with\n"
      "`request_server token add --role operator --name NAME` (`request_server token --help`).\n"
      "API: docs/http_api.md; credentials: docs/security.md. Stops cleanly on SIGTERM or SIGINT.\n"
      "Under systemd (Type=notify) it is ready once it listens with its database open, and feeds the\n"
      "unit's watchdog from its main thread, which reads the database (docs/deployment.md).");
  cli.option("port", "N", "TCP port to listen on (0: any free port, printed at start)", o.port);
  cli.option("bind", "ADDRESS", "Address to listen on (0.0.0.0 for every interface)", o.bind);
  cli.option("db", "FILE", "SQLite database of the request queue, created if missing", o.db);
  cli.option("tokens", "FILE", "SQLite file of the API's bearer tokens (only hashes), created if missing", o.tokens);
  cli.option("tls-cert", "FILE", "Serve HTTPS with this certificate chain (PEM; deploy/tls/make-bench-certs.sh)",
             o.tls_cert);
  cli.option("tls-key", "FILE", "The certificate's private key (PEM)", o.tls_key);
  cli.flag("no-auth", "Serve without tokens, everyone as an operator: only with a loopback --bind", o.no_auth);
  cli.option("fleet", "FILE", "Fleet file (robot classes, request types)", o.fleet);
  cli.option("map", "FILE", "Map: our .map text format or a ROS map_server .yaml", o.map);
  cli.option("trace", "FILE", "Also append the lifecycle trace to this JSON Lines file (docs/trace.md)", o.trace);
  cli.option("web-root", "DIR", "The dashboard's static files, served at / ('' for no dashboard; docs/operations.md)",
             o.web_root);
  cli.option("max-connections", "N", "Open connections served, a thread each; past them 503 (Retry-After) and close",
             o.max_connections);
  cli.option("max-in-flight", "N", "Requests handled at once; past them 503 (Retry-After)", o.max_in_flight);
  cli.option("max-event-streams", "N", "Open /api/v1/events streams (dashboards); past them 503 (Retry-After)",
             o.max_event_streams);
  cli.option("keep-alive", "SECONDS", "Idle time before a kept-alive connection is closed", o.keep_alive_s);
  cli.option("domain", "N", "DDS domain id of the fleet (CYCLONEDDS_URI selects the discovery config)", o.domain);
  hmr::add_dds_join_options(cli, "request_server", o.dds);
  cli.flag("standalone", "Run without DDS: no robots", o.standalone);
  cli.parse_or_exit(argc, argv);
  if (!o.standalone) hmr::require_dds_join_choice(cli, o.dds);  // --standalone joins no domain
  if (o.port > 65535) cli.usage_error("--port must be from 0 to 65535");
  // Debian's cpp-httplib waits on sockets with select(), which takes descriptors below 1024 only.
  if (o.max_connections < 1 || o.max_connections > 900) cli.usage_error("--max-connections must be from 1 to 900");
  if (o.max_in_flight < 1 || o.max_in_flight > 4096) cli.usage_error("--max-in-flight must be from 1 to 4096");
  if (o.max_event_streams < 1 || o.max_event_streams >= o.max_connections)
    cli.usage_error("--max-event-streams must be from 1 to one less than --max-connections (each holds a connection)");
  if (o.keep_alive_s < 1 || o.keep_alive_s > 3600) cli.usage_error("--keep-alive must be from 1 to 3600 seconds");
  if (o.tls_cert.empty() != o.tls_key.empty()) cli.usage_error("--tls-cert and --tls-key go together");
  if (o.tls_cert.empty() && !is_loopback(o.bind))
    cli.usage_error("plain HTTP would carry tokens and requests readable on the network: it is served only on a "
                    "loopback --bind; give --tls-cert and --tls-key (docs/security.md)");
  if (o.no_auth && !is_loopback(o.bind))
    cli.usage_error("--no-auth serves anyone who can connect: it is refused unless --bind is a loopback address");
  return o;
}

// `request_server token add|list|revoke`: issuing and revoking the API's credentials.
int token_command(int argc, char** argv) {
  const std::string verb = argc > 2 ? argv[2] : "";
  const std::string program = "request_server token" + (verb.empty() || verb[0] == '-' ? "" : " " + verb);
  std::string file = "hmr-tokens.db", role_text, name, target;
  hmr::CommandLine cli(program.c_str(),
                       "Issues, lists and revokes the bearer tokens of the HTTP API (docs/security.md):\n"
                       "  request_server token add --role device|operator|viewer --name NAME\n"
                       "      prints the new token once on stdout (only its hash is kept)\n"
                       "  request_server token list\n"
                       "  request_server token revoke ID|NAME   (a name revokes every live token of it)\n"
                       "A running server sees the change from its next request.");
  cli.option("tokens", "FILE", "The server's token file (request_server --tokens)", file);
  if (verb == "add") {
    cli.option("role", "ROLE", "device (a handheld: its own requests), operator (everything), viewer (read only)",
               role_text);
    cli.option("name", "NAME", "Who holds it, e.g. ward3-handheld: a device's requests are those under its name", name);
  } else if (verb == "revoke") {
    cli.positional("ID|NAME", "The token's id (token list), or a name: all its live tokens", target, true);
  } else if (verb != "list") {
    if (verb == "--help" || verb == "-h") {
      std::printf("%s", cli.usage().c_str());
      return 0;
    }
    cli.usage_error(verb.empty() ? "say add, list or revoke" : "'" + verb + "' is not add, list or revoke");
  }
  cli.parse_or_exit(argc - 2, argv + 2);
  try {
    hmr::server::TokenStore store(file);
    if (verb == "add") {
      const auto role = hmr::server::parse_role(role_text);
      if (!role) cli.usage_error("--role must be device, operator or viewer");
      if (const std::string why = hmr::server::check_token_name(name); !why.empty())
        cli.usage_error("--name " + why);
      const auto issued = store.add(*role, name);
      std::printf("%s\n", issued.token.c_str());
      std::fprintf(stderr, "request_server: token %lld for '%s' (%s) added to %s; it is shown only now\n",
                   static_cast<long long>(issued.info.credential.token_id), name.c_str(), role_text.c_str(),
                   file.c_str());
      return 0;
    }
    const auto when = [](const std::optional<std::int64_t>& unix_s) {
      if (!unix_s) return std::string("-");
      const std::time_t t = static_cast<std::time_t>(*unix_s);
      std::tm utc{};
      gmtime_r(&t, &utc);
      char text[32];
      std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S", &utc);
      return std::string(text);
    };
    if (verb == "list") {
      std::printf("%-5s %-24s %-9s %-20s %s\n", "id", "name", "role", "created (UTC)", "revoked (UTC)");
      for (const auto& t : store.list())
        std::printf("%-5lld %-24s %-9s %-20s %s\n", static_cast<long long>(t.credential.token_id),
                    t.credential.name.c_str(), hmr::server::to_string(t.credential.role).c_str(),
                    when(t.created_unix_s).c_str(), when(t.revoked_unix_s).c_str());
      return 0;
    }
    const bool by_id = !target.empty() && target.find_first_not_of("0123456789") == std::string::npos;
    const auto revoked = by_id ? store.revoke(std::stoll(target)) : store.revoke(target);
    for (const auto& t : revoked)
      std::printf("revoked token %lld (%s, %s)\n", static_cast<long long>(t.credential.token_id),
                  t.credential.name.c_str(), hmr::server::to_string(t.credential.role).c_str());
    if (revoked.empty()) {
      std::fprintf(stderr, "request_server: no live token %s '%s' in %s\n", by_id ? "with id" : "named",
                   target.c_str(), file.c_str());
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "request_server: %s\n", e.what());
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string_view(argv[1]) == "token") return token_command(argc, argv);
  const Options o = parse_options(argc, argv);
  hmr::bound_malloc_arenas();  // a thread per HTTP connection, and Cyclone's
  hmr::block_stop_signals();  // before any thread exists, so every thread inherits the mask

  try {
    const hmr::Map map = hmr::Map::load(o.map);
    const hmr::Fleet fleet = hmr::Fleet::load(o.fleet);
    fleet.check_against(map.distances(), o.fleet);

    hmr::server::RequestStore store(o.db, fleet, map.distances());
    std::optional<hmr::server::TokenStore> tokens;
    if (!o.no_auth) {
      tokens.emplace(o.tokens);
      if (tokens->live() == 0)
        log_warning("no live token in " + o.tokens + ": every request but /healthz is refused (401) until one is "
                    "issued with `request_server token add --tokens " + o.tokens + " --role operator --name NAME`");
    }
    std::unique_ptr<hmr::server::FleetLink> link;
    hmr::server::DdsFleetLink* dds_link = nullptr;
    if (o.standalone) {
      link = std::make_unique<hmr::server::StandaloneLink>(store.last_time());
    } else {
      auto fleet_link = std::make_unique<hmr::server::DdsFleetLink>(static_cast<std::uint32_t>(o.domain), fleet,
                                                                    map.distances(), store.last_time(), o.dds.security_dir);
      dds_link = fleet_link.get();
      link = std::move(fleet_link);
    }
    hmr::server::ServiceOptions service_options;
    service_options.trace_file = o.trace;
    service_options.log = [](const std::string& message) { log_line(message); };
    hmr::server::RequestService service(fleet, map, store, *link, service_options);
    if (dds_link) {
      dds_link->attach(service);
      if (!dds_link->wait_for_world(std::chrono::seconds(5)))
        log_warning("no clock from sim_world within 5 s: fleet time counts on from the database's latest");
    }
    const std::size_t republished = service.republish_unresolved();

    hmr::server::HttpOptions http;
    http.bind = o.bind;
    http.port = static_cast<int>(o.port);
    http.max_connections = o.max_connections;
    http.max_in_flight = o.max_in_flight;
    http.keep_alive_timeout = std::chrono::seconds(o.keep_alive_s);
    http.log = [](const std::string& message) { log_line(message, hmr::LogPriority::err); };  // 5xx
    http.tokens = tokens ? &*tokens : nullptr;
    http.tls_cert = o.tls_cert;
    http.tls_key = o.tls_key;
    http.web_root = o.web_root;
    http.max_event_streams = o.max_event_streams;
    hmr::server::HttpServer server(service, http);
    const int port = server.start();
    if (!server.wait_until_ready(std::chrono::seconds(10))) throw std::runtime_error("the HTTP server did not start");

    const auto counts = store.counts();
    const std::string endpoint = (server.tls() ? "https://" : "http://") + o.bind + ":" + std::to_string(port);
    log_line("listening on " + endpoint + " (db " + o.db + ": " +
             std::to_string(counts.total()) + " requests, " + std::to_string(republished) +
             " unresolved re-published; " +
             (o.standalone ? std::string("standalone, no robots") : "fleet on DDS domain " + std::to_string(o.domain)) +
             (tokens ? "; bearer tokens of " + o.tokens + ")" : std::string("; NO AUTHENTICATION (--no-auth))")));

    // Listening, with the database open and the queue re-published: ready for systemd. The main
    // thread then feeds the watchdog and keeps the status current, at half the watchdog's timeout
    // (at most every 5 s), each time through the database: a server whose database hangs, or
    // whose accept loop ended, stops feeding it and is restarted.
    hmr::ServiceManager systemd;
    systemd.ready(service_status(store, service, endpoint));
    std::promise<std::string> stop;
    hmr::on_stop_signal([&stop, &systemd](const char* signal) {
      systemd.stopping(std::string("stopping on ") + signal);
      stop.set_value(signal);
    });
    auto stopped = stop.get_future();
    const auto tick = std::min<std::chrono::microseconds>(
        std::chrono::seconds(5), systemd.watchdog_timeout().value_or(std::chrono::seconds(10)) / 2);
    std::string last_status;
    while (stopped.wait_for(tick) == std::future_status::timeout) {
      if (!server.accepting()) throw std::runtime_error("the HTTP server stopped accepting connections");
      const std::string status = service_status(store, service, endpoint);
      systemd.watchdog();
      if (status != last_status) systemd.status(status);
      last_status = status;
    }
    log_line("stopping on " + stopped.get());
    server.stop();
    return 0;
  } catch (const std::exception& e) {  // a bad fleet, map or database, or a port in use
    log_line(e.what(), hmr::LogPriority::err);
  }
  return 1;
}
