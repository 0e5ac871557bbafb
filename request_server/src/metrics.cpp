#include "hmr/server/metrics.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace hmr::server {

void HttpMetrics::count(const std::string& route, const std::string& method, int status) {
  const std::lock_guard lock(mutex_);
  ++counts_[Key{route, method, status}];
}

std::map<HttpMetrics::Key, std::uint64_t> HttpMetrics::snapshot() const {
  const std::lock_guard lock(mutex_);
  return counts_;
}

namespace {

using Labels = std::vector<std::pair<const char*, std::string>>;

// The exposition format's escapes for label values: backslash, double quote, line feed.
std::string escaped(const std::string& value) {
  std::string out;
  out.reserve(value.size());
  for (const char c : value) {
    if (c == '\\') out += "\\\\";
    else if (c == '"') out += "\\\"";
    else if (c == '\n') out += "\\n";
    else out += c;
  }
  return out;
}

std::string number(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  // The shortest form that reads back the same: 0.1, not 0.10000000000000001.
  char text[32];
  std::snprintf(text, sizeof text, "%.15g", v);
  if (std::strtod(text, nullptr) != v) std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

// One family after another: HELP and TYPE once, then its samples.
class Exposition {
 public:
  void family(const char* name, const char* type, const char* help) {
    name_ = name;
    out_ += std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " " + type + "\n";
  }
  void sample(const Labels& labels, double value, const char* suffix = "") {
    out_ += name_ + suffix;
    if (!labels.empty()) {
      out_ += '{';
      for (std::size_t i = 0; i < labels.size(); ++i)
        out_ += (i ? "," : "") + std::string(labels[i].first) + "=\"" + escaped(labels[i].second) + "\"";
      out_ += '}';
    }
    out_ += " " + number(value) + "\n";
  }
  // A histogram from per-bucket counts (the store's Distribution), made cumulative here.
  void histogram(Labels labels, const std::vector<Millis>& bounds, const RequestStore::Distribution& d) {
    std::size_t cumulative = 0;
    labels.emplace_back("le", "");
    for (std::size_t i = 0; i < d.counts.size(); ++i) {
      cumulative += d.counts[i];
      labels.back().second = i < bounds.size() ? number(millis_to_seconds(bounds[i])) : "+Inf";
      sample(labels, static_cast<double>(cumulative), "_bucket");
    }
    labels.pop_back();
    sample(labels, millis_to_seconds(d.sum), "_sum");
    sample(labels, static_cast<double>(cumulative), "_count");
  }
  std::string take() { return std::move(out_); }

 private:
  std::string name_;
  std::string out_;
};

// Simulation seconds from arrival to award: the auction's, from a fraction of a second to a
// re-auction after a drop minutes later.
const std::vector<Millis> kAllocationBounds = {100, 250, 500, 1000, 2000, 5000, 10000, 30000, 60000, 300000};
// Simulation seconds past the deadline; the first bucket (0) counts the deliveries on time.
const std::vector<Millis> kLatenessBounds = {0, 10000, 30000, 60000, 120000, 300000, 600000, 1800000, 3600000};

constexpr std::array<const char*, 4> kRobotStatuses = {"free", "busy", "charging", "failed"};

// The queue, from the store.
void queue_metrics(Exposition& e, const RequestService& service) {
  const auto tallies = service.tally();

  e.family("hmr_requests", "gauge", "Requests in the queue's database by status and type (every request ever accepted).");
  std::map<std::pair<std::string, std::string>, std::size_t> by_status_type;
  for (const RequestType& type : service.fleet().types)
    for (const RequestStatus s : kStatuses) by_status_type[{to_string(s), type.name}] = 0;  // every series, from the start
  for (const auto& t : tallies) by_status_type[{to_string(t.status), t.type}] += t.count;
  for (const auto& [key, count] : by_status_type)
    e.sample({{"status", key.first}, {"type", key.second}}, static_cast<double>(count));

  e.family("hmr_requests_rejected", "gauge", "Rejected requests by the fleet's reason (eq. 7-10 infeasibility, or lost with a robot).");
  for (const auto& t : tallies)
    if (t.status == RequestStatus::rejected)
      e.sample({{"reason", t.reason.value_or("")}, {"type", t.type}}, static_cast<double>(t.count));

  std::size_t pending = 0;
  for (const auto& t : tallies) pending += t.status == RequestStatus::pending ? t.count : 0;
  e.family("hmr_queue_depth", "gauge", "Requests pending: accepted and not yet awarded to a robot.");
  e.sample({}, static_cast<double>(pending));

  e.family("hmr_allocation_latency_seconds", "histogram",
           "Fleet-clock seconds from a request's arrival to its award, of every request awarded.");
  e.histogram({}, kAllocationBounds,
              service.distribution(RequestStore::Measure::allocation_latency, kAllocationBounds));
  e.family("hmr_delivery_lateness_seconds", "histogram",
           "Fleet-clock seconds a completed request was delivered past its deadline (0: on time), by constraint.");
  e.histogram({{"constraint", "hard"}}, kLatenessBounds,
              service.distribution(RequestStore::Measure::lateness_hard, kLatenessBounds));
  e.histogram({{"constraint", "soft"}}, kLatenessBounds,
              service.distribution(RequestStore::Measure::lateness_soft, kLatenessBounds));

}

// The robots, as last heard.
void robot_metrics(Exposition& e, const RequestService& service) {
  // Each robot's labels and class, worked out once for all its samples.
  struct Robot {
    Labels labels;
    const nlohmann::json* state;
    const RobotClass* cls;
  };
  const nlohmann::json states = service.robots();
  std::vector<Robot> robots;
  for (const auto& [id, state] : states.items()) {
    const auto robot = RobotId::parse(id);
    const RobotClass* cls = robot && service.fleet().contains(*robot) ? &service.fleet().robot_class(robot->cls) : nullptr;
    robots.push_back({{{"robot", id}, {"class", cls ? cls->name : ""}}, &state, cls});
  }
  std::size_t alive = 0;
  std::map<std::string, std::size_t> by_status;
  for (const char* s : kRobotStatuses) by_status[s] = 0;
  for (const Robot& r : robots) {
    if (!r.state->value("alive", false)) continue;
    ++alive;
    ++by_status[r.state->value("status", std::string("free"))];
  }
  e.family("hmr_robots_alive", "gauge", "Robots whose agent is alive on DDS (liveliness).");
  e.sample({}, static_cast<double>(alive));
  e.family("hmr_robots", "gauge", "Alive robots by reported status.");
  for (const auto& [status, count] : by_status) e.sample({{"status", status}}, static_cast<double>(count));

  e.family("hmr_robot_up", "gauge", "1 while the robot's agent is alive, 0 once it is gone.");
  for (const Robot& r : robots) e.sample(r.labels, r.state->value("alive", false) ? 1 : 0);
  e.family("hmr_robot_battery_ratio", "gauge", "Battery energy as a share of the class's full battery (E_RC).");
  for (const Robot& r : robots)
    if (r.cls && r.cls->initial_energy_j > 0 && r.state->contains("energy_j"))
      e.sample(r.labels, r.state->value("energy_j", 0.0) / r.cls->initial_energy_j);
  e.family("hmr_robot_energy_joules", "gauge", "Battery energy the robot last reported.");
  for (const Robot& r : robots)
    if (r.state->contains("energy_j")) e.sample(r.labels, r.state->value("energy_j", 0.0));
  e.family("hmr_robot_load_kg", "gauge", "Load on board the robot last reported.");
  for (const Robot& r : robots)
    if (r.state->contains("load_kg")) e.sample(r.labels, r.state->value("load_kg", 0.0));
  e.family("hmr_robot_status", "gauge", "1 for the status the robot last reported, 0 for the others.");
  for (const Robot& r : robots) {
    if (!r.state->contains("status")) continue;
    const std::string status = r.state->value("status", std::string());
    Labels labels = r.labels;
    labels.emplace_back("status", "");
    for (const char* s : kRobotStatuses) {
      labels.back().second = s;
      e.sample(labels, status == s ? 1 : 0);
    }
  }

}

}  // namespace

std::string render_metrics(const RequestService& service, const HttpMetrics& http, const ServerGauges& gauges) {
  Exposition e;
  queue_metrics(e, service);
  robot_metrics(e, service);
  e.family("hmr_trace_records_total", "counter", "Lifecycle trace records written (the trace's last seq).");
  e.sample({}, static_cast<double>(service.last_seq()));
  e.family("hmr_fleet_time_seconds", "gauge", "The fleet's clock (sim_world's simulation time).");
  e.sample({}, millis_to_seconds(service.now()));
  e.family("hmr_fleet_real_time_factor", "gauge", "Simulation seconds per wall second, as last measured.");
  e.sample({}, service.real_time_factor());

  e.family("hmr_http_requests_total", "counter", "HTTP requests answered, by route, method and status code.");
  for (const auto& [key, count] : http.snapshot())
    e.sample({{"route", std::get<0>(key)}, {"method", std::get<1>(key)}, {"code", std::to_string(std::get<2>(key))}},
             static_cast<double>(count));
  e.family("hmr_http_requests_in_flight", "gauge", "HTTP requests being handled now.");
  e.sample({}, static_cast<double>(gauges.in_flight));
  e.family("hmr_event_streams", "gauge", "Open /api/v1/events streams (dashboards).");
  e.sample({}, static_cast<double>(gauges.event_streams));
  return e.take();
}

}  // namespace hmr::server
