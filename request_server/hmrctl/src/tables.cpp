#include "hmr/ctl/tables.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>
#include <sstream>

#include "hmr/fleet.hpp"

namespace hmr::ctl {

using nlohmann::json;

namespace {

// The server's statuses in lifecycle order (docs/http_api.md, "Lifecycle").
const std::vector<std::string> kStatusOrder = {"pending", "in_progress", "completed", "rejected", "cancelled"};

std::string fixed(double value, int decimals) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

std::string number(const json& value, int decimals) { return value.is_number() ? fixed(value.get<double>(), decimals) : "-"; }

std::string text(const json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) return "-";
  if (it->is_string()) return it->get<std::string>().empty() ? "-" : it->get<std::string>();
  return it->dump();
}

const json& field(const json& object, const char* key) {
  static const json null;
  const auto it = object.find(key);
  return it == object.end() ? null : *it;
}

// What happened to a request last, in a few words.
std::string latest(const json& r) {
  const std::string status = r.value("status", "");
  if (status == "completed")
    return "delivered " + seconds(field(r, "delivered_time")) + ", penalty " + seconds(field(r, "penalty_s"));
  if (status == "rejected") return text(r, "reason");
  if (status == "cancelled") return "cancelled " + seconds(field(r, "cancelled_time"));
  if (status == "in_progress")
    return field(r, "picked_up_time").is_number() ? "picked up " + seconds(field(r, "picked_up_time"))
                                                  : "awarded " + seconds(field(r, "awarded_time"));
  return "-";
}

// The robots of GET /api/v1/robots in class then index order; ids that do not parse last, by name.
std::vector<std::pair<std::optional<RobotId>, const json*>> robots_in_order(const json& robots) {
  std::vector<std::pair<std::optional<RobotId>, const json*>> order;
  for (auto it = robots.begin(); it != robots.end(); ++it) order.emplace_back(RobotId::parse(it.key()), &*it);
  std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) {
    if (a.first && b.first) return *a.first < *b.first;
    return a.first.has_value() && !b.first.has_value();
  });
  return order;
}

std::string robot_class(const std::optional<RobotId>& id) { return id ? "CL" + std::to_string(id->cls) : "-"; }

}  // namespace

std::string seconds(const json& value, int decimals) {
  return value.is_number() ? fixed(value.get<double>(), decimals) + " s" : "-";
}

void Table::add(std::vector<std::string> cells) {
  cells.resize(columns_.size());
  rows_.push_back(std::move(cells));
}

std::string Table::str() const {
  std::vector<std::size_t> width(columns_.size());
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    width[c] = columns_[c].header.size();
    for (const auto& row : rows_) width[c] = std::max(width[c], row[c].size());
  }
  std::ostringstream out;
  const auto line = [&](const auto& cell_of) {
    std::string text;
    for (std::size_t c = 0; c < columns_.size(); ++c) {
      const std::string& cell = cell_of(c);
      const std::string pad(width[c] - cell.size(), ' ');
      text += (c ? "  " : "") + (columns_[c].right_aligned ? pad + cell : cell + pad);
    }
    text.erase(text.find_last_not_of(' ') + 1);
    out << text << '\n';
  };
  line([&](std::size_t c) -> const std::string& { return columns_[c].header; });
  for (const auto& row : rows_) line([&](std::size_t c) -> const std::string& { return row[c]; });
  return out.str();
}

bool resolved(const json& request) {
  const std::string status = request.value("status", "");
  return status == "completed" || status == "rejected" || status == "cancelled";
}

std::string requests_table(const std::vector<json>& requests) {
  Table table({{"id", true},
               {"status"},
               {"type"},
               {"pickup"},
               {"dropoff"},
               {"kg", true},
               {"arrival", true},
               {"deadline", true},
               {"robot"},
               {"latest"}});
  for (const json& r : requests)
    table.add({text(r, "id"), text(r, "status"), text(r, "type"), text(r, "pickup"), text(r, "dropoff"),
               number(field(r, "demand_kg"), 1), seconds(field(r, "arrival_time")), seconds(field(r, "deadline")) + " " + text(r, "constraint"),
               text(r, "robot"), latest(r)});
  return table.str();
}

std::string request_details(const json& r) {
  struct Line {
    const char* label;
    std::string value;
  };
  const std::vector<Line> lines = {
      {"request", text(r, "id")},
      {"status", text(r, "status")},
      {"pickup", text(r, "pickup")},
      {"dropoff", text(r, "dropoff")},
      {"type", text(r, "type")},
      {"demand", number(field(r, "demand_kg"), 1) + " kg"},
      {"constraint", text(r, "constraint")},
      {"arrival", seconds(field(r, "arrival_time"), 3)},
      {"earliest", seconds(field(r, "earliest_time"), 3)},
      {"deadline", seconds(field(r, "deadline"), 3)},
      {"robot", text(r, "robot")},
      {"awarded", seconds(field(r, "awarded_time"), 3)},
      {"picked up", seconds(field(r, "picked_up_time"), 3)},
      {"delivered", seconds(field(r, "delivered_time"), 3)},
      {"cancelled", seconds(field(r, "cancelled_time"), 3)},
      {"penalty", seconds(field(r, "penalty_s"), 3)},
      {"reason", text(r, "reason")},
      {"submitted by", text(r, "submitted_by")},
  };
  std::string out;
  for (const Line& line : lines) out += std::string(line.label) + std::string(14 - std::string(line.label).size(), ' ') + line.value + "\n";
  return out;
}

std::string robots_table(const json& robots) {
  if (robots.empty()) return "no robot has reported (a --standalone server has none)\n";
  Table table({{"robot"},
               {"class"},
               {"status"},
               {"x", true},
               {"y", true},
               {"battery J", true},
               {"load kg", true},
               {"location"},
               {"alive"}});
  for (const auto& [id, state] : robots_in_order(robots)) {
    const json& s = *state;
    table.add({text(s, "robot"), robot_class(id), text(s, "status"), number(field(s, "x"), 1), number(field(s, "y"), 1),
               number(field(s, "energy_j"), 0), number(field(s, "load_kg"), 1), text(s, "location"),
               s.value("alive", false) ? "yes" : "no"});
  }
  return table.str();
}

std::string status_counts(const json& counts) {
  std::string out;
  for (const std::string& status : kStatusOrder)
    out += (out.empty() ? "" : "  ") + status + " " + std::to_string(counts.value(status, 0));
  return out;
}

std::string health_summary(const json& h, const std::string& server_url) {
  const json& requests = field(h, "requests");
  std::string out;
  out += "server       " + server_url + ": " + text(h, "status") + "\n";
  out += "fleet clock  " + seconds(field(h, "time_s"), 3) + " (x" + number(field(h, "real_time_factor"), 1) + ")\n";
  out += "requests     " + std::to_string(requests.value("total", 0)) + ": " + status_counts(requests) + "\n";
  out += "robots       " + text(h, "robots_reporting") + " reporting, " + text(h, "robots_alive") + " alive, " +
         text(h, "robots_seeing_all") + " seeing all\n";
  out += "trace        " + text(h, "trace_records") + " records\n";
  return out;
}

namespace {

// Robots by class: how many, alive, in each status, mean battery and load on board.
std::string robots_by_class(const json& robots) {
  if (robots.empty()) return "no robot has reported (a --standalone server has none)\n";
  struct ClassSummary {
    int robots = 0, alive = 0;
    std::map<std::string, int> by_status;
    double energy_j = 0, load_kg = 0;
    int with_energy = 0;
  };
  std::map<std::string, ClassSummary> classes;  // "CL0" .. in order (up to 10 classes)
  std::vector<std::string> statuses = {"free", "busy", "charging", "failed"};
  for (const auto& [id, state] : robots_in_order(robots)) {
    ClassSummary& c = classes[robot_class(id)];
    const json& s = *state;
    ++c.robots;
    c.alive += s.value("alive", false);
    const std::string status = text(s, "status");
    if (std::find(statuses.begin(), statuses.end(), status) == statuses.end()) statuses.push_back(status);
    ++c.by_status[status];
    if (field(s, "energy_j").is_number()) {
      c.energy_j += s["energy_j"].get<double>();
      ++c.with_energy;
    }
    if (field(s, "load_kg").is_number()) c.load_kg += s["load_kg"].get<double>();
  }
  std::vector<Table::Column> columns = {{"class"}, {"robots", true}, {"alive", true}};
  for (const std::string& status : statuses) columns.push_back({status, true});
  columns.push_back({"mean battery J", true});
  columns.push_back({"load kg", true});
  Table table(columns);
  for (const auto& [name, c] : classes) {
    std::vector<std::string> row = {name, std::to_string(c.robots), std::to_string(c.alive)};
    for (const std::string& status : statuses) row.push_back(std::to_string(c.by_status.count(status) ? c.by_status.at(status) : 0));
    row.push_back(c.with_energy ? fixed(c.energy_j / c.with_energy, 0) : "-");
    row.push_back(fixed(c.load_kg, 1));
    table.add(row);
  }
  return table.str();
}

}  // namespace

std::string watch_screen(const WatchView& view, const std::string& server_url, double interval_s) {
  const json& counts = field(view.health, "requests");
  std::string out = server_url + "  fleet clock " + seconds(field(view.health, "time_s")) + "  (every " +
                    fixed(interval_s, interval_s < 1 ? 1 : 0) + " s; Ctrl-C stops)\n\n";
  out += "requests " + std::to_string(counts.value("total", 0)) + ": " + status_counts(counts) + "\n";
  if (view.unresolved_total > view.unresolved_shown)
    out += "(" + std::to_string(view.unresolved_total - view.unresolved_shown) + " more unresolved not shown)\n";
  out += view.requests.empty() ? "no requests\n" : requests_table(view.requests);
  out += "\nrobots " + text(view.health, "robots_alive") + " alive of " + text(view.health, "robots_reporting") +
         " reporting\n";
  out += robots_by_class(view.robots);
  return out;
}

std::string watch_line(const WatchView& view) {
  const json& counts = field(view.health, "requests");
  std::string out = "t " + seconds(field(view.health, "time_s")) + "  requests " + std::to_string(counts.value("total", 0)) +
                    ": " + status_counts(counts) + "  robots alive " + text(view.health, "robots_alive");
  if (!view.watched.empty()) {
    out += "  watched:";
    for (std::size_t i = 0; i < view.watched.size(); ++i)
      out += std::string(i ? ", " : " ") + text(view.watched[i], "id") + " " + text(view.watched[i], "status");
  }
  return out;
}

}  // namespace hmr::ctl
