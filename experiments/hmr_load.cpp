// hmr_load: plays a scenario against a running request server over HTTP, as handheld devices
// would: each request is POSTed when the fleet's clock reaches its arrival time. Shows progress,
// waits until every request is resolved, and prints the outcome.
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "hmr/eval/allocators.hpp"
#include "hmr/eval/scenario.hpp"
#include "hmr/eval/trace_check.hpp"
#include "hmr/map.hpp"
#include "hmr/process/command_line.hpp"
#include "hmr/validation.hpp"

// After Eigen (through map.hpp): httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen.
#include <httplib.h>

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string server = "http://127.0.0.1:8080";
  std::string token_file;
  std::string ca_cert;
  std::string scenario;
  std::string fleet = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
  std::string map = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  std::uint64_t requests = 120, seed = 1;
  double max_gap_s = hmr::ScenarioParams{}.max_interarrival_s;
  std::string deadlines = "E-10E";
  double timeout_s = 600;
  double up_timeout_s = 300;
  std::uint64_t wait_robots = 0;
  bool promise = false;
  std::string floor, allocator = "hmr-odta", idle_wait = "spread", bound_sum = "quadrature";
};

// The token of --token-file (its first line), else of $HMR_TOKEN; empty when neither. Never an
// argument: the command lines of processes are visible to every user of the machine.
std::string bearer_token(const Options& o) {
  std::string token;
  if (!o.token_file.empty()) {
    std::ifstream in(o.token_file);
    if (!in) throw std::runtime_error("cannot read the token file " + o.token_file);
    std::getline(in, token);
  } else if (const char* env = std::getenv("HMR_TOKEN")) {
    token = env;
  }
  while (!token.empty() && std::isspace(static_cast<unsigned char>(token.back()))) token.pop_back();
  return token;
}

struct Fleet {
  double time_s = 0;
  double real_time_factor = 1;
};

// The server's view of the fleet's clock (GET /healthz).
Fleet fleet_clock(httplib::Client& http) {
  const auto res = http.Get("/healthz");
  if (!res || res->status != 200) throw std::runtime_error("the request server does not answer /healthz");
  const json body = json::parse(res->body);
  return {body.value("time_s", 0.0), body.value("real_time_factor", 1.0)};
}

struct Outcome {
  std::map<std::string, int> by_status;
  double total_penalty_s = 0;
  int resolved = 0;
  int hard_late = 0;  // hard requests delivered after their deadline: the plan promised otherwise

  int of(const char* status) const { return by_status.contains(status) ? by_status.at(status) : 0; }
};

Outcome poll(httplib::Client& http, const std::vector<std::int64_t>& ids) {
  Outcome o;
  for (std::int64_t id : ids) {
    const auto res = http.Get("/api/v1/requests/" + std::to_string(id));
    if (!res || res->status != 200) {
      ++o.by_status["unknown"];
      continue;
    }
    const json r = json::parse(res->body);
    const std::string status = r.value("status", "unknown");
    ++o.by_status[status];
    if (status == "completed" || status == "rejected" || status == "cancelled") ++o.resolved;
    if (status == "completed" && r.contains("penalty_s") && r["penalty_s"].is_number()) {
      o.total_penalty_s += r["penalty_s"].get<double>();
      if (r.value("constraint", "") == "hard" && r["penalty_s"].get<double>() > 0) ++o.hard_late;
    }
  }
  return o;
}

// On a terminal one line redrawn in place; into a file or pipe, a line every 10 s.
void progress(std::size_t posted, std::size_t total, const Outcome& o, double elapsed_s) {
  static const bool terminal = isatty(STDOUT_FILENO);
  static double last_line = -1e9;
  if (!terminal && elapsed_s - last_line < 10.0) return;
  last_line = elapsed_s;
  std::printf("%s  %6.1f s  posted %zu/%zu  pending %d  in progress %d  completed %d  rejected %d   %s",
              terminal ? "\r" : "", elapsed_s, posted, total, o.of("pending"), o.of("in_progress"), o.of("completed"),
              o.of("rejected"), terminal ? "" : "\n");
  std::fflush(stdout);
}

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// The options, or exit 0 on --help and 2 on misuse.
Options parse_options(int argc, char** argv) {
  Options o;
  hmr::CommandLine cli("hmr_load",
                       "Plays a scenario against a running request server over HTTP at the fleet's clock, then\n"
                       "waits for every request to be resolved and prints the outcome.");
  cli.option("server", "URL", "Request server", o.server);
  cli.option("ca-cert", "FILE", "With an https:// --server: the CA its certificate is checked against (else the system's)",
             o.ca_cert);
  cli.option("token-file", "FILE",
             "File holding the API's bearer token (else $HMR_TOKEN); issue one with `request_server token add "
             "--role operator` (the live trace check reads the whole trace)",
             o.token_file);
  cli.option("scenario", "FILE", "Scenario file to play (docs/scenario.md); else requests are generated", o.scenario);
  cli.option("fleet", "FILE", "Fleet file, to generate or check the scenario", o.fleet);
  cli.option("map", "FILE", "Map file, to generate or check the scenario", o.map);
  cli.option("requests", "N", "Generated requests", o.requests);
  cli.option("max-gap-s", "S", "Generated requests arrive with uniform gaps in [0, S] seconds of fleet time", o.max_gap_s);
  cli.option("seed", "N", "Seed of the generated requests", o.seed);
  cli.choice("deadlines", {"E", "2E", "5E-10E", "E-10E"}, "Deadline configuration of generated requests", o.deadlines);
  cli.option("timeout", "S", "Give up waiting for outcomes after this many wall seconds", o.timeout_s);
  cli.option("wait-robots", "N", "Before playing, wait until the server sees this many robots alive, each seeing as many", o.wait_robots);
  cli.option("up-timeout", "S", "Give up waiting for those robots after this many wall seconds", o.up_timeout_s);
  cli.flag("promise",
           "After the live run, print beside it what the in-process allocator (hmr-odta, ideal\n"
           "      execution: the paper's) does with the same requests", o.promise);
  cli.option("floor", "FILE",
             "After the live run, print beside it what the in-process allocator predicts for the same\n"
             "      requests planned as the agents plan and executed on this floor model (hmr_fit_floor)", o.floor);
  cli.choice("allocator", {"hmr-odta", "hmr-odta+"}, "With --floor: the agents' allocator", o.allocator);
  cli.choice("idle-wait", {"stay", "spread"}, "With --floor: where the agents' free robots wait", o.idle_wait);
  cli.choice("bound-sum", {"linear", "quadrature"}, "With --floor: how the agents add leg bounds up", o.bound_sum);
  cli.parse_or_exit(argc, argv);
  if (!(o.max_gap_s > 0 && o.max_gap_s <= 86400)) cli.usage_error("--max-gap-s must be from 0 (excluded) to 86400 seconds");
  return o;
}

// --scenario's file, else the generated requests.
hmr::Scenario scenario_to_play(const Options& o, const hmr::Fleet& fleet, const hmr::Map& map) {
  if (!o.scenario.empty()) return hmr::load_scenario(o.scenario, fleet, map.distances());
  hmr::ScenarioParams p;
  p.requests = o.requests;
  p.max_interarrival_s = o.max_gap_s;
  p.seed = o.seed;
  p.deadlines = *hmr::parse_deadline_config(o.deadlines);
  return hmr::generate_scenario(p, fleet, map.distances());
}

// Until the server answers and sees --wait-robots robots, each of which sees as many (who runs
// an auction is decided on each robot's view of who is alive: requests sent while views differ
// go to two auctioneers at once, each with a part of the bids); throws after --up-timeout.
void wait_for_fleet(httplib::Client& http, const Options& o) {
  // The server and the robots start alongside: wait for them, with a deadline. 82 processes
  // discovering each other on 2 cores took 30 s on a quick day and 80 s on a slow one.
  const auto waiting_since = Clock::now();
  const auto ready_by = waiting_since + std::chrono::duration<double>(o.up_timeout_s);
  auto next_note = waiting_since + std::chrono::seconds(10);
  const auto wanted = static_cast<unsigned long long>(o.wait_robots);
  while (true) {
    const auto health = http.Get("/healthz");
    // A certificate that does not verify will not verify on the next try either.
    if (!health && (health.error() == httplib::Error::SSLServerVerification ||
                    health.error() == httplib::Error::SSLConnection))
      throw std::runtime_error("TLS with " + o.server + " failed: " + httplib::to_string(health.error()) +
                               " (--ca-cert names the CA that signed the server's certificate)");
    std::size_t seen = 0, seeing_all = 0;
    if (health && health->status == 200) {
      const json counts = json::parse(health->body);
      seen = counts.value("robots_alive", std::size_t{0});
      seeing_all = counts.value("robots_seeing_all", std::size_t{0});
      if (seen >= wanted && seeing_all >= wanted) return;
    }
    const auto now = Clock::now();
    char status[120];
    if (health)
      std::snprintf(status, sizeof status, "%zu of %llu robots, %zu of them seeing all", seen, wanted, seeing_all);
    else
      std::snprintf(status, sizeof status, "no answer from the server (%s)", httplib::to_string(health.error()).c_str());
    if (now > ready_by)
      throw std::runtime_error("the fleet is not up after " + std::to_string(static_cast<int>(o.up_timeout_s)) +
                               " s (" + status + "; --up-timeout)");
    if (isatty(STDOUT_FILENO)) {
      std::printf("\r  waiting for the fleet: %s", status);
      std::fflush(stdout);
    } else if (now >= next_note) {  // a log or a pipe: a line every 10 s rather than none
      std::printf("  waiting for the fleet: %s after %.0f s\n", status,
                  std::chrono::duration<double>(now - waiting_since).count());
      std::fflush(stdout);
      next_note += std::chrono::seconds(10);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
}

// POSTs `body` under `key` as a handheld does: a POST that gets no answer (a timeout, a dropped
// connection) or a 503 is sent again, the same body under the same key, so that one the server
// did commit comes back instead of a second request (docs/http_api.md, "Idempotent submission").
httplib::Result post_with_retries(httplib::Client& http, const json& body, const std::string& key) {
  constexpr int kAttempts = 5;
  const std::string text = body.dump();
  for (int attempt = 1;; ++attempt) {
    auto res = http.Post("/api/v1/requests", {{"Idempotency-Key", key}}, text, "application/json");
    if ((res && res->status != 503) || attempt == kAttempts) return res;
    std::fprintf(stderr, "\nPOST %s %s; sending it again (attempt %d of %d)\n", key.c_str(),
                 res ? "answered 503" : ("failed: " + httplib::to_string(res.error())).c_str(), attempt + 1, kAttempts);
    std::this_thread::sleep_for(std::chrono::milliseconds(500 * attempt));
  }
}

// POSTs each request when the fleet's clock reaches its arrival time; returns the ids the
// server gave the accepted ones, and the windows they were sent with.
std::vector<std::int64_t> play(httplib::Client& http, const json& requests, const Fleet& start,
                               Clock::time_point wall_start, std::map<hmr::RequestId, hmr::RequestWindow>& windows) {
  // Keys unique to this run: a second run against the same server makes new requests.
  const std::string run_key = "hmr_load-" + std::to_string(::getpid()) + "-" +
                              std::to_string(std::chrono::system_clock::now().time_since_epoch().count());
  // The scenario's times are relative to its start; the fleet's clock is already running.
  std::vector<std::int64_t> ids;
  auto last_poll = Clock::now();
  std::size_t index = 0;
  for (json body : requests) {
    ++index;
    const double arrival = body["arrival_time"].get<double>();
    body.erase("arrival_time");
    // Paced by the fleet's clock, not the wall: a world that runs slower than its factor gets
    // the requests at the scenario's simulated intervals all the same.
    double sent = fleet_clock(http).time_s;
    while (sent < start.time_s + arrival) {
      const double wait_s = std::min(0.25, (start.time_s + arrival - sent) / start.real_time_factor);
      std::this_thread::sleep_for(std::chrono::duration<double>(wait_s));
      sent = fleet_clock(http).time_s;
    }
    // A request's window is kept relative to the moment it is sent, as a device states it, so a
    // loader that falls behind the fleet's clock sends late requests, not impossible ones.
    body["earliest_time"] = sent + (body["earliest_time"].get<double>() - arrival);
    body["deadline"] = sent + (body["deadline"].get<double>() - arrival);
    const auto res = post_with_retries(http, body, run_key + "-" + std::to_string(index));
    if (!res) throw std::runtime_error("POST failed: " + httplib::to_string(res.error()));
    if (res->status == 401 || res->status == 403)  // no request of this run would be taken
      throw std::runtime_error("the server refused the token (" + std::to_string(res->status) + "): " + res->body);
    if (res->status != 201) {
      std::fprintf(stderr, "\nrequest refused (%d): %s\n", res->status, res->body.c_str());
      continue;
    }
    ids.push_back(json::parse(res->body)["id"].get<std::int64_t>());
    windows[ids.back()] = {hmr::seconds_to_millis(body["earliest_time"].get<double>()),
                           hmr::seconds_to_millis(body["deadline"].get<double>())};
    if (Clock::now() - last_poll > std::chrono::seconds(1)) {
      const Outcome so_far = poll(http, ids);
      last_poll = Clock::now();
      progress(ids.size(), requests.size(), so_far, seconds_since(wall_start));
    }
  }
  return ids;
}

// Polls until every posted request is resolved or `timeout_s` wall seconds have passed.
Outcome wait_for_outcomes(httplib::Client& http, const std::vector<std::int64_t>& ids, std::size_t total,
                          Clock::time_point wall_start, double timeout_s) {
  const auto give_up = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (true) {
    const Outcome o = poll(http, ids);
    progress(ids.size(), total, o, seconds_since(wall_start));
    if (o.resolved == static_cast<int>(ids.size()) || Clock::now() > give_up) return o;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
}

// One row of the outcome table.
struct Row {
  std::string what;
  std::size_t requests = 0;
  int completed = 0, rejected = 0, unresolved = 0, hard_late = 0;
  double total_penalty_s = 0;
};

Row live_row(std::size_t requests, std::size_t posted, const Outcome& o) {
  return {"live fleet", requests, o.of("completed"), o.of("rejected"), static_cast<int>(posted) - o.resolved,
          o.hard_late, o.total_penalty_s};
}

// A row of the outcome table for an in-process run of these requests.
Row outcome_row(const std::string& what, const hmr::Scenario& scenario, const hmr::SimulationResult& r) {
  Row row{what, scenario.requests.size(), static_cast<int>(r.completed), static_cast<int>(r.rejected), 0, 0,
          hmr::millis_to_seconds(r.total_penalty)};
  std::map<hmr::RequestId, bool> hard;
  for (const hmr::ServiceRequest& request : scenario.requests) hard[request.id] = request.hard();
  for (const hmr::RequestOutcome& outcome : r.outcomes) {
    row.unresolved += outcome.state == hmr::RequestOutcome::State::in_progress;
    row.hard_late += outcome.state == hmr::RequestOutcome::State::completed && outcome.penalty > 0 && hard[outcome.id];
  }
  return row;
}

// What HMR-ODTA promises for these requests: the in-process allocator with ideal execution.
Row promised_row(const hmr::Scenario& scenario, const hmr::Fleet& fleet, const hmr::Map& map) {
  return outcome_row("in process", scenario, hmr::simulate("hmr-odta", fleet, map.distances(), scenario.requests, {}));
}

// What the in-process allocator predicts for these requests on the floor the live runs were
// fitted from: planned as the agents plan (the fleet file's travel models, their idle waits and
// bound sum),
// executed on `floor` (hmr/eval/floor_model.hpp), the same seed as the requests.
Row floor_row(const Options& o, const hmr::Scenario& scenario, const hmr::Fleet& fleet, const hmr::Map& map) {
  hmr::SimulationOptions options = hmr::as_the_agents_on(hmr::FloorModel::load(o.floor, fleet), fleet, map);
  if (o.bound_sum == "linear") options.planning.bound_sum = hmr::BoundSum::linear;
  if (o.idle_wait == "stay") options.waiting_places.clear();
  options.seed = o.seed;
  return outcome_row("floor model", scenario, hmr::simulate(o.allocator, fleet, map.distances(), scenario.requests, options));
}

// The server's trace of these requests (and every robot's charging), checked for what must
// never happen (hmr/eval/trace_check.hpp); the violations, none when all is well.
std::vector<std::string> check_live_trace(httplib::Client& http, const std::map<hmr::RequestId, hmr::RequestWindow>& windows,
                                          const hmr::Fleet& fleet, const hmr::Map& map, std::size_t& records) {
  const auto res = http.Get("/api/v1/trace?limit=100000");
  if (!res || res->status != 200) return {"the server's trace could not be read"};
  std::istringstream lines(res->body);
  std::vector<hmr::TraceRecord> ours;
  for (hmr::TraceRecord& r : hmr::read_trace(lines))
    if (!r.request || windows.contains(*r.request)) ours.push_back(std::move(r));
  records = ours.size();
  return hmr::check_trace(ours, windows, fleet, map);
}

void print_rows(const std::vector<Row>& rows) {
  std::printf("\n  %-11s %9s %10s %9s %10s %14s %13s %10s\n", "", "requests", "completed", "rejected", "unresolved",
              "total penalty", "mean penalty", "hard late");
  for (const Row& r : rows)
    std::printf("  %-11s %9zu %10d %9d %10d %12.1f s %11.2f s %10d\n", r.what.c_str(), r.requests, r.completed,
                r.rejected, r.unresolved, r.total_penalty_s, r.completed ? r.total_penalty_s / r.completed : 0.0,
                r.hard_late);
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_options(argc, argv);
  try {
    const hmr::Map map = hmr::Map::load(o.map);
    const hmr::Fleet fleet = hmr::Fleet::load(o.fleet);
    const hmr::Scenario scenario = scenario_to_play(o, fleet, map);
    const json requests = hmr::scenario_to_json(scenario, fleet, map.distances())["requests"];

    httplib::Client http(o.server);
    if (!http.is_valid()) throw std::runtime_error("--server " + o.server + " is not an http:// or https:// URL");
    if (!o.ca_cert.empty()) http.set_ca_cert_path(o.ca_cert.c_str());
    http.enable_server_certificate_verification(true);
    if (const std::string token = bearer_token(o); !token.empty())
      http.set_bearer_token_auth(token.c_str());
    else
      std::fprintf(stderr, "hmr_load: no token (--token-file, $HMR_TOKEN): only a server run with --no-auth takes requests\n");
    http.set_keep_alive(true);
    http.set_tcp_nodelay(true);
    http.set_connection_timeout(5);
    http.set_read_timeout(10);  // a POST unanswered by then is sent again (post_with_retries)
    wait_for_fleet(http, o);
    const Fleet start = fleet_clock(http);
    std::printf("playing %s: %zu requests against %s (fleet clock %.1f s, x%.0f)\n", scenario.name.c_str(),
                scenario.requests.size(), o.server.c_str(), start.time_s, start.real_time_factor);

    const auto wall_start = Clock::now();
    std::map<hmr::RequestId, hmr::RequestWindow> windows;
    const std::vector<std::int64_t> ids = play(http, requests, start, wall_start, windows);
    const Outcome outcome = wait_for_outcomes(http, ids, requests.size(), wall_start, o.timeout_s);
    const Fleet end = fleet_clock(http);
    std::printf("\n");
    std::vector<Row> rows{live_row(requests.size(), ids.size(), outcome)};
    if (o.promise) rows.push_back(promised_row(scenario, fleet, map));
    if (!o.floor.empty()) rows.push_back(floor_row(o, scenario, fleet, map));
    print_rows(rows);
    // What the machine's load did to the floor: the fleet's clock against the factor asked.
    std::printf("  fleet clock: %.1f s in %.1f s of wall time, x%.1f of the x%.0f asked\n", end.time_s - start.time_s,
                seconds_since(wall_start), (end.time_s - start.time_s) / seconds_since(wall_start),
                start.real_time_factor);
    std::size_t records = 0;
    const std::vector<std::string> violations = check_live_trace(http, windows, fleet, map, records);
    std::printf("  trace: %zu records checked, %zu violations\n", records, violations.size());
    for (const std::string& v : violations) std::printf("    %s\n", v.c_str());
    if (!violations.empty()) return 1;
    if (outcome.resolved != static_cast<int>(ids.size())) {
      std::fprintf(stderr, "hmr_load: %zu requests still unresolved after %.0f s\n", ids.size() - outcome.resolved,
                   o.timeout_s);
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "\nhmr_load: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
