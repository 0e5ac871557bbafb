// Runs the allocation core in process on a fleet and a request stream (generated or from a
// scenario file) and prints the outcome: the quickest way to see HMR-ODTA, or a baseline
// allocator, work end to end.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>

#include "hmr/eval/allocators.hpp"
#include "hmr/eval/scenario.hpp"
#include "hmr/eval/simulation_trace.hpp"
#include "hmr/map.hpp"
#include "hmr/waiting_places.hpp"
#include "hmr/process/command_line.hpp"
#include "hmr/validation.hpp"

namespace {

struct Options {
  std::string fleet = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
  std::string map = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  std::string scenario, save_scenario, trace, floor;
  std::uint64_t requests = 120;
  std::uint64_t seed = 1;
  std::string deadlines = "E-10E";
  double hard_fraction = 0.5;
  double stat_fraction = 0.0, urgent_fraction = 0.0;
  std::string priorities = "weigh";
  std::string allocator = "hmr-odta";
  std::string capacity = "whole-list", penalty = "total", bids = "fast";
  std::string travel = "nominal", idle_wait = "stay", bound_sum = "quadrature";
};

// By the priorities the requests were sent with (also when the run ignored them), once any is
// not routine: how the stat requests fared against the others.
void print_priorities(const hmr::SimulationResult& r, const std::vector<hmr::ServiceRequest>& requests) {
  std::map<hmr::RequestId, hmr::Priority> priority;
  bool any = false;
  for (const hmr::ServiceRequest& request : requests) {
    priority[request.id] = request.priority;
    any = any || request.priority != hmr::Priority::routine;
  }
  if (!any) return;
  struct Row {
    int requests = 0, completed = 0, rejected = 0, late = 0;
    hmr::Millis lateness = 0;
  };
  std::map<hmr::Priority, Row> rows;
  for (const auto& o : r.outcomes) {
    Row& row = rows[priority[o.id]];
    ++row.requests;
    row.completed += o.state == hmr::RequestOutcome::State::completed;
    row.rejected += o.state == hmr::RequestOutcome::State::rejected;
    if (o.state == hmr::RequestOutcome::State::completed) {
      row.lateness += o.penalty;
      row.late += o.penalty > 0;
    }
  }
  std::printf("\n  %-9s %9s %10s %9s %10s %15s\n", "priority", "requests", "completed", "rejected", "late",
              "mean lateness");
  for (auto p : {hmr::Priority::stat, hmr::Priority::urgent, hmr::Priority::routine}) {
    if (!rows.contains(p)) continue;
    const Row& row = rows[p];
    std::printf("  %-9s %9d %10d %9d %10d %13.2f s\n", hmr::to_string(p), row.requests, row.completed, row.rejected,
                row.late, row.completed ? hmr::millis_to_seconds(row.lateness) / row.completed : 0.0);
  }
}

void print_summary(const hmr::Fleet& fleet, const hmr::SimulationResult& r, const std::vector<hmr::ServiceRequest>& requests) {
  std::map<hmr::RequestId, bool> hard;
  for (const hmr::ServiceRequest& request : requests) hard[request.id] = request.hard();
  int hard_late = 0;
  for (const auto& o : r.outcomes)
    hard_late += o.state == hmr::RequestOutcome::State::completed && o.penalty > 0 && hard[o.id];
  std::printf("\n  %-9s %10s %9s %14s %13s %10s\n", "requests", "completed", "rejected", "total penalty", "mean penalty",
              "hard late");
  std::printf("  %-9zu %10zu %9zu %12.1f s %11.2f s %10d\n", requests.size(), r.completed, r.rejected,
              hmr::millis_to_seconds(r.total_penalty), r.mean_penalty_s(), hard_late);

  struct ClassRow {
    int won = 0, late = 0, charges = 0;
    hmr::Millis penalty = 0;
  };
  std::vector<ClassRow> rows(fleet.classes.size());
  for (const auto& o : r.outcomes) {
    if (o.state != hmr::RequestOutcome::State::completed) continue;
    ClassRow& row = rows[static_cast<std::size_t>(o.robot.cls)];
    ++row.won;
    row.penalty += o.penalty;
    row.late += o.penalty > 0;
  }
  for (const auto& e : r.events)
    if (e.event.kind == hmr::ExecutionEvent::Kind::charge_start) ++rows[static_cast<std::size_t>(e.robot.cls)].charges;
  std::printf("\n  %-6s %6s %5s %11s %5s %11s %8s\n", "class", "robots", "eta", "delivered", "late", "penalty", "charges");
  for (std::size_t c = 0; c < rows.size(); ++c)
    std::printf("  %-6s %6d %5.2f %11d %5d %9.1f s %8d\n", fleet.classes[c].name.c_str(), fleet.classes[c].robot_count,
                fleet.efficiency(static_cast<int>(c)), rows[c].won, rows[c].late,
                hmr::millis_to_seconds(rows[c].penalty), rows[c].charges);

  std::map<hmr::Infeasibility, int> reasons;
  for (const auto& o : r.outcomes)
    if (o.state == hmr::RequestOutcome::State::rejected) ++reasons[o.reason];
  if (!reasons.empty()) {
    std::printf("\n  rejected because:");
    for (const auto& [reason, count] : reasons) std::printf("  %s %d", hmr::to_string(reason), count);
    std::printf("\n");
  }
  print_priorities(r, requests);
  std::printf("  last delivery at %.1f s\n", hmr::millis_to_seconds(r.makespan));
  if (r.reauctions) std::printf("  requests dropped or released and auctioned again: %zu\n", r.reauctions);
}

// The options, or exit 0 on --help and 2 on misuse.
Options parse_options(int argc, char** argv) {
  Options o;
  hmr::CommandLine cli("hmr_sim",
                       "Allocates a request stream to a robot fleet with HMR-ODTA or a baseline allocator, in process\n"
                       "and in simulated time, and prints completed and rejected requests and penalties.");
  cli.choice("allocator", hmr::allocator_names(), "Allocation policy (docs/baselines.md)", o.allocator);
  cli.option("fleet", "FILE", "Fleet file (robot classes, Tables 1-3)", o.fleet);
  cli.option("map", "FILE", "Map: our .map text format or a ROS map_server .yaml", o.map);
  cli.option("scenario", "FILE", "Play this scenario file instead of generating requests", o.scenario);
  cli.option("requests", "N", "Number of generated requests", o.requests);
  cli.option("seed", "N", "Seed of the generated requests and of ga-mr's search", o.seed);
  cli.choice("deadlines", {"E", "2E", "5E-10E", "E-10E"}, "Deadline configuration of section 5.2", o.deadlines);
  cli.option("hard-fraction", "X", "Share of generated requests with hard deadlines", o.hard_fraction);
  cli.option("stat-fraction", "X", "Share of generated requests of priority stat (docs/model.md, \"Priorities\")",
             o.stat_fraction);
  cli.option("urgent-fraction", "X", "Share of generated requests of priority urgent", o.urgent_fraction);
  cli.choice("priorities", {"weigh", "ignore"},
             "Robots weigh lateness by priority, or plan every request as routine (the same stream,\n"
             "      reported by the priorities it was sent with)", o.priorities);
  cli.option("save-scenario", "FILE", "Write the generated requests as a scenario file", o.save_scenario);
  cli.choice("capacity", {"whole-list", "on-board"}, "Eq. 7 as written (whole SRL) or load on board", o.capacity);
  cli.choice("penalty", {"total", "marginal"}, "hmr-odta's bids compare the schedule's total or added penalty",
             o.penalty);
  cli.choice("bids", {"fast", "stn"}, "Bid computation: fast path or Floyd-Warshall reference", o.bids);
  cli.option("trace", "FILE", "Write the lifecycle trace as JSON Lines (docs/trace.md)", o.trace);
  cli.choice("travel", {"nominal", "fleet"},
             "Leg times planned: the paper's d/v, or each class's travel model from the fleet file\n"
             "      (what the agents start from, with a charge's wait for a slot in hard deadlines' bound);\n"
             "      execution is ideal unless --floor", o.travel);
  cli.option("floor", "FILE",
             "Execute on this floor model fitted from live runs (hmr_fit_floor; deploy/config/floor-*.json)\n"
             "      instead of ideally, planning as the agents do (implies --travel fleet)", o.floor);
  cli.choice("bound-sum", {"linear", "quadrature"},
             "With --travel fleet: how leg bounds add up for hard deadlines (robot_agent --bound-sum)", o.bound_sum);
  cli.choice("idle-wait", {"stay", "spread"},
             "Where free robots wait: where they are (the paper's), or spread over the service places", o.idle_wait);
  cli.parse_or_exit(argc, argv);
  if (o.hard_fraction < 0 || o.hard_fraction > 1) cli.usage_error("--hard-fraction must be between 0 and 1");
  if (o.stat_fraction < 0 || o.urgent_fraction < 0 || o.stat_fraction + o.urgent_fraction > 1)
    cli.usage_error("--stat-fraction and --urgent-fraction must be shares adding up to at most 1");
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_options(argc, argv);

  try {
    const hmr::Map map = hmr::Map::load(o.map);
    const hmr::Fleet fleet = hmr::Fleet::load(o.fleet);
    const hmr::DistanceTable& distances = map.distances();
    fleet.check_against(distances, o.fleet);

    hmr::Scenario scenario;
    if (!o.scenario.empty()) {
      scenario = hmr::load_scenario(o.scenario, fleet, distances);
    } else {
      hmr::ScenarioParams p;
      p.requests = o.requests;
      p.seed = o.seed;
      p.deadlines = *hmr::parse_deadline_config(o.deadlines);
      p.hard_fraction = o.hard_fraction;
      p.stat_fraction = o.stat_fraction;
      p.urgent_fraction = o.urgent_fraction;
      scenario = hmr::generate_scenario(p, fleet, distances);
    }
    if (!o.save_scenario.empty()) hmr::save_scenario(o.save_scenario, scenario, fleet, distances);

    hmr::SimulationOptions options;
    options.planning.capacity = o.capacity == "on-board" ? hmr::CapacityRule::on_board : hmr::CapacityRule::whole_list;
    options.winner.penalty = o.penalty == "marginal" ? hmr::PenaltyBasis::marginal : hmr::PenaltyBasis::total;
    options.bid_method = o.bids == "stn" ? hmr::BidMethod::stn_reference : hmr::BidMethod::fast;
    options.class_travel = o.travel == "fleet" || !o.floor.empty();
    if (!o.floor.empty()) options.floor = hmr::FloorModel::load(o.floor, fleet);
    options.planning.bound_sum = o.bound_sum == "linear" ? hmr::BoundSum::linear : hmr::BoundSum::quadrature;
    if (o.idle_wait == "spread") options.waiting_places = hmr::waiting_places(fleet, map);

    std::size_t hard = 0;
    for (const auto& r : scenario.requests) hard += r.hard();
    std::printf("fleet %s: %zu robots in %zu classes; map %s: %zu locations, %zu docks\n", fleet.name.c_str(),
                fleet.robot_count(), fleet.classes.size(), map.name().c_str(), distances.size(),
                distances.docks().size());
    std::printf("scenario %s: %zu requests (%zu hard) arriving over %.1f s\n", scenario.name.c_str(),
                scenario.requests.size(), hard,
                scenario.requests.empty() ? 0.0 : hmr::millis_to_seconds(scenario.requests.back().arrival));
    std::printf("allocator %s: penalty %s, capacity %s, bids %s; execution %s\n", o.allocator.c_str(), o.penalty.c_str(),
                o.capacity.c_str(), o.bids.c_str(), o.floor.empty() ? "ideal" : ("on the floor model " + o.floor).c_str());

    const auto started = std::chrono::steady_clock::now();
    options.seed = o.seed;
    std::vector<hmr::ServiceRequest> planned = scenario.requests;
    if (o.priorities == "ignore")
      for (hmr::ServiceRequest& r : planned) r.priority = hmr::Priority::routine;
    const hmr::SimulationResult result = hmr::simulate(o.allocator, fleet, distances, planned, options);
    const double wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();

    print_summary(fleet, result, scenario.requests);
    std::printf("  allocated and simulated in %.0f ms of wall time\n", wall_ms);
    if (!o.trace.empty()) {
      std::ofstream out(o.trace);
      if (!out) throw std::runtime_error("cannot write " + o.trace);
      hmr::write_trace(out, hmr::simulation_trace(scenario.requests, result, distances));
      std::printf("  trace written to %s\n", o.trace.c_str());
    }
  } catch (const std::exception& e) {
    std::cerr << "hmr_sim: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
