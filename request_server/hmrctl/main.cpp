// hmrctl: the request server's HTTP API (docs/http_api.md) from a shell, for operators and
// scripts: submit, list, show and cancel requests, see the robots, watch the fleet. Exit codes
// say what went wrong (hmr::ctl::ExitCode; docs/operations.md, "hmrctl").
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "hmr/ctl/api.hpp"
#include "hmr/ctl/tables.hpp"
#include "hmr/process/command_line.hpp"

namespace {

using nlohmann::json;
using namespace hmr::ctl;

constexpr const char* kOverview =
    "Usage: hmrctl COMMAND [options]\n"
    "The request server's HTTP API from a shell (docs/http_api.md, docs/operations.md).\n"
    "\n"
    "Commands:\n"
    "  submit     submit a service request (fields as options, or --body FILE|-)\n"
    "  list       list requests (--status, --limit, --offset, --all)\n"
    "  show ID    one request, every field\n"
    "  cancel ID  cancel a request not yet picked up\n"
    "  robots     the robots' latest states\n"
    "  watch      a live view of requests and robots; --until-resolved ID,... waits for them\n"
    "  health     the server's /healthz\n"
    "'hmrctl COMMAND --help' lists its options.\n"
    "\n"
    "Every command takes, after its name:\n"
    "  --server URL        http(s)://host:port (default: $HMR_SERVER, else http://127.0.0.1:8080)\n"
    "  --token-file FILE   file whose first line is the bearer token (else $HMR_TOKEN)\n"
    "  --token TOKEN       the token itself (other users can read command lines: prefer the two above)\n"
    "  --ca-cert FILE      with https://: the CA the server's certificate is checked against\n"
    "  --json              print the server's JSON instead of tables\n"
    "\n"
    "Exit codes:\n"
    "  0  success\n"
    "  1  the server refused the request (4xx: its error and each field's reason on stderr),\n"
    "     or a request watch --until-resolved waited for ended rejected or cancelled\n"
    "  2  bad command line\n"
    "  3  no connection, no answer in time, TLS failure, or a server error (5xx)\n"
    "  4  authentication or authorisation refused (401, 403): a missing, unknown or revoked token,\n"
    "     or a role that may not (a viewer submitting)\n"
    "  5  watch --until-resolved: --timeout passed before the requests were resolved\n";

constexpr const char* kExitCodes =
    "Exit codes: 0 success, 1 refused by the server (4xx), 2 bad command line, 3 no connection,\n"
    "timeout or 5xx, 4 token refused (401/403)";

// The options every command takes.
struct Global {
  std::string server = std::getenv("HMR_SERVER") ? std::getenv("HMR_SERVER") : "http://127.0.0.1:8080";
  std::string token, token_file, ca_cert;
  bool json = false;
};

void add_global_options(hmr::CommandLine& cli, Global& g) {
  cli.option("server", "URL", "The request server, http(s)://host:port ($HMR_SERVER)", g.server);
  cli.option("token-file", "FILE", "File whose first line is the bearer token (else $HMR_TOKEN)", g.token_file);
  cli.option("token", "TOKEN", "The bearer token itself: other users can read command lines, prefer --token-file",
             g.token);
  cli.option("ca-cert", "FILE", "With an https:// --server: the CA its certificate is checked against (else the system's)",
             g.ca_cert);
  cli.flag("json", "Print the server's JSON answer instead of a table", g.json);
}

std::string trimmed(std::string text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  return text;
}

// The API at --server with the token of --token, --token-file or $HMR_TOKEN, in that order.
Api connect(const hmr::CommandLine& cli, const Global& g) {
  ServerOptions options{g.server, g.token, g.ca_cert};
  if (!g.token.empty() && !g.token_file.empty()) cli.usage_error("give --token or --token-file, not both");
  if (!g.token_file.empty()) {
    std::ifstream in(g.token_file);
    if (!in) cli.usage_error("cannot read the token file " + g.token_file);
    std::getline(in, options.token);
  } else if (g.token.empty()) {
    if (const char* env = std::getenv("HMR_TOKEN")) options.token = env;
  }
  options.token = trimmed(options.token);
  try {
    return Api(options);
  } catch (const Failure& f) {
    cli.usage_error(f.what());
  }
}

// A request id as the path needs it: digits only, else a misuse.
std::string request_id(const hmr::CommandLine& cli, const std::string& text) {
  if (text.empty() || text.size() > 18 || text.find_first_not_of("0123456789") != std::string::npos)
    cli.usage_error("'" + text + "' is not a request id (a whole number)");
  return std::to_string(std::stoll(text));
}

void print_json(const json& value) { std::printf("%s\n", value.dump(2).c_str()); }

// --- submit -------------------------------------------------------------------------------------

int submit(int argc, char** argv) {
  Global g;
  std::string pickup, dropoff, type, constraint, priority, body_file, key;
  std::optional<double> demand_kg, deadline, deadline_in, earliest;
  hmr::CommandLine cli("hmrctl submit",
                       "Submits a service request (docs/http_api.md, \"Submit a request\") and prints its id.\n"
                       "The fields as options, or the whole body with --body; the server checks them and names\n"
                       "each one it refuses. Times are simulation seconds, the fleet's clock.\n"
                       "Sent with an Idempotency-Key, so a POST whose answer is lost is sent again safely.\n" +
                           std::string(kExitCodes) + ".");
  cli.option("pickup", "LOCATION", "Named map location to pick up at", pickup);
  cli.option("dropoff", "LOCATION", "Named map location to deliver to", dropoff);
  cli.option("type", "TYPE", "Request type, T1..T7", type);
  cli.option("demand-kg", "KG", "Load to carry", demand_kg);
  cli.option("deadline", "SECONDS", "Deliver by this simulation time (absolute)", deadline);
  cli.option("deadline-in", "SECONDS", "Deliver within this long of the server's clock now (/healthz time_s)",
             deadline_in);
  cli.option("earliest-time", "SECONDS", "Not picked up before this simulation time (the server's default: arrival)",
             earliest);
  cli.choice("constraint", {"hard", "soft"}, "A hard deadline must be met; a soft one costs its lateness", constraint);
  cli.choice("priority", {"stat", "urgent", "routine"},
             "How much its lateness weighs with the robots (the server's default: routine)", priority);
  cli.option("body", "FILE|-", "The request's JSON body from FILE, or stdin for -, instead of the field options",
             body_file);
  cli.option("idempotency-key", "KEY", "Send under this key (1-255 visible ASCII) instead of a new one: the same key and "
             "body again returns the same request", key);
  add_global_options(cli, g);
  cli.parse_or_exit(argc, argv);
  if (deadline && deadline_in) cli.usage_error("give --deadline or --deadline-in, not both");
  const bool any_field = !pickup.empty() || !dropoff.empty() || !type.empty() || !constraint.empty() || !priority.empty() || demand_kg ||
                         deadline || deadline_in || earliest;
  if (!body_file.empty() && any_field) cli.usage_error("--body gives the whole request: no field options with it");

  Api api = connect(cli, g);
  json body = json::object();
  if (!body_file.empty()) {
    std::ifstream file;
    if (body_file != "-") {
      file.open(body_file);
      if (!file) cli.usage_error("cannot read --body " + body_file);
    }
    std::istream& in = body_file == "-" ? std::cin : file;
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    body = json::parse(text, nullptr, false);
    if (body.is_discarded()) cli.usage_error("--body " + body_file + " is not valid JSON");
  } else {
    if (!pickup.empty()) body["pickup"] = pickup;
    if (!dropoff.empty()) body["dropoff"] = dropoff;
    if (!type.empty()) body["type"] = type;
    if (demand_kg) body["demand_kg"] = *demand_kg;
    if (earliest) body["earliest_time"] = *earliest;
    if (deadline) body["deadline"] = *deadline;
    if (deadline_in) {
      // Rounded to the millisecond the server keeps.
      const double now_s = api.get("/healthz").value("time_s", 0.0);
      body["deadline"] = std::round((now_s + *deadline_in) * 1000.0) / 1000.0;
    }
    if (!constraint.empty()) body["constraint"] = constraint;
    if (!priority.empty()) body["priority"] = priority;
  }
  if (key.empty()) key = new_idempotency_key();
  bool replayed = false;
  const json answer = api.post_request(body, key, replayed);
  if (g.json) {
    print_json(answer);
  } else if (replayed) {
    std::printf("request %s was already submitted under Idempotency-Key %s (%s, arrived %s)\n",
                answer.value("id", json()).dump().c_str(), key.c_str(), answer.value("status", "?").c_str(),
                seconds(answer.value("arrival_time", json()), 3).c_str());
  } else {
    std::printf("submitted request %s (%s, arrived %s)\n", answer.value("id", json()).dump().c_str(),
                answer.value("status", "?").c_str(), seconds(answer.value("arrival_time", json()), 3).c_str());
  }
  return kSuccess;
}

// --- list, show, cancel -------------------------------------------------------------------------

int list(int argc, char** argv) {
  Global g;
  std::string status;
  std::uint64_t limit = 100, offset = 0;
  bool all = false;
  hmr::CommandLine cli("hmrctl list",
                       "Lists requests in id order (docs/http_api.md, \"List requests\"): a page of --limit from\n"
                       "--offset, or with --all every one, a page at a time.\n" + std::string(kExitCodes) + ".");
  cli.option("status", "STATUS", "Only these: pending, in_progress, completed, rejected or cancelled", status);
  cli.option("limit", "N", "Requests per page, 1..1000", limit);
  cli.option("offset", "N", "Skip the first N", offset);
  cli.flag("all", "Every request from --offset on, asking page after page", all);
  add_global_options(cli, g);
  cli.parse_or_exit(argc, argv);
  Api api = connect(cli, g);

  std::vector<json> requests;
  std::int64_t total = 0;
  for (std::uint64_t at = offset;;) {
    std::string path = "/api/v1/requests?limit=" + std::to_string(limit) + "&offset=" + std::to_string(at);
    if (!status.empty()) path += "&status=" + status;
    const json page = api.get(path);
    total = page.value("total", std::int64_t{0});
    const json& got = page["requests"];
    requests.insert(requests.end(), got.begin(), got.end());
    at += got.size();
    // Stop on an empty page too: requests may be resolved away from a --status between pages.
    if (!all || got.empty() || at >= static_cast<std::uint64_t>(total)) break;
  }
  if (g.json) {
    print_json(all ? json{{"requests", requests}, {"total", total}, {"offset", offset}}
                   : json{{"requests", requests}, {"total", total}, {"limit", limit}, {"offset", offset}});
    return kSuccess;
  }
  if (!requests.empty()) std::printf("%s", requests_table(requests).c_str());
  const std::string which = status.empty() ? "" : " " + status;
  if (requests.empty())
    std::printf("no%s requests from %llu (%lld in all)\n", which.c_str(), static_cast<unsigned long long>(offset),
                static_cast<long long>(total));
  else
    std::printf("%zu of %lld%s requests, from offset %llu\n", requests.size(), static_cast<long long>(total),
                which.c_str(), static_cast<unsigned long long>(offset));
  return kSuccess;
}

int show(int argc, char** argv) {
  Global g;
  std::string id;
  hmr::CommandLine cli("hmrctl show", "Shows one request, every field (docs/http_api.md, \"Read one request\").\n" +
                                          std::string(kExitCodes) + ".");
  cli.positional("ID", "The request's id, as submit printed it", id, true);
  add_global_options(cli, g);
  cli.parse_or_exit(argc, argv);
  Api api = connect(cli, g);
  const json request = api.get("/api/v1/requests/" + request_id(cli, id));
  if (g.json)
    print_json(request);
  else
    std::printf("%s", request_details(request).c_str());
  return kSuccess;
}

int cancel(int argc, char** argv) {
  Global g;
  std::string id;
  hmr::CommandLine cli("hmrctl cancel",
                       "Cancels a request that is pending, or in progress and not yet picked up (docs/http_api.md,\n"
                       "\"Cancel a request\"); one already picked up, resolved or cancelled is refused (exit 1)\n"
                       "with the server's reason.\n" + std::string(kExitCodes) + ".");
  cli.positional("ID", "The request's id", id, true);
  add_global_options(cli, g);
  cli.parse_or_exit(argc, argv);
  Api api = connect(cli, g);
  const json request = api.del("/api/v1/requests/" + request_id(cli, id));
  if (g.json) {
    print_json(request);
    return kSuccess;
  }
  std::printf("cancelled request %s at %s", request.value("id", json()).dump().c_str(),
              seconds(request.value("cancelled_time", json()), 3).c_str());
  if (request.value("robot", json()).is_string())
    std::printf("; %s is told to drop it", request["robot"].get<std::string>().c_str());
  std::printf("\n");
  return kSuccess;
}

// --- robots, health -----------------------------------------------------------------------------

int robots(int argc, char** argv) {
  Global g;
  hmr::CommandLine cli("hmrctl robots",
                       "The robots' latest reported states (GET /api/v1/robots): robot, class (from its id\n"
                       "R<class>_<n>), status, position in metres, battery (energy_j), load, location, alive.\n" +
                           std::string(kExitCodes) + ".");
  add_global_options(cli, g);
  cli.parse_or_exit(argc, argv);
  Api api = connect(cli, g);
  const json states = api.get("/api/v1/robots");
  if (g.json)
    print_json(states);
  else
    std::printf("%s", robots_table(states).c_str());
  return kSuccess;
}

int health(int argc, char** argv) {
  Global g;
  hmr::CommandLine cli("hmrctl health",
                       "The server's health (GET /healthz, no token needed): its fleet clock, the requests by\n"
                       "status, the robots reporting.\n" + std::string(kExitCodes) + ".");
  add_global_options(cli, g);
  cli.parse_or_exit(argc, argv);
  Api api = connect(cli, g);
  const json answer = api.get("/healthz");
  if (g.json)
    print_json(answer);
  else
    std::printf("%s", health_summary(answer, api.url()).c_str());
  return kSuccess;
}

// --- watch --------------------------------------------------------------------------------------

constexpr std::size_t kUnresolvedShown = 50, kRecentShown = 10;

// One look at the server: counts, the unresolved requests (up to kUnresolvedShown of each
// status) and the latest kRecentShown, the robots, and the watched requests.
WatchView look(Api& api, const std::vector<std::string>& watched) {
  WatchView view;
  view.health = api.get("/healthz");
  std::vector<json> shown;
  for (const char* status : {"pending", "in_progress"}) {
    const json page = api.get("/api/v1/requests?status=" + std::string(status) + "&limit=" + std::to_string(kUnresolvedShown));
    view.unresolved_total += page.value("total", std::size_t{0});
    view.unresolved_shown += page["requests"].size();
    shown.insert(shown.end(), page["requests"].begin(), page["requests"].end());
  }
  // Its own total: a device's list counts only its own requests.
  const auto total = api.get("/api/v1/requests?limit=1").value("total", std::size_t{0});
  const std::size_t from = total > kRecentShown ? total - kRecentShown : 0;
  const json recent = api.get("/api/v1/requests?limit=" + std::to_string(kRecentShown) + "&offset=" + std::to_string(from));
  shown.insert(shown.end(), recent["requests"].begin(), recent["requests"].end());
  std::sort(shown.begin(), shown.end(), [](const json& a, const json& b) { return a.value("id", 0) < b.value("id", 0); });
  shown.erase(std::unique(shown.begin(), shown.end(),
                          [](const json& a, const json& b) { return a.value("id", 0) == b.value("id", 0); }),
              shown.end());
  view.requests = std::move(shown);
  view.robots = api.get("/api/v1/robots");
  for (const std::string& id : watched) view.watched.push_back(api.get("/api/v1/requests/" + id));
  return view;
}

int watch(int argc, char** argv) {
  Global g;
  double interval_s = 1;
  std::string until;
  std::optional<double> timeout_s;
  hmr::CommandLine cli(
      "hmrctl watch",
      "A live view: the requests by status, those not yet resolved and the latest, and the robots\n"
      "by class, refreshed every --interval. On a terminal it redraws in place; otherwise it prints\n"
      "a line per refresh (with --json, a JSON object per line). Ctrl-C stops it.\n"
      "With --until-resolved it exits once those requests are all resolved: 0 if every one was\n"
      "completed, 1 if any was rejected or cancelled, 5 if --timeout passes first. If the server\n"
      "stops answering after the first look, it keeps trying, saying so (on stderr unless on a\n"
      "terminal), until --timeout.\n"
      "Exit codes: 0, 1 and 5 as above, 2 bad command line, 3 no connection at the first look,\n"
      "4 token refused (401/403); 1 also for a watched id the server does not have (404).");
  cli.option("interval", "SECONDS", "Time between refreshes", interval_s);
  cli.option("until-resolved", "ID,...", "Exit when these requests (ids, comma-separated) are all resolved", until);
  cli.option("timeout", "SECONDS", "With --until-resolved: give up after this long (exit 5)", timeout_s);
  add_global_options(cli, g);
  cli.parse_or_exit(argc, argv);
  if (interval_s < 0.05 || interval_s > 3600) cli.usage_error("--interval must be from 0.05 to 3600 seconds");
  std::vector<std::string> watched;
  for (std::size_t at = 0; !until.empty() && at <= until.size();) {
    const std::size_t comma = std::min(until.find(',', at), until.size());
    watched.push_back(request_id(cli, until.substr(at, comma - at)));
    at = comma + 1;
  }
  if (timeout_s && watched.empty()) cli.usage_error("--timeout goes with --until-resolved");
  if (timeout_s && *timeout_s <= 0) cli.usage_error("--timeout must be positive");
  Api api = connect(cli, g);

  const bool redraw = !g.json && isatty(STDOUT_FILENO);
  const auto started = std::chrono::steady_clock::now();
  const auto deadline = timeout_s ? started + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                  std::chrono::duration<double>(*timeout_s))
                                  : std::chrono::steady_clock::time_point::max();
  bool first = true;
  WatchView view;
  for (;;) {
    std::string trouble;
    try {
      view = look(api, watched);
    } catch (const Failure& f) {
      // A connection lost while watching may come back (a server restarting); the first look
      // failing is a wrong --server or a server that is down, and is said at once.
      if (first || f.code() != kUnreachable) throw;
      trouble = f.what();
    }
    first = false;
    if (!trouble.empty()) {
      // On the screen where the view was; elsewhere on stderr, so a --json stream stays JSON.
      if (redraw)
        std::printf("\033[H\033[2Jhmrctl: %s (still trying)\n", trouble.c_str());
      else
        std::fprintf(stderr, "hmrctl: %s (still trying)\n", trouble.c_str());
    } else if (g.json) {
      std::printf("%s\n", json({{"health", view.health}, {"requests", view.requests}, {"robots", view.robots},
                                {"watched", view.watched}})
                              .dump()
                              .c_str());
    } else if (redraw) {
      std::printf("\033[H\033[2J%s", watch_screen(view, api.url(), interval_s).c_str());
    } else {
      std::printf("%s\n", watch_line(view).c_str());
    }
    std::fflush(stdout);

    if (trouble.empty() && !watched.empty() &&
        std::all_of(view.watched.begin(), view.watched.end(), [](const json& r) { return resolved(r); })) {
      const bool all_completed = std::all_of(view.watched.begin(), view.watched.end(),
                                             [](const json& r) { return r.value("status", "") == "completed"; });
      return all_completed ? kSuccess : kRefused;
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      std::string waiting;
      for (const json& r : view.watched)
        if (!resolved(r)) waiting += (waiting.empty() ? "" : ", ") + r.value("id", json()).dump() + " " + r.value("status", "?");
      std::fprintf(stderr, "hmrctl: --timeout %g s passed with requests unresolved: %s\n", *timeout_s,
                   waiting.empty() ? "(the server stopped answering)" : waiting.c_str());
      return kTimedOut;
    }
    const auto next = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(interval_s));
    std::this_thread::sleep_until(std::min(next, deadline));
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::string_view command = argc > 1 ? argv[1] : "";
  if (command == "--help" || command == "-h" || command == "help") {
    std::printf("%s", kOverview);
    return kSuccess;
  }
  using Command = int (*)(int, char**);
  const std::pair<std::string_view, Command> commands[] = {{"submit", submit}, {"list", list},     {"show", show},
                                                           {"cancel", cancel}, {"robots", robots}, {"watch", watch},
                                                           {"health", health}};
  for (const auto& [name, run] : commands) {
    if (command != name) continue;
    try {
      return run(argc - 1, argv + 1);  // argv[1], the command, stands where a program's name would
    } catch (const Failure& f) {
      std::fprintf(stderr, "hmrctl: %s\n", f.what());
      return f.code();
    }
  }
  const std::string problem =
      command.empty()               ? "say a command: submit, list, show, cancel, robots, watch or health"
      : command.substr(0, 2) == "--" ? "the command comes first: hmrctl COMMAND [options]"
                                     : "'" + std::string(command) + "' is not a command of hmrctl";
  std::fprintf(stderr, "hmrctl: %s\nTry 'hmrctl --help'.\n", problem.c_str());
  return kBadUsage;
}
