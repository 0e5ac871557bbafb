// The DDS messages of idl/hmr_fleet.idl as plain C++ values: one struct per IDL type, same field
// names, so the rest of the code never sees the C types idlc generates (common/dds/src only).
// What each field means is documented in the IDL; topics and QoS in docs/protocol.md.
// Every member has a default initializer, so designated initializers may leave any out.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hmr::msg {

enum class TimeConstraint { HARD, SOFT };

struct ServiceRequest {
  std::int64_t id = 0;  // key
  std::string pickup{};
  std::string dropoff{};
  std::string type{};
  double demand_kg = 0;
  std::int64_t arrival_ms = 0;
  std::int64_t earliest_ms = 0;
  std::int64_t deadline_ms = 0;
  TimeConstraint constraint = TimeConstraint::HARD;

  bool operator==(const ServiceRequest&) const = default;
};

struct RequestNotice {
  std::int64_t id = 0;  // key: request.id
  ServiceRequest request{};

  bool operator==(const RequestNotice&) const = default;
};

struct RequestCancel {
  std::int64_t id = 0;  // key
  std::int64_t time_ms = 0;

  bool operator==(const RequestCancel&) const = default;
};

struct AuctionCall {
  std::int64_t request_id = 0;  // key
  std::uint32_t round = 0;      // key
  std::uint32_t stage = 0;      // key
  std::string auctioneer{};
  std::int64_t closes_ms = 0;
  ServiceRequest request{};  // the request auctioned, so that a robot can bid on the call alone

  bool operator==(const AuctionCall&) const = default;
};

enum class Infeasibility { FEASIBLE, TYPE_NOT_SERVED, CAPACITY, ENERGY, DEADLINE };

struct Bid {
  std::int64_t request_id = 0;  // key
  std::uint32_t round = 0;      // key
  std::string robot{};          // key
  Infeasibility status = Infeasibility::FEASIBLE;
  std::int64_t penalty_ms = 0;
  std::int64_t marginal_penalty_ms = 0;
  std::int64_t completion_ms = 0;
  double efficiency = 0;
  double used_energy_j = 0;
  double remaining_energy_j = 0;
  std::uint32_t plan_version = 0;
  std::string auctioneer{};  // addressee: see dds::make_addressed_reader

  bool operator==(const Bid&) const = default;
};

struct Offer {
  std::int64_t request_id = 0;  // key
  std::uint32_t round = 0;      // key
  std::string auctioneer{};
  std::string robot{};  // addressee: see dds::make_addressed_reader
  std::int64_t time_ms = 0;

  bool operator==(const Offer&) const = default;
};

enum class AwardState { ASSIGNED, REJECTED };

struct Award {
  std::int64_t request_id = 0;  // key
  std::uint32_t round = 0;
  std::string auctioneer{};
  std::string robot{};
  AwardState state = AwardState::ASSIGNED;
  Infeasibility reason = Infeasibility::FEASIBLE;
  std::int64_t time_ms = 0;

  bool operator==(const Award&) const = default;
};

struct AwardReply {
  std::int64_t request_id = 0;  // key
  std::uint32_t round = 0;      // key
  std::string robot{};
  bool accepted = false;
  std::string auctioneer{};  // addressee: see dds::make_addressed_reader

  bool operator==(const AwardReply&) const = default;
};

enum class TaskEventKind { PICKED_UP, DELIVERED, CHARGE_START, CHARGE_END, DROPPED, ROBOT_FAILED };

struct TaskEvent {
  std::string robot{};  // key
  std::uint64_t sequence = 0;
  TaskEventKind kind = TaskEventKind::PICKED_UP;
  std::int64_t request_id = -1;
  std::int64_t time_ms = 0;
  std::string location{};
  double energy_j = 0;
  double load_kg = 0;
  std::int64_t penalty_ms = 0;

  bool operator==(const TaskEvent&) const = default;
};

enum class RobotStatus { FREE, BUSY, CHARGING, FAILED };

struct RobotState {
  std::string robot{};  // key
  std::int64_t time_ms = 0;
  double x = 0;
  double y = 0;
  double yaw = 0;
  double energy_j = 0;
  double load_kg = 0;
  RobotStatus status = RobotStatus::FREE;
  std::string location{};
  std::vector<std::int64_t> srl{};
  std::uint32_t plan_version = 0;

  bool operator==(const RobotState&) const = default;
};

struct Waypoint {
  double x = 0;
  double y = 0;

  bool operator==(const Waypoint&) const = default;
};

enum class MotionGoal { HOLD, FOLLOW, CHARGE };

struct MotionCommand {
  std::string robot{};  // key
  std::uint32_t command_id = 0;
  MotionGoal goal = MotionGoal::HOLD;
  std::vector<Waypoint> path{};
  double max_speed_mps = 0;
  double load_kg = 0;
  std::int64_t charge_ms = 0;

  bool operator==(const MotionCommand&) const = default;
};

// Written once by each agent; its instance state tells peers whether the robot is alive.
struct RobotPresence {
  std::string robot{};  // key
  std::int64_t since_ms = 0;

  bool operator==(const RobotPresence&) const = default;
};

struct WorldRobot {
  std::string robot{};  // key
  std::int64_t time_ms = 0;
  double x = 0;
  double y = 0;
  double yaw = 0;
  double speed_mps = 0;
  double energy_j = 0;
  bool charging = false;
  std::uint32_t command_id = 0;
  bool command_done = false;

  bool operator==(const WorldRobot&) const = default;
};

// No key: one instance, the latest tick.
struct Clock {
  std::int64_t time_ms = 0;
  double real_time_factor = 1;

  bool operator==(const Clock&) const = default;
};

}  // namespace hmr::msg
