// The experiment runner (issue 4, docs/results.md): plays the paper's grid of fleets, deadline
// configurations, request counts and seeded runs under every allocator on worker threads, and
// appends one CSV row per run as it finishes, so an interrupted grid resumes where it stopped.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "hmr/map.hpp"
#include "hmr/process/command_line.hpp"
#include "study/experiment_grid.hpp"

namespace {

using Clock = std::chrono::steady_clock;

std::string format_duration(double seconds) {
  char text[32];
  const long s = static_cast<long>(seconds + 0.5);
  if (s >= 3600) std::snprintf(text, sizeof text, "%ldh%02ldm", s / 3600, s / 60 % 60);
  else if (s >= 60) std::snprintf(text, sizeof text, "%ldm%02lds", s / 60, s % 60);
  else std::snprintf(text, sizeof text, "%.1fs", seconds);
  return text;
}

// Done/total, rate and ETA on stderr: redrawn in place on a terminal, else (a log file) one
// line per 5 % so the log stays short.
class Progress {
 public:
  explicit Progress(std::size_t total) : total_(total), started_(Clock::now()), terminal_(isatty(STDERR_FILENO)) {}
  void advance() {  // callers hold the runner's lock
    ++done_;
    const std::size_t step = std::max<std::size_t>(1, total_ / 20);
    if (!terminal_ && done_ % step != 0 && done_ != total_) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - started_).count();
    const double rate = elapsed > 0 ? static_cast<double>(done_) / elapsed : 0;
    const double eta = rate > 0 ? static_cast<double>(total_ - done_) / rate : 0;
    constexpr int width = 30;
    const int filled = static_cast<int>(width * done_ / total_);
    std::fprintf(stderr, "%s[%s%s] %zu/%zu %5.1f%%  %.1f runs/s  ETA %s%s", terminal_ ? "\r" : "",
                 std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(width - filled), '.').c_str(), done_, total_,
                 100.0 * static_cast<double>(done_) / static_cast<double>(total_), rate, format_duration(eta).c_str(),
                 terminal_ ? (done_ == total_ ? "\n" : "  ") : "\n");
    std::fflush(stderr);
  }

 private:
  std::size_t total_, done_ = 0;
  Clock::time_point started_;
  bool terminal_;
};

struct Options {
  std::string fleets = "er-ua,ur-ua", deadlines = "E,2E,5E-10E,E-10E", sizes = "40,80,120,160,200,240,280";
  std::string allocators = "all";
  std::uint64_t runs = 50;
  std::uint64_t jobs = std::max(1u, std::thread::hardware_concurrency());
  std::string out, execution = "ideal";  // out: results.csv, or results-floor.csv on the floor
  std::string config_dir = std::string(HMR_DATA_DIR) + "/config";
  std::string map = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  bool fresh = false;
};

hmr::ExperimentGrid parse_grid(const Options& o) {
  hmr::ExperimentGrid grid;
  grid.fleets = hmr::parse_fleet_names(o.fleets);
  grid.deadlines = hmr::parse_deadline_list(o.deadlines);
  grid.sizes = hmr::parse_size_list(o.sizes);
  grid.allocators = hmr::parse_allocator_list(o.allocators);
  if (o.runs < 1 || o.runs > hmr::max_runs)
    throw std::invalid_argument("--runs: must be between 1 and " + std::to_string(hmr::max_runs));
  grid.runs = o.runs;
  if (o.jobs < 1) throw std::invalid_argument("--jobs: must be at least 1");
  return grid;
}

// The options, or exit 0 on --help and 2 on misuse.
Options parse_options(int argc, char** argv) {
  Options o;
  hmr::CommandLine cli("hmr_experiment",
                       "Runs the paper's experiment grid (section 6) in process: every allocator on the same seeded\n"
                       "request streams, one CSV row per run. Rows already in --out are kept and not run again.");
  cli.option("fleets", "LIST", "Fleets, comma-separated: CONFIG_DIR/fleet-<name>.json", o.fleets);
  cli.option("deadlines", "LIST", "Deadline configurations of section 5.2, from E, 2E, 5E-10E, E-10E", o.deadlines);
  cli.option("sizes", "LIST", "Numbers of requests |J|", o.sizes);
  cli.option("runs", "N", "Seeded runs per fleet, deadline configuration and size (1-999)", o.runs);
  cli.option("allocators", "LIST", "Allocators, comma-separated, or all", o.allocators);
  cli.option("jobs", "N", "Worker threads", o.jobs);
  cli.option("out", "FILE", "Results CSV (docs/results.md); appended to and resumed. Unless given:\n"
             "      results.csv, or results-floor.csv with --execution floor (keep the two executions' rows apart)", o.out);
  cli.choice("execution", {"ideal", "floor"},
             "The paper's ideal execution, or each fleet's floor model fitted from live runs\n"
             "      (CONFIG_DIR/floor-<name>.json, hmr_fit_floor), planned as the agents plan", o.execution);
  cli.flag("fresh", "Start over: replace --out instead of resuming it", o.fresh);
  cli.option("config-dir", "DIR", "Folder of the fleet files", o.config_dir);
  cli.option("map", "FILE", "Map: our .map text format or a ROS map_server .yaml", o.map);
  cli.parse_or_exit(argc, argv);
  if (o.out.empty()) o.out = o.execution == "floor" ? "results-floor.csv" : "results.csv";
  return o;
}

// How each fleet's runs execute: ideally, or on its floor model planned as the agents plan.
std::map<std::string, hmr::SimulationOptions> execution_of(const Options& o, const std::map<std::string, hmr::Fleet>& fleets,
                                                          const hmr::Map& map) {
  std::map<std::string, hmr::SimulationOptions> options;
  for (const auto& [name, fleet] : fleets) {
    hmr::SimulationOptions& run = options[name];
    if (o.execution == "floor")
      run = hmr::as_the_agents_on(
          hmr::FloorModel::load((std::filesystem::path(o.config_dir) / ("floor-" + name + ".json")).string(), fleet),
          fleet, map);
  }
  return options;
}

// The grid's fleets by name, each checked against the map.
std::map<std::string, hmr::Fleet> load_fleets(const hmr::ExperimentGrid& grid, const std::string& config_dir,
                                              const hmr::DistanceTable& distances) {
  std::map<std::string, hmr::Fleet> fleets;
  for (const auto& name : grid.fleets) {
    const std::filesystem::path file = std::filesystem::path(config_dir) / ("fleet-" + name + ".json");
    hmr::Fleet fleet = hmr::Fleet::load(file);
    fleet.check_against(distances, file.string());
    fleets.emplace(name, std::move(fleet));
  }
  return fleets;
}

// The rows already in --out, unless --fresh: those runs are not run again.
std::vector<hmr::RunRecord> kept_runs(const Options& o) {
  if (o.fresh || !std::filesystem::exists(o.out) || std::filesystem::file_size(o.out) == 0) return {};
  return hmr::read_results_csv(std::filesystem::path(o.out));
}

std::vector<hmr::RunKey> runs_to_do(const hmr::ExperimentGrid& grid, const std::vector<hmr::RunRecord>& kept) {
  std::set<hmr::RunKey> done;
  for (const auto& r : kept) done.insert(r.key);
  std::vector<hmr::RunKey> todo;
  for (auto& key : hmr::grid_runs(grid))
    if (!done.contains(key)) todo.push_back(std::move(key));
  return todo;
}

// Runs `todo` on `jobs` threads, appending and flushing each row to `out` as its run finishes
// (an interrupted grid loses only the runs under way); the records in `todo`'s order. The first
// failure stops the workers and is rethrown.
std::vector<hmr::RunRecord> run_all(const std::vector<hmr::RunKey>& todo, const std::map<std::string, hmr::Fleet>& fleets,
                                    const std::map<std::string, hmr::SimulationOptions>& execution,
                                    const hmr::DistanceTable& distances, std::uint64_t jobs, std::ofstream& out) {
  std::vector<std::optional<hmr::RunRecord>> results(todo.size());
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex lock;  // guards out, progress and first_error
  std::exception_ptr first_error;
  Progress progress(todo.size());
  auto worker = [&] {
    for (std::size_t i; !failed && (i = next++) < todo.size();) {
      try {
        hmr::RunRecord record =
            hmr::run_experiment(todo[i], fleets.at(todo[i].fleet), distances, execution.at(todo[i].fleet));
        const std::lock_guard guard(lock);
        out << hmr::to_csv_row(record) << '\n' << std::flush;
        results[i] = std::move(record);
        progress.advance();
      } catch (...) {
        const std::lock_guard guard(lock);
        if (!first_error) first_error = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::jthread> workers;
  const std::size_t threads = std::min<std::size_t>(jobs, std::max<std::size_t>(1, todo.size()));
  for (std::size_t t = 0; t < threads; ++t) workers.emplace_back(worker);
  workers.clear();  // joins
  if (first_error) std::rethrow_exception(first_error);
  std::vector<hmr::RunRecord> records;
  for (auto& r : results) records.push_back(std::move(*r));
  return records;
}

// Threads finish out of order; rewrite the file in grid order (rows of other grids first, as
// they were) so that the same grid always gives the same file, up to wall times.
void write_in_grid_order(const hmr::ExperimentGrid& grid, std::vector<hmr::RunRecord> records, const std::string& file) {
  std::map<hmr::RunKey, std::size_t> grid_position;
  for (const auto& key : hmr::grid_runs(grid)) grid_position.emplace(key, grid_position.size() + 1);
  auto position = [&](const hmr::RunRecord& r) {
    const auto it = grid_position.find(r.key);
    return it == grid_position.end() ? 0 : it->second;
  };
  std::stable_sort(records.begin(), records.end(),
                   [&](const auto& a, const auto& b) { return position(a) < position(b); });
  const std::string temporary = file + ".tmp";
  {
    std::ofstream sorted(temporary, std::ios::trunc);
    hmr::write_results_csv(sorted, records);
    if (!sorted.flush()) throw std::runtime_error("cannot write " + temporary);
  }
  std::filesystem::rename(temporary, file);
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_options(argc, argv);
  hmr::ExperimentGrid grid;
  try {
    grid = parse_grid(o);
  } catch (const std::exception& e) {
    std::cerr << "hmr_experiment: " << e.what() << "\n";
    return 2;
  }

  const auto started = Clock::now();
  try {
    const hmr::Map map = hmr::Map::load(o.map);
    const hmr::DistanceTable& distances = map.distances();
    const std::map<std::string, hmr::Fleet> fleets = load_fleets(grid, o.config_dir, distances);
    const std::map<std::string, hmr::SimulationOptions> execution = execution_of(o, fleets, map);

    std::vector<hmr::RunRecord> kept = kept_runs(o);
    const std::vector<hmr::RunKey> todo = runs_to_do(grid, kept);
    std::printf("%zu runs to do, %zu already in %s; %llu threads; %s execution\n", todo.size(), kept.size(), o.out.c_str(),
                static_cast<unsigned long long>(o.jobs), o.execution.c_str());
    std::fflush(stdout);

    std::ofstream out;
    if (kept.empty()) {
      out.open(o.out, std::ios::trunc);
      out << hmr::results_csv_header() << '\n';
    } else {
      out.open(o.out, std::ios::app);
    }
    if (!out) throw std::runtime_error("cannot write " + o.out);
    out.flush();
    std::vector<hmr::RunRecord> done = run_all(todo, fleets, execution, distances, o.jobs, out);
    out.close();

    kept.insert(kept.end(), std::make_move_iterator(done.begin()), std::make_move_iterator(done.end()));
    write_in_grid_order(grid, std::move(kept), o.out);

    const double wall_s = std::chrono::duration<double>(Clock::now() - started).count();
    std::printf("%zu runs written to %s; total wall time %.1f s (%s)\n", todo.size(), o.out.c_str(), wall_s,
                format_duration(wall_s).c_str());
  } catch (const std::exception& e) {
    std::cerr << "hmr_experiment: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
