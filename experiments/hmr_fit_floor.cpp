// hmr_fit_floor: fits the floor model the in-process simulator drives its robots through
// (hmr/eval/floor_model.hpp) from live runs: every leg the agents logged (length, driven time,
// energy drawn and eq. 3's) and every award the request server recorded.
#include <sqlite3.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>

#include "hmr/eval/floor_model.hpp"
#include "hmr/map.hpp"
#include "hmr/process/command_line.hpp"

namespace fs = std::filesystem;

namespace {

struct Options {
  std::string fleet = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
  std::string map = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  std::string out;
  std::uint64_t quantiles = 40;
  std::string runs;
};

const std::regex& agent_log() {
  static const std::regex file(R"(R(\d+)_\d+\.log)");
  return file;
}

bool is_run_folder(const fs::path& dir) {
  for (const auto& entry : fs::directory_iterator(dir))
    if (std::regex_match(entry.path().filename().string(), agent_log())) return true;
  return false;
}

// A run folder (it holds agents' logs, R<class>_<n>.log), or a folder of them
// (hmr_promise_benchmark --out).
std::vector<fs::path> run_folders(const fs::path& root) {
  if (!fs::is_directory(root)) throw std::runtime_error("no folder " + root.string());
  if (is_run_folder(root)) return {root};
  std::vector<fs::path> runs;
  for (const auto& entry : fs::directory_iterator(root))
    if (entry.is_directory() && is_run_folder(entry.path())) runs.push_back(entry.path());
  std::sort(runs.begin(), runs.end());
  if (runs.empty()) throw std::runtime_error(root.string() + " holds no run folder (none with agents' logs R<class>_<n>.log)");
  return runs;
}

// The agents' leg lines (robot_agent's AgentCore::record_leg), in R<class>_<n>.log.
std::vector<hmr::FloorLeg> legs_of(const fs::path& run_dir, const hmr::Fleet& fleet, const hmr::DistanceTable& map) {
  static const std::regex line(
      R"(leg (\S+) -> (\S+) ([0-9.]+) m: planned [0-9.]+ s, drove (-?[0-9.]+) s \(d/v [0-9.]+ s\); (-?[0-9.]+) J \(eq\. 3: ([0-9.]+) J\))");
  std::vector<hmr::FloorLeg> legs;
  for (const auto& entry : fs::directory_iterator(run_dir)) {
    std::smatch m;
    const std::string name = entry.path().filename().string();
    if (!std::regex_match(name, m, agent_log())) continue;
    const int cls = std::stoi(m[1]);
    if (cls < 0 || cls >= static_cast<int>(fleet.classes.size())) continue;
    std::ifstream in(entry.path());
    for (std::string text; std::getline(in, text);) {
      if (!std::regex_search(text, m, line)) continue;
      const hmr::LocationId from = map.find(m[1].str()), to = map.find(m[2].str());
      const auto is_dock = [&](hmr::LocationId at) { return at != hmr::kNoLocation && map.is_dock(at); };
      legs.push_back({cls, is_dock(from), is_dock(to), std::stod(m[3]), std::stod(m[4]), std::stod(m[5]), std::stod(m[6])});
    }
  }
  return legs;
}

// Seconds from each request's arrival on the fleet's clock to its award (requests.db).
std::vector<double> award_delays_of(const fs::path& run_dir) {
  std::vector<double> delays;
  const fs::path db = run_dir / "requests.db";
  if (!fs::exists(db)) return delays;
  sqlite3* handle = nullptr;
  if (sqlite3_open_v2(db.c_str(), &handle, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(handle);
    throw std::runtime_error("cannot open " + db.string());
  }
  sqlite3_stmt* query = nullptr;
  const char* sql = "SELECT awarded_ms - arrival_ms FROM requests WHERE awarded_ms IS NOT NULL AND auction_round = 0";
  if (sqlite3_prepare_v2(handle, sql, -1, &query, nullptr) == SQLITE_OK)
    while (sqlite3_step(query) == SQLITE_ROW) delays.push_back(static_cast<double>(sqlite3_column_int64(query, 0)) / 1000.0);
  sqlite3_finalize(query);
  sqlite3_close(handle);
  return delays;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  hmr::CommandLine cli("hmr_fit_floor",
                       "Fits the floor model hmr_sim --floor drives its robots through from live runs' folders\n"
                       "(hmr_fleet --run-dir): each class's leg times, by kind of leg, against the fleet file's\n"
                       "expected ones (its travel cold start), energy against eq. 3's, and the delay from a\n"
                       "request's arrival to its award.");
  cli.option("fleet", "FILE", "Fleet file the runs used", o.fleet);
  cli.option("map", "FILE", "Map file the runs used", o.map);
  cli.option("out", "FILE", "Floor model to write (JSON)", o.out);
  cli.option("quantiles", "N", "Quantiles kept per distribution", o.quantiles);
  cli.positional("RUNS", "A live run folder (hmr_fleet --run-dir), or a folder of them", o.runs, true);
  cli.parse_or_exit(argc, argv);
  if (o.out.empty()) cli.usage_error("--out is required");
  if (o.quantiles < 2) cli.usage_error("--quantiles must be at least 2");
  try {
    const hmr::Map map = hmr::Map::load(o.map);
    const hmr::Fleet fleet = hmr::Fleet::load(o.fleet);
    std::vector<hmr::FloorLeg> legs;
    std::vector<double> delays;
    const std::vector<fs::path> runs = run_folders(o.runs);
    for (const fs::path& dir : runs) {
      const auto run_legs = legs_of(dir, fleet, map.distances());
      const auto run_delays = award_delays_of(dir);
      std::printf("  %s: %zu legs, %zu awards\n", dir.string().c_str(), run_legs.size(), run_delays.size());
      legs.insert(legs.end(), run_legs.begin(), run_legs.end());
      delays.insert(delays.end(), run_delays.begin(), run_delays.end());
    }
    if (legs.empty()) throw std::runtime_error("no legs in the agents' logs of these folders");
    const hmr::FloorModel model = hmr::fit_floor(fleet, legs, delays, runs.size(), o.quantiles);
    model.save(o.out);
    // Medians and 90th percentiles, a kind of leg to a column.
    const auto at = [](const std::vector<double>& q, double p) {
      return q[std::min(q.size() - 1, static_cast<std::size_t>(p * static_cast<double>(q.size())))];
    };
    std::printf("\n  %-6s %27s %27s %27s\n", "class", "between places: legs t E", "from a dock: legs t E",
                "to a dock: legs +s E");
    for (const hmr::FloorClass& c : model.classes) {
      std::printf("  %-6s", c.name.c_str());
      for (const hmr::FloorDraws* d : {&c.between_places, &c.from_dock, &c.to_dock})
        std::printf(" %5zu %5.2f/%-6.2f %4.2f/%-4.2f", d->legs, at(d->time, 0.5), at(d->time, 0.9),
                    at(d->energy_ratio, 0.5), at(d->energy_ratio, 0.9));
      std::printf("\n");
    }
    std::printf("  (t: time over the expected, p50/p90; +s: seconds past it; E: energy over eq. 3)\n");
    std::printf("  award %.2f s after arrival (median of %zu)\n  written to %s\n", hmr::millis_to_seconds(model.award_delay),
                delays.size(), o.out.c_str());
  } catch (const std::exception& e) {
    std::cerr << "hmr_fit_floor: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
