// The experiment study's pure parts: the results CSV, the grid, and the report's tables.
#include <gtest/gtest.h>

#include <sstream>
#include <stdexcept>

#include "hmr/eval/allocators.hpp"
#include "hmr/map.hpp"
#include "study/experiment_grid.hpp"
#include "study/plot.hpp"
#include "study/report.hpp"

namespace hmr {
namespace {

RunRecord record(std::string allocator, std::size_t requests, std::uint64_t run, std::size_t rejected,
                 double penalty, std::string deadlines = "E", std::string fleet = "er-ua") {
  RunRecord r;
  r.key = {std::move(allocator), std::move(fleet), std::move(deadlines), requests, run};
  r.seed = scenario_seed(requests, run);
  r.completed = requests - rejected;
  r.rejected = rejected;
  r.total_penalty_s = penalty;
  r.mean_penalty_s = r.completed ? penalty / static_cast<double>(r.completed) : 0;
  r.wall_ms = 12.345;
  return r;
}

TEST(ResultsCsv, RoundTripsEveryField) {
  std::vector<RunRecord> records{record("hmr-odta", 40, 1, 3, 123.456), record("eepi", 280, 50, 0, 0, "5E-10E"),
                                 record("ga-mr", 160, 7, 9, 1.0 / 3, "E-10E", "ur-ua")};
  records[2].mean_penalty_s = 0.1 + 0.2;  // needs all 17 digits
  std::stringstream csv;
  write_results_csv(csv, records);
  EXPECT_EQ(csv.str().substr(0, csv.str().find('\n')), results_csv_header());
  EXPECT_EQ(read_results_csv(csv), records);
}

TEST(ResultsCsv, NamesTheBadLine) {
  std::stringstream wrong_header("allocator,fleet\n");
  EXPECT_THROW(read_results_csv(wrong_header), std::runtime_error);
  std::stringstream bad(results_csv_header() + "\n" + to_csv_row(record("hmr-odta", 40, 1, 0, 0)) +
                        "\nhmr-odta,er-ua,E,forty,1,40001,40,0,0,0,1\n");
  try {
    read_results_csv(bad, "r.csv");
    FAIL() << "a bad row was read";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "r.csv:3: column requests: 'forty' is not a number");
  }
  std::stringstream short_row(results_csv_header() + "\nhmr-odta,er-ua,E\n");
  EXPECT_THROW(read_results_csv(short_row), std::runtime_error);
}

TEST(ExperimentGrid, ParsesListsAndRefusesBadOnes) {
  EXPECT_EQ(parse_size_list("40,80,280"), (std::vector<std::size_t>{40, 80, 280}));
  for (const char* bad : {"", "40,", "40,x", "40,40", "0", "-40", "4 0"})
    EXPECT_THROW(parse_size_list(bad), std::invalid_argument) << bad;
  EXPECT_EQ(parse_deadline_list("E,E-10E"), (std::vector{DeadlineConfig::e, DeadlineConfig::mixed}));
  EXPECT_THROW(parse_deadline_list("3E"), std::invalid_argument);
  EXPECT_EQ(parse_allocator_list("all"), allocator_names());
  EXPECT_EQ(parse_allocator_list("hmr-odta"), std::vector<std::string>{"hmr-odta"});
  EXPECT_THROW(parse_allocator_list("hmr-odta,magic"), std::invalid_argument);
  EXPECT_THROW(parse_fleet_names("er-ua,../etc"), std::invalid_argument);
}

TEST(ExperimentGrid, EnumeratesThePapersGridWithAllocatorsInnermost) {
  const ExperimentGrid paper;
  EXPECT_EQ(grid_runs(paper).size(), 2 * 4 * 7 * 50 * allocator_names().size());
  ExperimentGrid small;
  small.fleets = {"er-ua"};
  small.deadlines = {DeadlineConfig::two_e};
  small.sizes = {40, 80};
  small.runs = 2;
  small.allocators = {"hmr-odta", "other"};
  const std::vector<RunKey> runs = grid_runs(small);
  ASSERT_EQ(runs.size(), 8u);
  EXPECT_EQ(runs[0], (RunKey{"hmr-odta", "er-ua", "2E", 40, 1}));
  EXPECT_EQ(runs[1], (RunKey{"other", "er-ua", "2E", 40, 1}));
  EXPECT_EQ(runs[7], (RunKey{"other", "er-ua", "2E", 80, 2}));
}

TEST(ExperimentGrid, EveryAllocatorAndFleetOfACellPlaysTheSameRequests) {
  const ScenarioParams a = scenario_params({"hmr-odta", "er-ua", "5E-10E", 120, 7});
  const ScenarioParams b = scenario_params({"eepi", "ur-ua", "5E-10E", 120, 7});
  EXPECT_EQ(a.seed, 120007u);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.requests, 120u);
  EXPECT_EQ(a.deadlines, DeadlineConfig::five_to_ten_e);
  EXPECT_NE(scenario_params({"hmr-odta", "er-ua", "E", 160, 7}).seed, a.seed);
}

TEST(ExperimentGrid, ARunIsDeterministic) {
  const Map map = Map::load(std::string(HMR_DATA_DIR) + "/maps/hospital.map");
  const Fleet fleet = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-ur-ua.json");
  const RunKey key{"hmr-odta", "ur-ua", "E", 40, 1};
  RunRecord first = run_experiment(key, fleet, map.distances());
  RunRecord second = run_experiment(key, fleet, map.distances());
  EXPECT_EQ(first.completed + first.rejected, 40u);
  EXPECT_GT(first.wall_ms, 0);
  first.wall_ms = second.wall_ms = 0;
  EXPECT_EQ(first, second);
}

// Two sizes per paper range and three runs; eepi and ga-mr are names only (the report reads
// whatever the CSV holds).
std::vector<RunRecord> three_allocators() {
  std::vector<RunRecord> rows;
  for (std::size_t size : {40, 160, 280})
    for (std::uint64_t run = 1; run <= 3; ++run) {
      const double scale = static_cast<double>(size) / 40;
      rows.push_back(record("hmr-odta", size, run, run, 10 * scale));
      rows.push_back(record("eepi", size, run, 2 * run, 30 * scale + static_cast<double>(run)));
      rows.push_back(record("ga-mr", size, run, 3 * run, 20 * scale));
    }
  return rows;
}

TEST(Report, PercentDifferencesOverThePapersRanges) {
  const report::Results results(three_allocators());
  EXPECT_EQ(results.allocators(), (std::vector<std::string>{"hmr-odta", "eepi", "ga-mr"}));
  const auto comparisons = results.comparisons();
  ASSERT_EQ(comparisons.size(), 3u);
  EXPECT_EQ(comparisons[0].label(), "eepi vs hmr-odta");
  EXPECT_EQ(comparisons[2].label(), "eepi vs ga-mr");
  // Rejected: hmr-odta's mean is 2 at every size, eepi's 4: (4 - 2) / 3 = +66.67 %.
  EXPECT_NEAR(*results.percent_difference("er-ua", "E", comparisons[0], {40, 160}, report::Metric::rejected),
              200.0 / 3, 1e-9);
  // Penalty over 160-280 (sizes 160 and 280): hmr-odta (40 + 70) / 2 = 55, ga-mr (80 + 140) / 2 = 110.
  EXPECT_NEAR(*results.percent_difference("er-ua", "E", comparisons[1], {160, 280}, report::Metric::total_penalty),
              (110.0 - 55) / 82.5 * 100, 1e-9);
  EXPECT_FALSE(results.percent_difference("ur-ua", "E", comparisons[0], {40, 160}, report::Metric::rejected));
  const auto [x, y] = results.paired("er-ua", "E", comparisons[0], {40, 160}, report::Metric::rejected);
  EXPECT_EQ(x, (std::vector<double>{2, 4, 6, 2, 4, 6}));
  EXPECT_EQ(y, (std::vector<double>{1, 2, 3, 1, 2, 3}));
  // Six positive differences 1, 2, 3, 1, 2, 3: ties, so the approximation.
  const auto w = results.wilcoxon("er-ua", "E", comparisons[0], {40, 160}, report::Metric::rejected);
  ASSERT_TRUE(w);
  EXPECT_FALSE(w->exact);
  EXPECT_DOUBLE_EQ(w->v, 21);
}

TEST(Report, RefusesARunGivenTwice) {
  auto rows = three_allocators();
  rows.push_back(rows.front());
  EXPECT_THROW(report::Results{rows}, std::invalid_argument);
}

TEST(Report, KnowsThePapersTables) {
  using report::Metric;
  const report::Comparison eepi{"eepi", "hmr-odta"}, ga{"ga-mr", "hmr-odta"}, eepi_ga{"eepi", "ga-mr"};
  EXPECT_EQ(report::paper_percent_difference(Metric::rejected, "E", eepi, "ur-ua", {40, 160}), 51.81);
  EXPECT_EQ(report::paper_percent_difference(Metric::rejected, "E-10E", ga, "er-ua", {160, 280}), 81.42);
  EXPECT_EQ(report::paper_percent_difference(Metric::total_penalty, "2E", eepi_ga, "er-ua", {40, 160}), 22.30);
  EXPECT_EQ(report::paper_percent_difference(Metric::total_penalty, "5E-10E", ga, "ur-ua", {160, 280}), 51.91);
  EXPECT_FALSE(report::paper_percent_difference(Metric::rejected, "E", {"greedy-nearest", "hmr-odta"}, "ur-ua",
                                                {40, 160}));
  EXPECT_FALSE(report::paper_percent_difference(Metric::rejected, "E", eepi, "ur-ua", {40, 280}));
}

TEST(Report, MarkdownPutsOursBesideThePapers) {
  const std::string md = report::markdown(report::Results(three_allocators()), "r.csv", {});
  EXPECT_NE(md.find("![Average total penalty against |J|](penalty.png)"), std::string::npos);
  EXPECT_NE(md.find("| E | eepi vs hmr-odta | +66.67 (63.32) |"), std::string::npos) << md;
  EXPECT_NE(md.find("### Table 6: total penalty"), std::string::npos);
  EXPECT_NE(md.find("| er-ua | E | 40 | 2.0 ± 2.5 |"), std::string::npos) << md;
}

TEST(Plot, NiceTicksAreRoundAndCoverTheRange) {
  EXPECT_EQ(plot::nice_ticks(0, 10, 5), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  EXPECT_EQ(plot::nice_ticks(0, 2875, 5), (std::vector<double>{0, 1000, 2000, 3000}));  // 575 rounds up to 1000
  EXPECT_EQ(plot::nice_ticks(-3, 7, 5), (std::vector<double>{-4, -2, 0, 2, 4, 6, 8}));
  const std::vector<double> empty_range = plot::nice_ticks(0, 0, 5);  // widened to [0, 1]
  ASSERT_EQ(empty_range.size(), 6u);
  EXPECT_EQ(empty_range.front(), 0);
  EXPECT_EQ(empty_range.back(), 1);
}

}  // namespace
}  // namespace hmr
