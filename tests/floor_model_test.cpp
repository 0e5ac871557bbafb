// The floor model (hmr/eval/floor_model.hpp): its fit, its file, and the in-process simulator
// driving robots through it.
#include "hmr/eval/floor_model.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <optional>

#include "hmr/eval/fleet_simulator.hpp"
#include "simulation_support.hpp"
#include "test_support.hpp"

namespace hmr {
namespace {

// Every class drives as planned and draws the energy it plans with; awards come at once.
FloorModel exact_floor(const Fleet& fleet) {
  FloorModel floor;
  floor.fleet = fleet.name;
  for (const RobotClass& c : fleet.classes) {
    const FloorDraws driving{{1.0}, {c.energy_factor}, 0};
    floor.classes.push_back({c.name, driving, driving, {{0.0}, {c.energy_factor}, 0}});
  }
  return floor;
}

FloorModel slow_floor(const Fleet& fleet, std::vector<double> ratios) {
  FloorModel floor = exact_floor(fleet);
  for (FloorClass& c : floor.classes) c.between_places.time = c.from_dock.time = ratios;
  return floor;
}

class FloorModelTest : public ::testing::Test {
 protected:
  Fleet fleet = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  DistanceTable map = test::hospital_corridor();
  std::vector<ServiceRequest> requests = test::generated_requests(fleet, map, 120, DeadlineConfig::mixed, 4);

  SimulationResult run(std::optional<FloorModel> floor, std::uint64_t seed = 1, bool learning = true) const {
    SimulationOptions options;
    options.class_travel = true;
    options.floor = std::move(floor);
    options.floor_learning = learning;
    options.seed = seed;
    return FleetSimulator(fleet, map, options).run(requests);
  }
};

TEST_F(FloorModelTest, QuantilesAreTakenAtTheMidpointsAndDrawnBetweenThem) {
  const std::vector<double> q = midpoint_quantiles({5, 1, 4, 2, 3}, 2);  // at 1/4 and 3/4 of 1..5
  ASSERT_EQ(q.size(), 2u);
  EXPECT_DOUBLE_EQ(q[0], 2.0);
  EXPECT_DOUBLE_EQ(q[1], 4.0);
  std::mt19937_64 rng(7);
  for (int i = 0; i < 100; ++i) {
    const double x = draw_quantile(q, rng);
    EXPECT_GE(x, 2.0);
    EXPECT_LE(x, 4.0);
  }
  EXPECT_EQ(draw_quantile({}, rng), 1.0);
}

TEST_F(FloorModelTest, TheFitSplitsLegsByKindAgainstTheColdStartAndKeepsTheMedianAward) {
  const RobotClass& cl0 = fleet.classes[0];
  const auto expected = [&](double meters, bool from_dock) {
    return millis_to_seconds(cl0.travel.expected.at(meters, cl0.speed_mps, from_dock));
  };
  std::vector<FloorLeg> legs;
  for (int i = 0; i < 50; ++i) {
    legs.push_back({0, false, false, 10.0, 1.2 * expected(10.0, false), 130.0, 100.0});  // 1.3 x eq. 3
    legs.push_back({0, false, true, 10.0, expected(10.0, false) + 20.0, 100.0, 100.0});  // 20 s queueing for a slot
    legs.push_back({0, true, false, 20.0, 0.8 * expected(20.0, true), 150.0, 100.0});    // out of a dock
  }
  const FloorModel model = fit_floor(fleet, legs, {1.0, 2.0, 9.0}, 3, 10);
  ASSERT_EQ(model.classes.size(), fleet.classes.size());
  const FloorClass& fitted = model.classes[0];
  EXPECT_EQ(fitted.legs(), 150u);
  EXPECT_NEAR(fitted.between_places.time[5], 1.2, 1e-3);
  EXPECT_DOUBLE_EQ(fitted.between_places.energy_ratio[5], 1.3);
  EXPECT_NEAR(fitted.to_dock.time[5], 20.0, 1e-3);
  EXPECT_NEAR(fitted.from_dock.time[5], 0.8, 1e-3);
  EXPECT_DOUBLE_EQ(fitted.from_dock.energy_ratio[5], 1.5);
  EXPECT_EQ(model.classes[1].between_places.time, std::vector<double>{1.0});  // no legs: as expected
  EXPECT_EQ(model.classes[1].to_dock.time, std::vector<double>{0.0});
  EXPECT_EQ(model.award_delay, 2000);
}

TEST_F(FloorModelTest, AModelSavedLoadsBackAndABadOneIsRefusedNamingTheField) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("hmr_floor_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  FloorModel model = slow_floor(fleet, {1.1, 1.4});
  model.award_delay = 1500;
  model.save((dir / "floor.json").string());
  const FloorModel back = FloorModel::load((dir / "floor.json").string(), fleet);
  EXPECT_EQ(back.award_delay, 1500);
  EXPECT_EQ(back.classes[2].between_places.time, (std::vector<double>{1.1, 1.4}));
  EXPECT_EQ(back.classes[2].to_dock.time, std::vector<double>{0.0});

  std::ofstream((dir / "bad.json").string()) << R"({"award_delay_s": 1, "classes": [{"name": "CL9"}]})";
  try {
    FloorModel::load((dir / "bad.json").string(), fleet);
    FAIL() << "a floor model of another fleet was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("classes"), std::string::npos) << e.what();
  }
  model.classes[1].name = "CL9";
  model.save((dir / "renamed.json").string());
  EXPECT_THROW(FloorModel::load((dir / "renamed.json").string(), fleet), std::runtime_error);
  std::filesystem::remove_all(dir);
}

TEST_F(FloorModelTest, OnAFloorThatDrivesAsPlannedTheFleetServesAsIdeally) {
  const SimulationResult ideal = run(std::nullopt);
  // Not learning: legs exactly as expected would teach a bound bolder than the cold start's.
  const SimulationResult floor = run(exact_floor(fleet), 1, false);
  test::check_invariants(fleet, requests, floor);
  EXPECT_EQ(floor.completed, ideal.completed);
  EXPECT_EQ(floor.rejected, ideal.rejected);
  EXPECT_NEAR(millis_to_seconds(floor.total_penalty), millis_to_seconds(ideal.total_penalty), 1.0);
  EXPECT_EQ(floor.reauctions, 0u);
}

TEST_F(FloorModelTest, ASlowFloorServesLessOrLaterAndLosesNoRequest) {
  const SimulationResult ideal = run(std::nullopt);
  const SimulationResult slow = run(slow_floor(fleet, {1.2, 1.6, 2.4}));
  test::check_invariants(fleet, requests, slow, test::HardDeadlines::may_be_late);  // each delivered once or rejected
  std::size_t hard_late = 0;
  for (const RequestOutcome& o : slow.outcomes)
    hard_late += o.state == RequestOutcome::State::completed && o.penalty > 0 &&
                 requests[static_cast<std::size_t>(o.id - 1)].hard();
  EXPECT_GT(hard_late, 0u);  // legs up to 2.4 x their plan: what the floor does to hard deadlines
  EXPECT_GT(slow.total_penalty, ideal.total_penalty);
  EXPECT_LE(slow.completed, ideal.completed);
}

TEST_F(FloorModelTest, AnAwardThatComesLaterRejectsMoreTightRequests) {
  requests = test::generated_requests(fleet, map, 120, DeadlineConfig::e, 4);
  FloorModel slow_awards = exact_floor(fleet);
  slow_awards.award_delay = seconds_to_millis(20);
  EXPECT_GT(run(slow_awards).rejected, run(exact_floor(fleet)).rejected);
}

TEST_F(FloorModelTest, ARunIsDeterministicForItsSeed) {
  const FloorModel floor = slow_floor(fleet, {0.9, 1.3, 2.0});
  const SimulationResult a = run(floor, 5), b = run(floor, 5), c = run(floor, 6);
  EXPECT_EQ(a.total_penalty, b.total_penalty);
  ASSERT_EQ(a.events.size(), b.events.size());
  for (std::size_t i = 0; i < a.events.size(); ++i) EXPECT_EQ(a.events[i].event, b.events[i].event);
  EXPECT_NE(a.total_penalty, c.total_penalty);  // another seed, other draws
}


// Legs 1.3-2 x the cold start's expected time, deadlines E (the tightest), seeds 1-3: sums.
class SlowFloorTest : public FloorModelTest {
 protected:
  struct Sums {
    std::size_t rejected = 0, hard_late = 0, reauctions = 0;
  };
  Sums over_seeds(const FloorModel& floor, bool learning) {
    requests = test::generated_requests(fleet, map, 120, DeadlineConfig::e, 4);
    Sums sums;
    for (std::uint64_t seed : {1, 2, 3}) {
      const SimulationResult r = run(floor, seed, learning);
      sums.rejected += r.rejected;
      sums.reauctions += r.reauctions;
      for (const RequestOutcome& o : r.outcomes)
        sums.hard_late += o.state == RequestOutcome::State::completed && o.penalty > 0 &&
                          requests[static_cast<std::size_t>(o.id - 1)].hard();
    }
    return sums;
  }
  FloorModel slow = slow_floor(fleet, {1.3, 1.6, 2.0});
};

TEST_F(SlowFloorTest, AClassThatLearnsItsLegsAreSlowAcceptsFewerHardRequestsAndDeliversFewerLate) {
  const Sums learning = over_seeds(slow, true), fixed = over_seeds(slow, false);
  EXPECT_GT(learning.rejected, fixed.rejected);
  EXPECT_LT(learning.hard_late, fixed.hard_late);
}

TEST_F(SlowFloorTest, AtTheLastReportThatCanARobotReleasesAHardRequestLateAtTheBound) {
  FloorModel no_reports = slow;
  no_reports.report_interval = 0;  // bodies never report: only a leg's planned end tells
  const Sums reporting = over_seeds(slow, true), silent = over_seeds(no_reports, true);
  EXPECT_GT(reporting.reauctions, silent.reauctions);
  EXPECT_LT(reporting.hard_late, silent.hard_late);
}

}  // namespace
}  // namespace hmr
