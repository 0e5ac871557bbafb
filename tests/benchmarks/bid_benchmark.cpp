// Bid computation time against schedule length: the fast path versus the Floyd-Warshall STN
// reference, on the shipped hospital map and fleet. Prints medians over repeated batches and
// their ratio measured in the same run, and checks the two return identical bids.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "hmr/bid.hpp"
#include "hmr/map.hpp"
#include "hmr/process/command_line.hpp"

namespace {

using Clock = std::chrono::steady_clock;
volatile hmr::Millis g_sink = 0;

struct Case {
  hmr::RobotPlanState state;
  std::vector<hmr::ScheduledRequest> srl;
  std::vector<hmr::Stop> sequence;
  hmr::ServiceRequest extra;
};

// A schedule of `length` requests built the way a robot builds one: by winning them one by one.
Case make_case(const hmr::RobotPlanner& planner, const hmr::DistanceTable& map, std::size_t length, std::mt19937_64& rng) {
  std::vector<hmr::LocationId> places;
  for (std::size_t i = 0; i < map.size(); ++i)
    if (!map.is_dock(static_cast<hmr::LocationId>(i))) places.push_back(static_cast<hmr::LocationId>(i));
  auto pick = [&] { return places[rng() % places.size()]; };
  auto random_request = [&](hmr::RequestId id) {
    hmr::ServiceRequest r;
    r.id = id;
    r.pickup = pick();
    do r.dropoff = pick();
    while (r.dropoff == r.pickup);
    r.demand_kg = 1.0 + static_cast<double>(rng() % 30) / 10.0;  // 1-4 kg: 12 fit in 60 kg
    r.earliest = static_cast<hmr::Millis>(rng() % 60000);
    r.deadline = r.earliest + 300000 + static_cast<hmr::Millis>(rng() % 900000);
    r.constraint = rng() % 4 == 0 ? hmr::TimeConstraint::hard : hmr::TimeConstraint::soft;
    return r;
  };
  Case c;
  c.state = {map.docks().front(), 0, planner.robot_class().initial_energy_j};
  hmr::RequestId id = 1;
  while (c.srl.size() < length) {
    const hmr::ServiceRequest r = random_request(id++);
    const hmr::Bid bid = hmr::compute_bid(planner, c.state, c.srl, c.sequence, r);
    if (bid.feasible()) hmr::apply_bid(c.srl, c.sequence, r, bid);
  }
  c.extra = random_request(id);
  c.extra.constraint = hmr::TimeConstraint::soft;
  return c;
}

// Median over `batches` of the mean time per bid in a batch of at least `min_seconds`.
double median_microseconds(const std::vector<Case>& cases, const hmr::RobotPlanner& planner, hmr::BidMethod method,
                           int batches, double min_seconds) {
  std::vector<double> per_bid;
  for (int b = 0; b < batches; ++b) {
    std::size_t bids = 0;
    const auto start = Clock::now();
    double elapsed = 0;
    do {
      for (const Case& c : cases) {
        const hmr::Bid bid = hmr::compute_bid(planner, c.state, c.srl, c.sequence, c.extra, {}, method);
        g_sink = g_sink + bid.penalty;  // a use the optimiser cannot drop
        ++bids;
      }
      elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    } while (elapsed < min_seconds);
    per_bid.push_back(elapsed * 1e6 / static_cast<double>(bids));
  }
  std::sort(per_bid.begin(), per_bid.end());
  return per_bid[per_bid.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::string map_file = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  std::string fleet_file = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
  std::uint64_t max_length = 12, cases_per_length = 20, batches = 7;
  double min_seconds = 0.02;
  hmr::CommandLine cli("hmr_bid_benchmark",
                       "Times bid computation (algorithm 3) for schedules of 1..N requests: fast path versus the\n"
                       "Floyd-Warshall STN reference. Prints medians and their ratio.");
  cli.option("map", "FILE", "Map file", map_file);
  cli.option("fleet", "FILE", "Fleet file; class CL0 is the bidder", fleet_file);
  cli.option("max-length", "N", "Longest schedule, in requests", max_length);
  cli.option("cases", "N", "Random schedules per length", cases_per_length);
  cli.option("batches", "N", "Timed batches per figure (the median is printed)", batches);
  cli.option("batch-seconds", "S", "Minimum duration of one batch", min_seconds);
  cli.parse_or_exit(argc, argv);

  try {
    const hmr::Map map = hmr::Map::load(map_file);
    const hmr::Fleet fleet = hmr::Fleet::load(fleet_file);
    const hmr::EnergyModel energy(fleet.energy);
    const hmr::RobotPlanner planner(fleet.classes[0], fleet.efficiency(0), map.distances(), energy);
    std::mt19937_64 rng(2024);

    std::printf("bid time per call, median of %llu batches, %llu schedules per length (class %s)\n\n",
                static_cast<unsigned long long>(batches), static_cast<unsigned long long>(cases_per_length),
                fleet.classes[0].name.c_str());
    std::printf("%8s %6s %12s %16s %9s %10s\n", "requests", "stops", "fast (us)", "Floyd-W. (us)", "ratio", "identical");
    bool all_identical = true;
    for (std::size_t length = 1; length <= max_length; ++length) {
      std::vector<Case> cases;
      for (std::size_t k = 0; k < cases_per_length; ++k) cases.push_back(make_case(planner, map.distances(), length, rng));
      bool identical = true;
      for (const Case& c : cases)
        identical &= hmr::compute_bid(planner, c.state, c.srl, c.sequence, c.extra, {}, hmr::BidMethod::fast) ==
                     hmr::compute_bid(planner, c.state, c.srl, c.sequence, c.extra, {}, hmr::BidMethod::stn_reference);
      all_identical &= identical;
      const double fast = median_microseconds(cases, planner, hmr::BidMethod::fast, static_cast<int>(batches), min_seconds);
      const double reference =
          median_microseconds(cases, planner, hmr::BidMethod::stn_reference, static_cast<int>(batches), min_seconds);
      std::printf("%8zu %6zu %12.2f %16.1f %8.0fx %10s\n", length, cases.front().sequence.size(), fast, reference,
                  reference / fast, identical ? "yes" : "NO");
      std::fflush(stdout);
    }
    if (!all_identical) {
      std::fprintf(stderr, "hmr_bid_benchmark: the fast path and the reference disagree\n");
      return 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hmr_bid_benchmark: %s\n", e.what());
    return 1;
  }
  return 0;
}
