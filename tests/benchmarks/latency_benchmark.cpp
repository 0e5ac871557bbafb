// Allocation latency, throughput and agent memory of the distributed fleet: starts sim_world,
// request_server and one robot_agent per robot on this machine (hmr_fleet's launcher), posts
// valid soft requests over HTTP and times each from its HTTP 201 to the final Award (assigned or
// rejected) that this process's own reader of hmr/awards receives. Phase 1 posts one request at
// a time so that auctions do not overlap; phase 2 posts a burst from several client threads.
// Then it reads every agent's VmRSS and stops the fleet.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <thread>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "fleet_launcher.hpp"
#include "hmr/dds/entities.hpp"
#include "hmr/dds/topics.hpp"
#include "hmr/fleet.hpp"
#include "hmr/process/command_line.hpp"

// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen (see experiments/hmr_load.cpp).
#include <httplib.h>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;
using RequestId = std::int64_t;

Clock::duration wall_seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

double ms_between(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double, std::milli>(to - from).count();
}

// The benchmark gives up cleanly, stopping the fleet, with this message.
struct Abort : std::runtime_error {
  int exit_code;
  Abort(const std::string& what, int code = 1) : std::runtime_error(what), exit_code(code) {}
};

// Final awards (ASSIGNED or REJECTED) as this process's own reader receives them, stamped on
// arrival, on Cyclone's receive thread (a listener): no thread of ours need be scheduled first.
// Offers are not final: the winner may still decline and the request go round again.
class AwardWatch {
 public:
  struct Final {
    Clock::time_point received;
    bool assigned = false;
  };

  explicit AwardWatch(hmr::dds::Participant& participant)
      : reader_(hmr::dds::make_reader<hmr::msg::Award>(
            participant, [this](std::vector<hmr::msg::Award> awards) { receive(awards); })) {}

  // The agents' award writers this reader is matched with: an auctioneer not matched yet would
  // be heard late, through transient-local history, and its awards look slow.
  std::size_t matched_writers() const { return reader_.matched_writers(); }

  std::optional<Final> final_award(RequestId id) const {
    std::lock_guard lock(mutex_);
    const auto it = finals_.find(id);
    return it == finals_.end() ? std::nullopt : std::optional<Final>(it->second);
  }

  std::size_t count_final(const std::vector<RequestId>& ids) const {
    std::lock_guard lock(mutex_);
    return static_cast<std::size_t>(std::count_if(ids.begin(), ids.end(), [&](RequestId id) { return finals_.contains(id); }));
  }

  // Until `id` has its final award or `deadline` passes; true if it has.
  bool wait_for(RequestId id, Clock::time_point deadline) const {
    std::unique_lock lock(mutex_);
    return changed_.wait_until(lock, deadline, [&] { return finals_.contains(id); });
  }

 private:
  void receive(const std::vector<hmr::msg::Award>& awards) {
    const Clock::time_point received = Clock::now();
    bool any = false;
    {
      std::lock_guard lock(mutex_);
      for (const auto& a : awards) {
        // The first final award counts: a second auctioneer that briefly ran the same request
        // (docs/protocol.md) only repeats the outcome later.
        any |= finals_.try_emplace(a.request_id, Final{received, a.state == hmr::msg::AwardState::ASSIGNED}).second;
      }
    }
    if (any) changed_.notify_all();
  }

  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::unordered_map<RequestId, Final> finals_;
  hmr::dds::Reader<hmr::msg::Award> reader_;  // last: its listener uses the members above
};

// With --breakdown: where a request's allocation time goes, from the source timestamps (the
// writers' clocks, one machine) of every message of its auction. This process then reads every
// bid, offer and reply partition as well, so each bid reaches one process more: the latency
// figures of a breakdown run are not the benchmark's own.
class Breakdown {
 public:
  using Stamp = std::chrono::system_clock::time_point;
  struct Auction {
    std::optional<Stamp> request, offer, reply, award;
    std::vector<Stamp> bids;  // of round 0
    unsigned rounds = 0;      // highest round seen
  };

  Breakdown(hmr::dds::Participant& participant, std::size_t classes)
      : participant_(participant), awards_(hmr::dds::make_reader<hmr::msg::Award>(participant)), stop_(participant) {
    for (std::size_t k = 0; k < classes; ++k) {
      const int c = static_cast<int>(k);
      for (int g = 0; g < hmr::dds::kAuctioneerGroups; ++g)
        bids_.push_back(hmr::dds::make_reader<hmr::msg::Bid>(participant, hmr::dds::auctioneer_partition(c, g)));
      offers_.push_back(hmr::dds::make_reader<hmr::msg::Offer>(participant, hmr::dds::auctioneer_partition(c)));
      notices_.push_back(hmr::dds::make_reader<hmr::msg::RequestNotice>(participant, hmr::dds::auctioneer_partition(c)));
      replies_.push_back(hmr::dds::make_reader<hmr::msg::AwardReply>(participant, hmr::dds::auctioneer_partition(c)));
    }
    receiver_ = std::thread([this] { receive(); });
  }
  ~Breakdown() {
    stop_.trigger();
    receiver_.join();
  }

  std::optional<Auction> auction(RequestId id) const {
    std::lock_guard lock(mutex_);
    const auto it = auctions_.find(id);
    return it == auctions_.end() ? std::nullopt : std::optional<Auction>(it->second);
  }

 private:
  void receive() {
    hmr::dds::WaitSet waitset(participant_);
    for (auto& r : notices_) waitset.attach(r);
    waitset.attach(awards_);
    for (auto& r : bids_) waitset.attach(r);
    for (auto& r : offers_) waitset.attach(r);
    for (auto& r : replies_) waitset.attach(r);
    const auto stop_id = waitset.attach(stop_);
    while (true) {
      const auto ready = waitset.wait(std::chrono::milliseconds(500));
      if (std::find(ready.begin(), ready.end(), stop_id) != ready.end()) return;
      std::lock_guard lock(mutex_);
      for (auto& r : notices_)
        for (const auto& s : r.take_samples())
          if (s.valid_data) auctions_[s.data.id].request.emplace(s.source_timestamp);  // emplace: keeps a first
      for (const auto& s : awards_.take_samples())
        if (s.valid_data) auctions_[s.data.request_id].award.emplace(s.source_timestamp);
      for (auto& r : bids_)
        for (const auto& s : r.take_samples())
          if (s.valid_data) {
            auto& a = auctions_[s.data.request_id];
            a.rounds = std::max(a.rounds, s.data.round);
            if (s.data.round == 0) a.bids.push_back(s.source_timestamp);
          }
      for (auto& r : offers_)
        for (const auto& s : r.take_samples())
          if (s.valid_data && s.data.round == 0) auctions_[s.data.request_id].offer.emplace(s.source_timestamp);
      for (auto& r : replies_)
        for (const auto& s : r.take_samples())
          if (s.valid_data && s.data.round == 0) auctions_[s.data.request_id].reply.emplace(s.source_timestamp);
    }
  }

  hmr::dds::Participant& participant_;
  std::vector<hmr::dds::Reader<hmr::msg::RequestNotice>> notices_;  // of the first-stage classes
  hmr::dds::Reader<hmr::msg::Award> awards_;
  std::vector<hmr::dds::Reader<hmr::msg::Bid>> bids_;
  std::vector<hmr::dds::Reader<hmr::msg::Offer>> offers_;
  std::vector<hmr::dds::Reader<hmr::msg::AwardReply>> replies_;
  hmr::dds::GuardCondition stop_;
  mutable std::mutex mutex_;
  std::unordered_map<RequestId, Auction> auctions_;
  std::thread receiver_;
};

// One request's body without its time window, drawn before the run so that a seed always gives
// the same requests whatever the timing.
struct RequestDraw {
  std::string pickup, dropoff, type;
  double demand_kg = 0;
};

std::vector<RequestDraw> draw_requests(std::size_t count, std::uint64_t seed, const std::vector<std::string>& places,
                                       const hmr::Fleet& fleet) {
  std::vector<std::string> types;  // only types some class serves: the others are refused with 400
  for (std::size_t t = 0; t < fleet.types.size(); ++t)
    if (std::any_of(fleet.classes.begin(), fleet.classes.end(), [&](const auto& c) { return c.serves(static_cast<hmr::TypeId>(t)); }))
      types.push_back(fleet.types[t].name);
  std::mt19937_64 rng(seed);
  std::vector<RequestDraw> draws;
  for (std::size_t i = 0; i < count; ++i) {
    RequestDraw d;
    d.pickup = places[rng() % places.size()];
    do d.dropoff = places[rng() % places.size()];
    while (d.dropoff == d.pickup);
    d.type = types[rng() % types.size()];
    // 1-3 kg: light, so that the capacity rule (eq. 7 over the whole schedule) seldom rejects one.
    d.demand_kg = 1.0 + static_cast<double>(rng() % 21) / 10.0;
    draws.push_back(std::move(d));
  }
  return draws;
}

// Soft, with a deadline `window_s` after the fleet's `now_s` (earliest: the arrival time): no
// deadline can make it infeasible, lateness only costs a penalty.
json request_body(const RequestDraw& d, double now_s, double window_s) {
  return {{"pickup", d.pickup}, {"dropoff", d.dropoff}, {"type", d.type},
          {"demand_kg", d.demand_kg}, {"deadline", now_s + window_s}, {"constraint", "soft"}};
}

// A client of the fleet's server with the run's operator token (the launcher issued it).
std::unique_ptr<httplib::Client> client(std::uint64_t port, const hmr::launch::FleetProcesses& fleet) {
  auto c = std::make_unique<httplib::Client>("127.0.0.1", static_cast<int>(port));
  c->set_bearer_token_auth(fleet.token().c_str());
  c->set_keep_alive(true);
  c->set_tcp_nodelay(true);  // else every POST waits for the server's delayed ACK (docs/http_api.md)
  c->set_connection_timeout(5);
  c->set_read_timeout(30);
  return c;
}

json get_json(httplib::Client& http, const std::string& path) {
  const auto res = http.Get(path);
  if (!res) throw Abort("GET " + path + " failed: " + httplib::to_string(res.error()));
  if (res->status != 200) throw Abort("GET " + path + " answered " + std::to_string(res->status) + ": " + res->body);
  return json::parse(res->body);
}

double fleet_time_s(httplib::Client& http) { return get_json(http, "/healthz").value("time_s", 0.0); }

struct Posted {
  RequestId id = -1;  // the server's, from the 201
  Clock::time_point sent;      // when the POST went out
  Clock::time_point answered;  // when the 201 arrived
  std::chrono::system_clock::time_point answered_system;  // the same, on the writers' clock (--breakdown)
};

// POSTs one request; the 201's arrival time is the start of its allocation latency.
Posted post(httplib::Client& http, const json& body) {
  const Clock::time_point sent = Clock::now();
  const auto res = http.Post("/api/v1/requests", body.dump(), "application/json");
  const Clock::time_point answered = Clock::now();
  const auto answered_system = std::chrono::system_clock::now();
  if (!res) throw Abort("POST /api/v1/requests failed: " + httplib::to_string(res.error()));
  if (res->status != 201)
    throw Abort("a valid request was refused (" + std::to_string(res->status) + "): " + res->body + "\n  request: " +
                body.dump());
  return {json::parse(res->body).at("id").get<RequestId>(), sent, answered, answered_system};
}

// On a terminal one line redrawn in place; into a file or pipe, a line every 10 s.
class Progress {
 public:
  void show(const std::string& line, bool force = false) {
    const auto now = Clock::now();
    if (!terminal_ && !force && now - last_ < std::chrono::seconds(10)) return;
    last_ = now;
    std::printf(terminal_ ? "\r  %-100s" : "  %s\n", line.c_str());
    std::fflush(stdout);
  }
  void done() {
    if (terminal_) std::printf("\n");
  }

 private:
  bool terminal_ = isatty(STDOUT_FILENO);
  Clock::time_point last_ = Clock::now() - std::chrono::hours(1);
};

void check_fleet(hmr::launch::FleetProcesses& fleet) {
  if (hmr::launch::stop_requested()) throw Abort("interrupted", 130);
  if (const auto gone = fleet.exited_child())
    throw Abort(gone->name + " exited during the run (see " + gone->log.string() + ")");
}

void sleep_checking(hmr::launch::FleetProcesses& fleet, Clock::time_point until) {
  while (Clock::now() < until) {
    check_fleet(fleet);
    std::this_thread::sleep_until(std::min(until, Clock::now() + std::chrono::milliseconds(100)));
  }
}

// Nearest rank: the smallest value with at least p of the values at or below it.
double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(values.size())));
  return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
}

struct Outcome {
  std::size_t assigned = 0, rejected = 0, unawarded = 0;
  std::size_t award_before_answer = 0;  // the award overtook the 201: its latency is negative
  std::vector<double> latencies_ms;
  std::vector<double> from_post_ms;  // from sending the POST: the HTTP exchange included
  Clock::time_point last_award;
};

Outcome outcome(const std::vector<Posted>& posted, const AwardWatch& awards) {
  Outcome o;
  for (const Posted& p : posted) {
    const auto award = awards.final_award(p.id);
    if (!award) {
      ++o.unawarded;
      continue;
    }
    ++(award->assigned ? o.assigned : o.rejected);
    const double ms = ms_between(p.answered, award->received);
    o.award_before_answer += ms < 0;
    o.latencies_ms.push_back(ms);
    o.from_post_ms.push_back(ms_between(p.sent, award->received));
    o.last_award = std::max(o.last_award, award->received);
  }
  return o;
}

std::string counts(const Outcome& o) {
  return "assigned " + std::to_string(o.assigned) + "  rejected " + std::to_string(o.rejected) + "  unawarded " +
         std::to_string(o.unawarded);
}

// Resident memory of a process in MB (MiB), from /proc/<pid>/status; nullopt once it has gone.
std::optional<double> resident_mb(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // "VmRSS:   17236 kB"
  return std::nullopt;
}

struct Options {
  hmr::launch::FleetOptions launch;
  std::string run_dir = "hmr-latency-run";
  std::uint64_t warmup_requests = 20, latency_requests = 100, spacing_ms = 300;
  std::uint64_t burst_requests = 200, burst_clients = 8;
  std::uint64_t seed = 1;
  std::uint64_t dashboards = 0;  // open /api/v1/events streams during the measured phases
  bool breakdown = false;
  double window_s = 1800, up_timeout_s = 300, grace_s = 30, award_timeout_s = 60;
};

// Dashboards watching the fleet while it is measured: each a client following /api/v1/events at
// the dashboard's tick (500 ms), as deploy/web/app.js does, on a thread of its own.
class Dashboards {
 public:
  Dashboards(std::size_t count, std::uint64_t port, const hmr::launch::FleetProcesses& fleet) {
    for (std::size_t i = 0; i < count; ++i)
      threads_.emplace_back([this, port, &fleet] {
        auto c = client(port, fleet);
        c->set_read_timeout(5, 0);
        while (!stop_) {
          c->Get("/api/v1/events", [&](const char* data, std::size_t length) {
            bytes_ += length;
            for (std::size_t k = 0; k + 1 < length; ++k) events_ += data[k] == '\n' && data[k + 1] == '\n';
            return !stop_.load();
          });
        }
      });
  }
  ~Dashboards() { stop(); }
  // Ends every stream (at its next tick) and joins.
  void stop() {
    stop_ = true;
    for (auto& t : threads_)
      if (t.joinable()) t.join();
  }
  std::size_t count() const { return threads_.size(); }
  std::size_t bytes() const { return bytes_; }
  std::size_t events() const { return events_; }

 private:
  std::vector<std::thread> threads_;
  std::atomic<bool> stop_{false};
  std::atomic<std::size_t> bytes_{0}, events_{0};
};

// Phase 1: one at a time. The next request goes when `spacing` has passed and the previous one
// has its final award (or the award timeout passed), so auctions do not overlap.
std::vector<Posted> latency_phase(const std::string& phase, const Options& o, const std::vector<RequestDraw>& draws,
                                  httplib::Client& http, const AwardWatch& awards, hmr::launch::FleetProcesses& fleet,
                                  Progress& progress) {
  std::printf("%s: %zu requests, one at a time, at least %llu ms apart\n", phase.c_str(), draws.size(),
              static_cast<unsigned long long>(o.spacing_ms));
  const Clock::duration award_timeout = wall_seconds(o.award_timeout_s);
  std::vector<Posted> posted;
  for (std::size_t i = 0; i < draws.size(); ++i) {
    check_fleet(fleet);
    // The window starts at the fleet's time now: a run of many requests moves it on a lot.
    const json body = request_body(draws[i], fleet_time_s(http), o.window_s);
    const auto sent = Clock::now();
    const Posted p = post(http, body);
    posted.push_back(p);
    const auto give_up = p.answered + award_timeout;
    while (!awards.wait_for(p.id, std::min(give_up, Clock::now() + std::chrono::milliseconds(200))) &&
           Clock::now() < give_up)
      check_fleet(fleet);
    const auto award = awards.final_award(p.id);
    const Outcome so_far = outcome(posted, awards);
    auto ms_text = [](double ms) { return std::to_string(static_cast<long>(std::lround(ms))) + " ms"; };
    progress.show(phase + " " + std::to_string(i + 1) + "/" + std::to_string(draws.size()) + "  " + counts(so_far) +
                      "  last " + (award ? ms_text(ms_between(p.answered, award->received)) : std::string("none")) +
                      "  p50 " + ms_text(percentile(so_far.latencies_ms, 0.5)),
                  i + 1 == draws.size());
    sleep_checking(fleet, sent + std::chrono::milliseconds(o.spacing_ms));
  }
  progress.done();
  return posted;
}

struct Burst {
  std::vector<Posted> posted;
  Clock::time_point started, last_answer;
};

// Phase 2: every request as fast as the clients go, each client on its own kept-alive connection,
// then until every one has its final award (or the award timeout passed).
Burst burst_phase(const Options& o, const std::vector<RequestDraw>& draws, httplib::Client& http,
                  const AwardWatch& awards, hmr::launch::FleetProcesses& fleet, Progress& progress) {
  std::printf("burst: %zu requests from %llu client threads\n", draws.size(),
              static_cast<unsigned long long>(o.burst_clients));
  std::vector<json> bodies;
  const double now_s = fleet_time_s(http);
  for (const RequestDraw& d : draws) bodies.push_back(request_body(d, now_s, o.window_s));
  Burst burst;
  burst.posted.resize(bodies.size());
  std::atomic<std::size_t> next{0}, answered{0};
  std::atomic<bool> give_up{false};
  std::mutex failure_mutex;
  std::string failure;
  burst.started = Clock::now();
  std::vector<std::thread> clients;
  for (std::size_t c = 0; c < o.burst_clients; ++c) {
    clients.emplace_back([&] {
      auto own = client(o.launch.port, fleet);
      for (std::size_t i = next++; i < bodies.size() && !give_up; i = next++) {
        try {
          burst.posted[i] = post(*own, bodies[i]);
          ++answered;
        } catch (const std::exception& e) {
          std::lock_guard lock(failure_mutex);
          if (failure.empty()) failure = e.what();
          give_up = true;
        }
      }
    });
  }
  // Progress and the fleet's health from this thread; a broken fleet stops the clients.
  try {
    while (answered < bodies.size() && !give_up) {
      progress.show("burst posted " + std::to_string(answered.load()) + "/" + std::to_string(bodies.size()));
      check_fleet(fleet);
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  } catch (...) {
    give_up = true;
    for (auto& t : clients) t.join();
    throw;
  }
  for (auto& t : clients) t.join();
  if (!failure.empty()) throw Abort(failure);

  std::vector<RequestId> ids;
  burst.last_answer = burst.started;
  for (const Posted& p : burst.posted) {
    ids.push_back(p.id);
    burst.last_answer = std::max(burst.last_answer, p.answered);
  }
  const std::string posted_text = "burst posted " + std::to_string(ids.size()) + "/" + std::to_string(ids.size());
  const auto give_up_awards = Clock::now() + wall_seconds(o.award_timeout_s);
  std::size_t have = 0;
  while ((have = awards.count_final(ids)) < ids.size() && Clock::now() < give_up_awards) {
    progress.show(posted_text + "  awarded " + std::to_string(have) + "/" + std::to_string(ids.size()));
    check_fleet(fleet);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  progress.show(posted_text + "  awarded " + std::to_string(have) + "/" + std::to_string(ids.size()), true);
  progress.done();
  return burst;
}

std::string rate_text(std::size_t count, double seconds) {
  if (seconds <= 0) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.1f", static_cast<double>(count) / seconds);
  return text;
}

// The latency phase's requests settled in round 0 (the usual case), step by step: each step
// from one message's source timestamp to the next one's (all on this machine's clock).
void print_breakdown(const std::vector<Posted>& posted, const AwardWatch& awards, const Breakdown& breakdown) {
  using Ms = std::chrono::duration<double, std::milli>;
  const auto ms = [](auto from, auto to) { return std::chrono::duration_cast<Ms>(to - from).count(); };
  std::vector<std::string> steps = {"request notice written, after the 201 came",
                                    "first bid written, after the request",
                                    "last bid written, after the request",
                                    "offer written, after the last bid",
                                    "reply written, after the offer",
                                    "award written, after the reply",
                                    "award received here, after it was written",
                                    "in all: 201 to award received"};
  std::vector<std::vector<double>> values(steps.size());
  std::vector<double> bid_counts;
  std::size_t other = 0;
  for (const Posted& p : posted) {
    const auto a = breakdown.auction(p.id);
    const auto award = awards.final_award(p.id);
    if (!a || !award || !award->assigned || a->rounds > 0 || !a->request || !a->offer || !a->reply || !a->award ||
        a->bids.empty()) {
      ++other;
      continue;
    }
    const auto [first_bid, last_bid] = std::minmax_element(a->bids.begin(), a->bids.end());
    const double total = ms_between(p.answered, award->received);
    const double award_written = ms(p.answered_system, *a->award);
    const double row[] = {ms(p.answered_system, *a->request), ms(*a->request, *first_bid), ms(*a->request, *last_bid),
                          ms(*last_bid, *a->offer),          ms(*a->offer, *a->reply),    ms(*a->reply, *a->award),
                          total - award_written,            total};
    for (std::size_t i = 0; i < steps.size(); ++i) values[i].push_back(row[i]);
    bid_counts.push_back(static_cast<double>(a->bids.size()));
  }
  std::printf("\nbreakdown of the latency phase: %zu requests settled in round 0 (%zu others left out), %.0f bids "
              "each (median)\n",
              bid_counts.size(), other, percentile(bid_counts, 0.5));
  std::printf("  %-46s %9s %9s %9s\n", "step", "p10 (ms)", "p50 (ms)", "p90 (ms)");
  for (std::size_t i = 0; i < steps.size(); ++i)
    std::printf("  %-46s %9.1f %9.1f %9.1f\n", steps[i].c_str(), percentile(values[i], 0.1),
                percentile(values[i], 0.5), percentile(values[i], 0.9));
}

// Until every robot is alive in the server's view and sees every other (hmr_load --wait-robots,
// the integration tests) and every agent's award writer is matched with our reader, then the
// discovery grace.
void wait_for_fleet(const Options& o, hmr::launch::FleetProcesses& fleet, httplib::Client& http,
                    const AwardWatch& awards, Progress& progress) {
  const std::size_t agents = fleet.agent_count();
  const auto up_started = Clock::now();
  const auto up_by = up_started + wall_seconds(o.up_timeout_s);
  while (true) {
    check_fleet(fleet);
    std::size_t alive = 0, seeing_all = 0;
    if (const auto res = http.Get("/healthz"); res && res->status == 200) {
      const json health = json::parse(res->body);
      alive = health.value("robots_alive", std::size_t{0});
      seeing_all = health.value("robots_seeing_all", std::size_t{0});
    }
    const std::size_t matched = awards.matched_writers();
    const std::string line = "waiting for the fleet: " + std::to_string(alive) + " of " + std::to_string(agents) +
                             " robots alive, " + std::to_string(seeing_all) + " seeing all, awards matched from " +
                             std::to_string(matched) + " agents";
    if (alive >= agents && seeing_all >= agents && matched >= agents) {
      progress.show(line, true);
      break;
    }
    if (Clock::now() > up_by) {
      progress.done();
      throw Abort("the fleet is not up after " + std::to_string(static_cast<int>(o.up_timeout_s)) + " s (" +
                  std::to_string(alive) + " of " + std::to_string(agents) + " robots alive, awards matched from " +
                  std::to_string(matched) + " agents); logs in " + o.run_dir);
    }
    progress.show(line);
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  progress.done();
  // An agent takes over a silent robot's auctions only after it has seen the whole fleet or
  // none new for 3 s (docs/protocol.md): let every view of who is alive settle first. And once
  // every robot is alive, Cyclone still matches the endpoints of 82 processes, every pair, for
  // some 20 s on 2 cores (vmstat: no idle CPU): 30 s measure the fleet, not its start-up.
  std::printf("fleet up after %.1f s; %.0f s of discovery grace\n", ms_between(up_started, Clock::now()) / 1000,
              o.grace_s);
  sleep_checking(fleet, Clock::now() + wall_seconds(o.grace_s));
}

// The map's service locations, as the server serves them: where requests go.
std::vector<std::string> service_places(httplib::Client& http) {
  std::vector<std::string> places;
  const json map = get_json(http, "/api/v1/map");
  for (const json& l : map.at("locations"))
    if (l.value("kind", "") == "service") places.push_back(l.at("name").get<std::string>());
  if (places.size() < 2) throw Abort("the map has fewer than two service locations");
  return places;
}

// Resident memory of the fleet's processes (MB).
struct Memory {
  std::vector<double> agents;
  std::map<std::string, double> others;  // sim_world, request_server
};

Memory resident_memory(const hmr::launch::FleetProcesses& fleet) {
  Memory m;
  for (pid_t pid : fleet.agent_pids())
    if (const auto mb = resident_mb(pid)) m.agents.push_back(*mb);
  for (const auto& c : fleet.children())
    if (c.name == "sim_world" || c.name == "request_server")
      if (const auto mb = resident_mb(c.pid)) m.others[c.name] = *mb;
  return m;
}

void print_latency(const Options& o, const std::vector<Posted>& first, const Outcome& warmup,
                   const std::vector<Posted>& single, const Outcome& latency) {
  if (single.empty() && first.empty()) return;
  std::printf("\nallocation latency, HTTP 201 to final award on hmr/awards (one request at a time, >= %llu ms apart)\n",
              static_cast<unsigned long long>(o.spacing_ms));
  std::printf("  %-9s %8s %9s %9s %10s %9s %9s %9s %9s\n", "phase", "requests", "assigned", "rejected", "unawarded",
              "p50 (ms)", "p90 (ms)", "p99 (ms)", "max (ms)");
  const auto row = [](const char* phase, std::size_t n, const Outcome& r) {
    std::printf("  %-9s %8zu %9zu %9zu %10zu %9.1f %9.1f %9.1f %9.1f\n", phase, n, r.assigned, r.rejected, r.unawarded,
                percentile(r.latencies_ms, 0.5), percentile(r.latencies_ms, 0.9), percentile(r.latencies_ms, 0.99),
                percentile(r.latencies_ms, 1.0));
  };
  if (!first.empty()) row("warm-up", first.size(), warmup);
  if (!single.empty()) {
    row("measured", single.size(), latency);
    // The request reaches the robots before its 201 reaches the client, so an award can come
    // first (a negative latency): from the POST itself, nothing is hidden behind the answer.
    const auto& v = latency.from_post_ms;
    std::printf("  %-9s %8zu %9s %9s %10s %9.1f %9.1f %9.1f %9.1f\n", "from POST", v.size(), "", "", "",
                percentile(v, 0.5), percentile(v, 0.9), percentile(v, 0.99), percentile(v, 1.0));
  }
}

void print_throughput(const Options& o, const Burst& burst, const Outcome& throughput) {
  if (burst.posted.empty()) return;
  const double post_s = ms_between(burst.started, burst.last_answer) / 1000;
  // Until the last final award: meaningless while some have none.
  const double allocate_s = throughput.unawarded ? 0 : ms_between(burst.started, throughput.last_award) / 1000;
  std::printf("\nthroughput, a burst from %llu client threads (latency from each 201 under load)\n",
              static_cast<unsigned long long>(o.burst_clients));
  std::printf("  %8s %9s %9s %10s %12s %12s %9s %9s\n", "requests", "assigned", "rejected", "unawarded", "posted/s",
              "allocated/s", "p50 (ms)", "p99 (ms)");
  std::printf("  %8zu %9zu %9zu %10zu %12s %12s %9.1f %9.1f\n", burst.posted.size(), throughput.assigned,
              throughput.rejected, throughput.unawarded, rate_text(burst.posted.size(), post_s).c_str(),
              rate_text(burst.posted.size(), allocate_s).c_str(), percentile(throughput.latencies_ms, 0.5),
              percentile(throughput.latencies_ms, 0.99));
  std::printf("  (%.2f s from the first POST to the last 201, %.2f s to the last final award)\n", post_s, allocate_s);
}

void print_memory(const Memory& memory) {
  std::printf("\nresident memory after the run (VmRSS)\n");
  std::printf("  robot_agent: median %.1f MB, max %.1f MB (%zu processes)", percentile(memory.agents, 0.5),
              percentile(memory.agents, 1.0), memory.agents.size());
  for (const auto& [name, mb] : memory.others) std::printf("; %s %.1f MB", name.c_str(), mb);
  std::printf("\n");
}

int run(const Options& o) {
  const fs::path bin = hmr::launch::own_directory();
  hmr::launch::FleetProcesses fleet(o.launch, bin);
  const std::size_t agents = fleet.agent_count();
  std::printf("hmr_latency_benchmark: started sim_world, request_server and %zu robot agents (domain %llu, %s "
              "discovery, x%.0f, port %llu); logs in %s\n",
              agents, static_cast<unsigned long long>(o.launch.domain), o.launch.discovery.c_str(), o.launch.rtf,
              static_cast<unsigned long long>(o.launch.port), o.run_dir.c_str());

  // After the launcher set CYCLONEDDS_URI: this participant discovers the fleet as its parts do.
  hmr::dds::Participant participant =
      hmr::dds::join_domain(static_cast<std::uint32_t>(o.launch.domain), fleet.dds_security(), "monitor");
  AwardWatch awards(participant);
  std::optional<Breakdown> breakdown;
  if (o.breakdown) breakdown.emplace(participant, hmr::Fleet::load(fleet.fleet_file()).classes.size());
  auto http = client(o.launch.port, fleet);
  Progress progress;
  wait_for_fleet(o, fleet, *http, awards, progress);

  const std::vector<std::string> places = service_places(*http);
  const auto draws = draw_requests(o.warmup_requests + o.latency_requests + o.burst_requests, o.seed, places,
                                   hmr::Fleet::load(fleet.fleet_file()));
  const auto latency_draws = draws.begin() + static_cast<std::ptrdiff_t>(o.warmup_requests);
  const auto burst_draws = latency_draws + static_cast<std::ptrdiff_t>(o.latency_requests);

  // The fleet's first auctions run while Cyclone still matches the endpoints of 82 processes
  // (every pair, every topic), so they measure start-up, not allocation: reported on their own.
  const std::vector<Posted> first =
      o.warmup_requests ? latency_phase("warm-up", o, {draws.begin(), latency_draws}, *http, awards, fleet, progress)
                        : std::vector<Posted>{};
  const Outcome warmup = outcome(first, awards);
  Dashboards dashboards(o.dashboards, o.launch.port, fleet);
  const auto watched_from = Clock::now();
  const std::vector<Posted> single =
      o.latency_requests ? latency_phase("latency", o, {latency_draws, burst_draws}, *http, awards, fleet, progress)
                         : std::vector<Posted>{};
  const Outcome latency = outcome(single, awards);
  const Burst burst = o.burst_requests ? burst_phase(o, {burst_draws, draws.end()}, *http, awards, fleet, progress) : Burst{};
  const Outcome throughput = outcome(burst.posted, awards);
  dashboards.stop();
  const double watched_s = ms_between(watched_from, Clock::now()) / 1000;

  const Memory memory = resident_memory(fleet);  // once the fleet has done all of the above, before it stops
  fleet.stop();

  const std::string size = o.launch.robots_per_class
                               ? std::to_string(o.launch.robots_per_class) + " per class"
                               : std::string("the whole fleet");
  std::printf("\n%zu robot agents (%s), %s discovery, x%.0f, seed %llu\n", agents, size.c_str(),
              o.launch.discovery.c_str(), o.launch.rtf, static_cast<unsigned long long>(o.seed));
  print_latency(o, first, warmup, single, latency);
  print_throughput(o, burst, throughput);
  if (breakdown) print_breakdown(single, awards, *breakdown);
  print_memory(memory);
  if (dashboards.count())
    std::printf("\n%zu dashboards followed /api/v1/events through the latency and burst phases: %.0f events and "
                "%.1f kB a second each\n",
                dashboards.count(), static_cast<double>(dashboards.events()) / watched_s / static_cast<double>(dashboards.count()),
                static_cast<double>(dashboards.bytes()) / 1000 / watched_s / static_cast<double>(dashboards.count()));

  if (const std::size_t overtaken = warmup.award_before_answer + latency.award_before_answer + throughput.award_before_answer)
    std::printf("\nnote: %zu final awards arrived before their request's 201 (negative latencies, kept as measured)\n",
                overtaken);
  if (const std::size_t unawarded = warmup.unawarded + latency.unawarded + throughput.unawarded) {
    std::fprintf(stderr, "hmr_latency_benchmark: %zu requests had no final award after %.0f s (logs in %s)\n",
                 unawarded, o.award_timeout_s, o.run_dir.c_str());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a long job: its progress shows in a file or pipe as it happens
  Options o;
  o.launch.domain = 70;  // not the fleet's usual 42 / 8080: the benchmark can run beside a fleet
  o.launch.port = 18970;
  hmr::CommandLine cli("hmr_latency_benchmark",
                       "Starts the whole fleet on this machine (sim_world, request_server, one robot_agent per robot),\n"
                       "then measures allocation latency (HTTP 201 to the final award on hmr/awards) one request at a\n"
                       "time, throughput in a burst of requests, and every agent's resident memory. Ctrl-C stops\n"
                       "every process it started.");
  cli.option("fleet", "FILE", "Fleet file", o.launch.fleet_file);
  cli.option("map", "FILE", "Map file", o.launch.map_file);
  cli.option("robots-per-class", "N", "Start only the first N robots of each class (0: all)", o.launch.robots_per_class);
  cli.option("rtf", "X", "Real-time factor of the simulated world", o.launch.rtf);
  cli.option("domain", "N", "DDS domain id", o.launch.domain);
  cli.option("port", "N", "HTTP port of the request server", o.launch.port);
  cli.choice("discovery", {"multicast", "unicast"}, "Cyclone DDS discovery config (deploy/cyclonedds)", o.launch.discovery);
  cli.option("run-dir", "DIR", "Folder for logs, the database and the trace", o.run_dir);
  cli.flag("insecure", "The fleet with plain DDS (hmr_fleet --insecure); else with DDS Security, this process joining as\n"
           "      its monitor (up to 20 robots on one machine: docs/security.md)",
           o.launch.insecure);
  cli.option("warmup-requests", "N",
             "Requests posted one at a time first, while the fleet's endpoint discovery settles; reported apart",
             o.warmup_requests);
  cli.option("latency-requests", "N", "Requests of the latency phase, posted one at a time", o.latency_requests);
  cli.option("spacing-ms", "MS", "Least wall time between two requests of the latency phase", o.spacing_ms);
  cli.option("burst-requests", "K", "Requests of the throughput phase, posted as fast as possible", o.burst_requests);
  cli.option("burst-clients", "N", "HTTP client threads of the throughput phase", o.burst_clients);
  cli.option("seed", "N", "Seed of the requests (locations, types, demands)", o.seed);
  cli.option("dashboards", "N", "Event streams (/api/v1/events, as the dashboard follows it) open while measuring",
             o.dashboards);
  cli.flag("breakdown",
           "Also print where the latency phase's time goes, step by step, from the source timestamps of every\n"
           "auction message (this process then receives every bid too: not the run for the figures themselves)",
           o.breakdown);
  cli.option("window", "S", "Simulated seconds from posting to a request's (soft) deadline", o.window_s);
  cli.option("up-timeout", "S", "Give up if the fleet is not up after this many wall seconds", o.up_timeout_s);
  cli.option("grace", "S", "Wall seconds to wait once the fleet is up, before measuring", o.grace_s);
  cli.option("award-timeout", "S", "Wall seconds to wait for a request's final award", o.award_timeout_s);
  cli.parse_or_exit(argc, argv);
  if (o.latency_requests + o.burst_requests == 0) cli.usage_error("nothing to measure: --latency-requests and --burst-requests are both 0");
  if (o.burst_requests > 0 && o.burst_clients == 0) cli.usage_error("--burst-clients must be at least 1");
  if (o.window_s <= 0) cli.usage_error("--window must be positive");
  if (o.launch.rtf <= 0) cli.usage_error("--rtf must be positive");
  o.launch.run_dir = o.run_dir;

  hmr::launch::install_stop_handlers();
  try {
    return run(o);
  } catch (const Abort& e) {
    std::cerr << "\nhmr_latency_benchmark: " << e.what() << "\n";
    return e.exit_code;
  } catch (const std::exception& e) {
    std::cerr << "\nhmr_latency_benchmark: " << e.what() << "\n";
    return 1;
  }
}
