// hmr_experiment and hmr_report started as a user starts them: a tiny grid is deterministic,
// writes the expected rows and resumes; bad input fails clearly; the report writes its files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "hmr/eval/allocators.hpp"
#include "process_harness.hpp"
#include "study/results_csv.hpp"

namespace hmr {
namespace {

using namespace std::chrono_literals;

struct Outcome {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

Outcome run(const std::string& tool, std::vector<std::string> args, const std::filesystem::path& log) {
  args.insert(args.begin(), (test::bin_dir() / tool).string());
  test::ChildProcess child(args, log);
  const auto code = child.wait(120s);
  EXPECT_TRUE(code) << tool << " did not finish";
  return {code.value_or(-1), child.log()};
}

std::vector<RunRecord> without_wall_times(std::vector<RunRecord> records) {
  for (auto& r : records) r.wall_ms = 0;
  return records;
}

class ExperimentTool : public ::testing::Test {
 protected:
  std::filesystem::path dir = test::test_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
  std::vector<std::string> tiny_grid(const std::filesystem::path& out, std::string runs = "2") const {
    return {"--fleets", "er-ua", "--deadlines", "E", "--sizes", "40", "--runs", runs,
            "--jobs", "2", "--out", out.string()};
  }
};

TEST_F(ExperimentTool, TinyGridWritesOneRowPerRunAndAllocatorDeterministically) {
  const Outcome first = run("hmr_experiment", tiny_grid(dir / "a.csv"), dir / "a.log");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("total wall time"), std::string::npos) << first.output;
  const std::vector<RunRecord> a = read_results_csv(dir / "a.csv");
  ASSERT_EQ(a.size(), 2 * allocator_names().size());
  std::set<RunKey> keys;
  for (const auto& r : a) {
    keys.insert(r.key);
    EXPECT_EQ(r.key.fleet, "er-ua");
    EXPECT_EQ(r.key.deadlines, "E");
    EXPECT_EQ(r.key.requests, 40u);
    EXPECT_EQ(r.seed, 40000 + r.key.run);
    EXPECT_EQ(r.completed + r.rejected, 40u);
    EXPECT_GT(r.wall_ms, 0);
  }
  EXPECT_EQ(keys.size(), a.size());
  EXPECT_EQ(a.front().key, (RunKey{allocator_names().front(), "er-ua", "E", 40, 1}));  // grid order

  const Outcome second = run("hmr_experiment", tiny_grid(dir / "b.csv"), dir / "b.log");
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_EQ(without_wall_times(read_results_csv(dir / "b.csv")), without_wall_times(a));
}

TEST_F(ExperimentTool, OnTheFloorModelTheGridServesNoMoreThanIdeallyAndKeepsItsRowsApart) {
  std::vector<std::string> floor = tiny_grid(dir / "floor.csv");
  floor.insert(floor.end(), {"--allocators", "hmr-odta", "--execution", "floor"});
  const Outcome on_floor = run("hmr_experiment", floor, dir / "floor.log");
  ASSERT_EQ(on_floor.exit_code, 0) << on_floor.output;
  EXPECT_NE(on_floor.output.find("floor execution"), std::string::npos) << on_floor.output;
  std::vector<std::string> ideal = tiny_grid(dir / "ideal.csv");
  ideal.insert(ideal.end(), {"--allocators", "hmr-odta"});
  ASSERT_EQ(run("hmr_experiment", ideal, dir / "ideal.log").exit_code, 0);
  const std::vector<RunRecord> a = read_results_csv(dir / "floor.csv"), b = read_results_csv(dir / "ideal.csv");
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  // Tight deadlines (E), legs slower than their plans: the floor serves no more, later.
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].key, b[i].key);
    EXPECT_LE(a[i].completed, b[i].completed);
    EXPECT_GT(a[i].total_penalty_s + a[i].rejected, b[i].total_penalty_s + b[i].rejected);
  }
  // Without --out, floor rows go to their own file, not the ideal grid's results.csv.
  const Outcome help = run("hmr_experiment", {"--help"}, dir / "help.log");
  EXPECT_NE(help.output.find("results-floor.csv"), std::string::npos) << help.output;
}

TEST_F(ExperimentTool, ResumesKeepingTheRowsItHas) {
  ASSERT_EQ(run("hmr_experiment", tiny_grid(dir / "full.csv"), dir / "full.log").exit_code, 0);
  const std::vector<RunRecord> full = read_results_csv(dir / "full.csv");

  // An interrupted grid: only the first row made it to the file.
  {
    std::ofstream partial(dir / "partial.csv");
    write_results_csv(partial, {full.front()});
  }
  const Outcome resumed = run("hmr_experiment", tiny_grid(dir / "partial.csv"), dir / "resumed.log");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find(std::to_string(full.size() - 1) + " runs to do, 1 already in"), std::string::npos)
      << resumed.output;
  const std::vector<RunRecord> after = read_results_csv(dir / "partial.csv");
  EXPECT_EQ(after.front(), full.front());  // kept as it was, wall time included
  EXPECT_EQ(without_wall_times(after), without_wall_times(full));

  // Nothing left to do; a larger grid adds only its new runs.
  const Outcome again = run("hmr_experiment", tiny_grid(dir / "partial.csv"), dir / "again.log");
  EXPECT_NE(again.output.find("0 runs to do"), std::string::npos) << again.output;
  const Outcome more = run("hmr_experiment", tiny_grid(dir / "partial.csv", "3"), dir / "more.log");
  ASSERT_EQ(more.exit_code, 0) << more.output;
  EXPECT_NE(more.output.find(std::to_string(allocator_names().size()) + " runs to do"), std::string::npos)
      << more.output;
  EXPECT_EQ(read_results_csv(dir / "partial.csv").size(), 3 * allocator_names().size());
}

TEST_F(ExperimentTool, RefusesBadInputClearly) {
  const std::filesystem::path out = dir / "never.csv";
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases{
      {{"--allocators", "magic"}, "unknown allocator 'magic'"},
      {{"--sizes", "40,x"}, "--sizes: 'x' is not a positive number"},
      {{"--sizes", "40,,80"}, "--sizes: empty item"},
      {{"--deadlines", "3E"}, "--deadlines: '3E' is not one of"},
      {{"--fleets", "er-ua,er-ua"}, "'er-ua' given twice"},
      {{"--runs", "0"}, "--runs: must be between 1 and 999"},
      {{"--jobs", "0"}, "--jobs: must be at least 1"},
      {{"--bogus"}, "--bogus"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> args = c.args;
    args.insert(args.end(), {"--out", out.string()});
    const Outcome o = run("hmr_experiment", args, dir / "bad.log");
    EXPECT_EQ(o.exit_code, 2) << c.message;
    EXPECT_NE(o.output.find(c.message), std::string::npos) << o.output;
  }
  EXPECT_FALSE(std::filesystem::exists(out));

  const Outcome missing_fleet = run("hmr_experiment", {"--fleets", "nope", "--out", out.string()}, dir / "fleet.log");
  EXPECT_EQ(missing_fleet.exit_code, 1);
  EXPECT_NE(missing_fleet.output.find("fleet-nope.json"), std::string::npos) << missing_fleet.output;

  std::ofstream(dir / "corrupt.csv") << "not,a,results,file\n";
  const Outcome corrupt = run("hmr_experiment", tiny_grid(dir / "corrupt.csv"), dir / "corrupt.log");
  EXPECT_EQ(corrupt.exit_code, 1);
  EXPECT_NE(corrupt.output.find("the header must be"), std::string::npos) << corrupt.output;
}

bool is_png(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::string signature(8, '\0');
  in.read(signature.data(), 8);
  return in && signature == "\x89PNG\r\n\x1a\n" && std::filesystem::file_size(file) > 10000;
}

TEST_F(ExperimentTool, ReportWritesFiguresTablesAndMarkdown) {
  // Real hmr-odta runs plus a made-up "eepi" that rejects one more request in every run.
  ASSERT_EQ(run("hmr_experiment", {"--fleets", "ur-ua", "--deadlines", "E,2E", "--sizes", "40,160,280", "--runs", "3",
                                   "--allocators", "hmr-odta", "--out", (dir / "r.csv").string()},
                dir / "run.log")
                .exit_code,
            0);
  std::vector<RunRecord> rows = read_results_csv(dir / "r.csv");
  const std::size_t real = rows.size();
  for (std::size_t i = 0; i < real; ++i) {
    RunRecord other = rows[i];
    other.key.allocator = "eepi";
    other.rejected += 1;
    other.completed -= 1;
    rows.push_back(other);
  }
  {
    std::ofstream csv(dir / "r.csv");
    write_results_csv(csv, rows);
  }

  const std::filesystem::path report = dir / "report";
  const Outcome o = run("hmr_report", {(dir / "r.csv").string(), "--out-dir", report.string()}, dir / "report.log");
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_TRUE(is_png(report / "penalty.png"));
  EXPECT_TRUE(is_png(report / "rejected.png"));
  std::ifstream md_file(report / "results.md");
  const std::string md((std::istreambuf_iterator<char>(md_file)), std::istreambuf_iterator<char>());
  EXPECT_NE(md.find("36 runs"), std::string::npos) << md;
  EXPECT_NE(md.find("![Average rejected requests against |J|](rejected.png)"), std::string::npos);
  // Rejected: eepi's run is always one worse, so every one of the 6 pairs per range differs by +1:
  // ties, normal approximation, V = 21, z = 2.333, p = 0.0197 < 0.05.
  EXPECT_NE(md.find("| E | eepi vs hmr-odta | 0.02 **yes** | 0.02 **yes** |"), std::string::npos) << md;
  std::ifstream wilcoxon(report / "wilcoxon.csv");
  std::string header;
  std::getline(wilcoxon, header);
  EXPECT_EQ(header, "metric,fleet,deadlines,other,reference,range,pairs,nonzero,v,z,p_value,exact,significant");

  EXPECT_EQ(run("hmr_report", {(dir / "missing.csv").string()}, dir / "missing.log").exit_code, 1);
  EXPECT_EQ(run("hmr_report", {}, dir / "usage.log").exit_code, 2);
}

}  // namespace
}  // namespace hmr
