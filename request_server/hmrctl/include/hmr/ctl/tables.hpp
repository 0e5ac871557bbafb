// What hmrctl prints from the server's JSON: aligned tables, times in simulation seconds. Pure
// functions of the answers (docs/http_api.md), so each is tested without a server.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace hmr::ctl {

// Simulation seconds as "412.3 s" (`decimals` after the point); "-" for null or no number.
std::string seconds(const nlohmann::json& value, int decimals = 1);

// Columns aligned by padding, two spaces apart; right-aligned columns for numbers.
class Table {
 public:
  struct Column {
    std::string header;
    bool right_aligned = false;
  };
  explicit Table(std::vector<Column> columns) : columns_(std::move(columns)) {}
  void add(std::vector<std::string> cells);  // one per column
  std::size_t rows() const { return rows_.size(); }
  std::string str() const;  // the header line, then a line per row, each ending in '\n'

 private:
  std::vector<Column> columns_;
  std::vector<std::vector<std::string>> rows_;
};

// Resolved: completed, rejected or cancelled; the fleet is done with it.
bool resolved(const nlohmann::json& request);

// One request a line: id, status, type, route, demand, arrival, deadline and constraint,
// robot, and what happened to it last.
std::string requests_table(const std::vector<nlohmann::json>& requests);
// Every field of one request (GET /api/v1/requests/{id}), a line each.
std::string request_details(const nlohmann::json& request);
// GET /api/v1/robots: a robot a line, in class then index order (R0_2 before R0_10).
std::string robots_table(const nlohmann::json& robots);
// GET /healthz.
std::string health_summary(const nlohmann::json& health, const std::string& server_url);
// `{"pending": 1, ...}` of /healthz as "pending 1  in_progress 0  ..." in lifecycle order.
std::string status_counts(const nlohmann::json& counts);

// One refresh of `hmrctl watch`.
struct WatchView {
  nlohmann::json health;                // GET /healthz
  std::vector<nlohmann::json> requests;  // the unresolved ones shown and the latest, by id
  std::size_t unresolved_total = 0, unresolved_shown = 0;
  nlohmann::json robots;                // GET /api/v1/robots
  std::vector<nlohmann::json> watched;  // --until-resolved's requests
};
// The screen a terminal shows: counts, the requests table, the robots by class.
std::string watch_screen(const WatchView& view, const std::string& server_url, double interval_s);
// The same as one line, for a log or a pipe.
std::string watch_line(const WatchView& view);

}  // namespace hmr::ctl
