// Cross-check (issue 4): one scenario, 16 robots (4 of each class) and 40 requests, played through
// the distributed fleet (sim_world, request_server and 16 robot_agent processes over Cyclone DDS,
// the requests posted over HTTP by hmr_load) and through the in-process simulator the experiment
// runner uses, planned as the agents plan (their energy reserve, per-class speed factors, the
// hard-deadline margin). The two must agree: completed and rejected counts within 10 % of the
// requests, mean penalty within 20 %.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>

#include "hmr/eval/allocators.hpp"
#include "hmr/eval/scenario.hpp"
#include "hmr/map.hpp"
#include "fleet_harness.hpp"  // last: it includes httplib

namespace hmr {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

struct Outcome {
  std::size_t completed = 0, rejected = 0, other = 0;
  double penalty_s = 0.0;
  double mean_penalty_s() const { return completed ? penalty_s / static_cast<double>(completed) : 0.0; }
};

TEST(FleetCrossCheck, TheDistributedFleetAndTheSimulatorAgreeOnOneScenario) {
  // Both plan alike: the agents' energy reserve and hard-deadline margin (without them bodies
  // run flat and hard requests arrive late), and the fleet file's travel model, what bodies that
  // turn, brake at corners and give way make on this map (not learned: the simulator cannot).
  // They differ in what executes the plans: bodies in sim_world, against the plans' own times.
  // Free robots wait where they are, as the simulator's robots do here: with the agents' default
  // (spread over the service places) the counts agree too (31 / 9 both, 2026-12-21) but the
  // live mean penalty is 58-65 s against the simulator's 39 s: the trips to the waiting places
  // cost CL0s more energy on the floor than planned, and more charges hold soft requests on board
  // (docs/model.md, "Where free robots wait").
  test::RunningFleet fleet("crosscheck", 4, 10.0, {.agent_args = {"--travel", "fleet", "--idle-wait", "stay"}});
  const Map map = Map::load(std::string(HMR_DATA_DIR) + "/maps/hospital.map");
  ScenarioParams params;
  params.requests = 40;
  params.seed = 4;
  params.deadlines = DeadlineConfig::mixed;
  const Scenario scenario = generate_scenario(params, fleet.fleet(), map.distances());
  const auto scenario_file = fleet.dir() / "scenario.json";
  save_scenario(scenario_file, scenario, fleet.fleet(), map.distances());

  SimulationOptions options;
  options.planning.energy_reserve = 0.1;  // robot_agent's default
  options.class_travel = true;  // with the charge's wait for a slot, as robot_agent plans
  options.planning.bound_sum = BoundSum::quadrature;  // robot_agent's default
  options.planning.hard_deadline_margin = static_cast<Millis>(1000.0 * fleet.fleet().hard_deadline_margin_s);
  const SimulationResult simulated = simulate("hmr-odta", fleet.fleet(), map.distances(), scenario.requests, options);

  ASSERT_TRUE(fleet.up(240s)) << fleet.logs();
  test::ChildProcess load({(test::bin_dir() / "hmr_load").string(), "--server",
                           "http://127.0.0.1:" + std::to_string(fleet.port()), "--fleet", fleet.fleet_file().string(),
                           "--scenario", scenario_file.string(), "--timeout", "300"},
                          fleet.dir() / "hmr_load.log", fleet.env());
  const auto status = load.wait(420s);
  ASSERT_TRUE(status) << "hmr_load did not finish\n" << load.log();
  ASSERT_EQ(*status, 0) << load.log();

  Outcome live;
  const json list = fleet.get("/api/v1/requests?limit=100");
  ASSERT_EQ(list.value("total", 0), 40) << list.dump();
  for (const json& r : list["requests"]) {
    if (r["status"] == "completed") {
      ++live.completed;
      live.penalty_s += r["penalty_s"].get<double>();
    } else if (r["status"] == "rejected") {
      ++live.rejected;
    } else {
      ++live.other;
    }
  }
  const double simulated_mean = simulated.mean_penalty_s();
  std::printf("40 requests, 16 robots: distributed %zu completed, %zu rejected, mean penalty %.2f s; "
              "simulator %zu completed, %zu rejected, mean penalty %.2f s\n",
              live.completed, live.rejected, live.mean_penalty_s(), simulated.completed, simulated.rejected,
              simulated_mean);
  EXPECT_EQ(live.other, 0u) << "requests neither completed nor rejected";
  const double tolerance = 0.1 * static_cast<double>(scenario.requests.size());
  EXPECT_LE(std::abs(static_cast<double>(live.completed) - static_cast<double>(simulated.completed)), tolerance);
  EXPECT_LE(std::abs(static_cast<double>(live.rejected) - static_cast<double>(simulated.rejected)), tolerance);
  EXPECT_GE(simulated.completed, 20u);  // not vacuous: most of the stream is served
  EXPECT_GT(simulated_mean, 1.0);       // and late enough for the penalty comparison to mean something
  EXPECT_LE(std::abs(live.mean_penalty_s() - simulated_mean), 0.2 * simulated_mean) << load.log();
  EXPECT_TRUE(fleet.exited().empty()) << fleet.exited().front();
}

}  // namespace
}  // namespace hmr
