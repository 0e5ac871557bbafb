#include "hmr/msg/checks.hpp"

#include <cmath>
#include <algorithm>
#include <optional>

#include "hmr/time.hpp"

namespace hmr::msg {

namespace {

// Collects the first reason a message fails, naming the message: "Bid for request 3: ...".
class Check {
 public:
  explicit Check(std::string what) : what_(std::move(what)) {}
  Check& that(bool holds, const std::string& reason) {
    if (!holds && why_.empty()) why_ = what_ + ": " + reason;
    return *this;
  }
  // A robot of this fleet; `allow_empty` for fields that may name none.
  Check& robot(const std::string& name, const Fleet& fleet, const char* field, bool allow_empty = false) {
    if (allow_empty && name.empty()) return *this;
    const std::optional<RobotId> id = RobotId::parse(name);
    return that(id && fleet.contains(*id), std::string(field) + " '" + name + "' is not a robot of the fleet");
  }
  Check& time(std::int64_t ms, const char* field) {
    return that(ms >= 0 && ms <= kLatestPlausibleMs, std::string(field) + " " + std::to_string(ms) + " ms is out of range");
  }
  // A time a bid may also give as kNever (an "infinite" bid: algorithm 3).
  Check& bid_time(std::int64_t ms, const char* field) { return ms == kNever ? *this : time(ms, field); }
  Check& request_id(std::int64_t id, const char* field = "request id") {
    return that(id >= 1, std::string(field) + " " + std::to_string(id) + " is not a request id");
  }
  Check& finite(double v, const char* field) { return that(std::isfinite(v), std::string(field) + " is not a number"); }
  Check& within(double v, double low, double high, const char* field) {
    return that(std::isfinite(v) && v >= low && v <= high,
                std::string(field) + " " + std::to_string(v) + " is outside " + std::to_string(low) + " to " +
                    std::to_string(high));
  }
  Check& place(const std::string& name, const DistanceTable& map, const char* field, bool allow_empty = false) {
    if (allow_empty && name.empty()) return *this;
    return that(map.find(name) != kNoLocation, std::string(field) + " '" + name + "' is not a place of the map");
  }
  std::string result() const { return why_; }

 private:
  std::string what_, why_;
};

std::string about(const char* type, std::int64_t request) { return std::string(type) + " for request " + std::to_string(request); }
std::string from(const char* type, const std::string& robot) { return std::string(type) + " of " + robot; }

// The class of a robot the fleet has (checked before).
const RobotClass* class_of(const std::string& name, const Fleet& fleet) {
  const auto id = RobotId::parse(name);
  return id && fleet.contains(*id) ? &fleet.robot_class(id->cls) : nullptr;
}

// Energies and loads a robot of its class can hold: a battery charged past full or a load past
// capacity by more than rounding is not a reading (1 % and 1 J, 0.1 kg of slack).
Check& fits_class(Check& c, const std::string& robot, double energy_j, double load_kg, const Fleet& fleet) {
  if (const RobotClass* cls = class_of(robot, fleet)) {
    c.within(energy_j, 0.0, cls->initial_energy_j * 1.01 + 1.0, "energy_j");
    c.within(load_kg, 0.0, cls->capacity_kg + 0.1, "load_kg");
  }
  return c;
}

double largest_capacity(const Fleet& fleet) {
  double most = 0;
  for (const RobotClass& c : fleet.classes) most = std::max(most, c.capacity_kg);
  return most;
}

// A bid's energies may be far from the battery's (an infeasible bid says how far), not infinite.
constexpr double kMostEnergyJ = 1e12;

}  // namespace

std::string implausible(const ServiceRequest& m, const Fleet& fleet, const DistanceTable& map) {
  Check c(about("request", m.id));
  c.request_id(m.id).place(m.pickup, map, "pickup").place(m.dropoff, map, "dropoff");
  c.that(fleet.find_type(m.type).has_value(), "type '" + m.type + "' is not a type of the fleet");
  // Demands past every class's capacity are the auction's to reject ("capacity exceeded"), but
  // not without bound.
  c.within(m.demand_kg, 0.0, 100 * std::max(1.0, largest_capacity(fleet)), "demand_kg");
  c.time(m.arrival_ms, "arrival").time(m.earliest_ms, "earliest").time(m.deadline_ms, "deadline");
  c.that(m.earliest_ms <= m.deadline_ms, "its window ends before it starts");
  return c.result();
}

std::string implausible(const RequestNotice& m, const Fleet& fleet, const DistanceTable& map) {
  Check c(about("notice", m.id));
  c.that(m.id == m.request.id, "names request " + std::to_string(m.request.id));
  if (const std::string why = c.result(); !why.empty()) return why;
  return implausible(m.request, fleet, map);
}

std::string implausible(const RequestCancel& m, const Fleet&, const DistanceTable&) {
  return Check(about("cancel", m.id)).request_id(m.id).time(m.time_ms, "time").result();
}

std::string implausible(const AuctionCall& m, const Fleet& fleet, const DistanceTable& map) {
  Check c(about("auction call", m.request_id));
  c.request_id(m.request_id).robot(m.auctioneer, fleet, "auctioneer").robot(m.holder, fleet, "holder", true);
  c.time(m.closes_ms, "closes").that(m.request.id == m.request_id, "carries request " + std::to_string(m.request.id));
  if (const std::string why = c.result(); !why.empty()) return why;
  return implausible(m.request, fleet, map);
}

std::string implausible(const Bid& m, const Fleet& fleet, const DistanceTable&) {
  Check c(about("bid", m.request_id));
  c.request_id(m.request_id).robot(m.robot, fleet, "robot").robot(m.auctioneer, fleet, "auctioneer");
  c.bid_time(m.penalty_ms, "penalty").bid_time(m.marginal_penalty_ms, "marginal penalty");
  c.bid_time(m.completion_ms, "completion");
  c.within(m.efficiency, 0.0, 1e9, "efficiency");
  c.within(m.used_energy_j, -kMostEnergyJ, kMostEnergyJ, "used_energy_j");
  c.within(m.remaining_energy_j, -kMostEnergyJ, kMostEnergyJ, "remaining_energy_j");
  c.that(m.swap_request_id == -1 || m.swap_request_id >= 1, "swap request id " + std::to_string(m.swap_request_id));
  c.that(std::abs(m.swap_marginal_penalty_ms) <= kNever && std::abs(m.swap_saving_ms) <= kNever,
         "swap figures out of range");
  return c.result();
}

std::string implausible(const Offer& m, const Fleet& fleet, const DistanceTable&) {
  Check c(about("offer", m.request_id));
  c.request_id(m.request_id).robot(m.auctioneer, fleet, "auctioneer").robot(m.robot, fleet, "robot");
  c.time(m.time_ms, "time").robot(m.holder, fleet, "holder", true).robot(m.give_up_to, fleet, "give_up_to", true);
  c.that(m.give_up_request_id == -1 || m.give_up_request_id >= 1, "give-up request id " + std::to_string(m.give_up_request_id));
  return c.result();
}

std::string implausible(const Award& m, const Fleet& fleet, const DistanceTable&) {
  Check c(about("award", m.request_id));
  c.request_id(m.request_id).robot(m.auctioneer, fleet, "auctioneer").time(m.time_ms, "time");
  if (m.state == AwardState::ASSIGNED) c.robot(m.robot, fleet, "robot");
  return c.result();
}

std::string implausible(const AwardReply& m, const Fleet& fleet, const DistanceTable&) {
  Check c(about("award reply", m.request_id));
  return c.request_id(m.request_id).robot(m.robot, fleet, "robot").robot(m.auctioneer, fleet, "auctioneer").result();
}

std::string implausible(const TaskEvent& m, const Fleet& fleet, const DistanceTable& map) {
  Check c(from("task event", m.robot));
  c.robot(m.robot, fleet, "robot").time(m.time_ms, "time").time(m.penalty_ms, "penalty");
  c.that(m.request_id == -1 || m.request_id >= 1, "request id " + std::to_string(m.request_id));
  const bool about_a_request = m.kind == TaskEventKind::picked_up || m.kind == TaskEventKind::delivered ||
                               m.kind == TaskEventKind::dropped;
  if (about_a_request) c.request_id(m.request_id);
  c.place(m.location, map, "location", true);
  return fits_class(c, m.robot, m.energy_j, m.load_kg, fleet).result();
}

std::string implausible(const LegRecord& m, const Fleet& fleet, const DistanceTable& map) {
  Check c(from("leg record", m.robot));
  c.robot(m.robot, fleet, "robot").place(m.from, map, "from", true).place(m.to, map, "to", true);
  c.within(m.meters, 0.0, 1e6, "meters").within(m.speed_mps, 0.0, 100.0, "speed_mps");
  c.time(m.planned_ms, "planned").that(std::abs(m.actual_ms) <= kLatestPlausibleMs, "actual out of range");
  c.time(m.time_ms, "time").within(m.model_j, 0.0, kMostEnergyJ, "model_j").within(m.used_j, -kMostEnergyJ, kMostEnergyJ, "used_j");
  return c.result();
}

std::string implausible(const RobotState& m, const Fleet& fleet, const DistanceTable& map) {
  Check c(from("robot state", m.robot));
  c.robot(m.robot, fleet, "robot").time(m.time_ms, "time");
  c.within(m.x, -1e6, 1e6, "x").within(m.y, -1e6, 1e6, "y").finite(m.yaw, "yaw");
  c.place(m.location, map, "location", true);
  for (const std::int64_t id : m.srl) c.request_id(id, "srl entry");
  c.that(m.fleet_seen <= fleet.robot_count(), "sees " + std::to_string(m.fleet_seen) + " robots");
  return fits_class(c, m.robot, m.energy_j, m.load_kg, fleet).result();
}

std::string implausible(const MotionCommand& m, const Fleet& fleet, const DistanceTable&) {
  Check c(from("motion command", m.robot));
  c.robot(m.robot, fleet, "robot").time(m.charge_ms, "charge");
  for (const Waypoint& w : m.path) c.within(w.x, -1e6, 1e6, "waypoint x").within(w.y, -1e6, 1e6, "waypoint y");
  if (const RobotClass* cls = class_of(m.robot, fleet)) {
    c.within(m.max_speed_mps, 0.0, cls->speed_mps * 1.01, "max_speed_mps");
    c.within(m.load_kg, 0.0, cls->capacity_kg + 0.1, "load_kg");
  }
  return c.result();
}

std::string implausible(const RobotPresence& m, const Fleet& fleet, const DistanceTable&) {
  return Check(from("presence", m.robot)).robot(m.robot, fleet, "robot").time(m.since_ms, "since").result();
}

std::string implausible(const WorldRobot& m, const Fleet& fleet, const DistanceTable&) {
  Check c(from("body state", m.robot));
  c.robot(m.robot, fleet, "robot").time(m.time_ms, "time");
  c.within(m.x, -1e6, 1e6, "x").within(m.y, -1e6, 1e6, "y").finite(m.yaw, "yaw").within(m.speed_mps, -100.0, 100.0, "speed");
  if (const RobotClass* cls = class_of(m.robot, fleet)) c.within(m.energy_j, 0.0, cls->initial_energy_j * 1.01 + 1.0, "energy_j");
  return c.result();
}

std::string implausible(const Clock& m, const Fleet&, const DistanceTable&) {
  return Check("clock").time(m.time_ms, "time").within(m.real_time_factor, 1e-3, 1e4, "real_time_factor").result();
}

}  // namespace hmr::msg
