// The DDS messages of idl/hmr_fleet.idl as plain C++ values: one struct per IDL type, same field
// names, so the rest of the code never sees the C types idlc generates (common/dds/src only).
// What each field means is documented in the IDL; topics and QoS in docs/protocol.md.
// Every member has a default initializer, so designated initializers may leave any out.
//
// Each struct is followed by its member list (hmr/msg/fields.hpp), which the wire conversion
// and the round-trip test walk; the enums are the core's (the IDL's are checked against them in
// common/dds/src/wire.cpp). Adding a message: docs/protocol.md, "Adding a message".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hmr/execution.hpp"  // RobotStatus, TaskEventKind
#include "hmr/msg/fields.hpp"
#include "hmr/request.hpp"   // TimeConstraint, Priority
#include "hmr/schedule.hpp"  // Infeasibility

// Every message type that has a topic (all but Waypoint): X(Type) for each.
// The DDS library makes from this one list the wire conversions, the readers' and writers'
// instantiations and the topic table's declarations; the round-trip test, a test per type.
#define HMR_MESSAGE_TOPICS(X) \
  X(ServiceRequest)           \
  X(RequestNotice)            \
  X(RequestCancel)            \
  X(AuctionCall)              \
  X(Bid)                      \
  X(Offer)                    \
  X(Award)                    \
  X(AwardReply)               \
  X(TaskEvent)                \
  X(LegRecord)                \
  X(RobotState)               \
  X(MotionCommand)            \
  X(RobotPresence)            \
  X(WorldRobot)               \
  X(Clock)

namespace hmr::msg {

struct ServiceRequest {
  std::int64_t id = 0;  // key
  std::string pickup{};
  std::string dropoff{};
  std::string type{};
  double demand_kg = 0;
  std::int64_t arrival_ms = 0;
  std::int64_t earliest_ms = 0;
  std::int64_t deadline_ms = 0;
  TimeConstraint constraint = TimeConstraint::hard;
  Priority priority = Priority::routine;

  bool operator==(const ServiceRequest&) const = default;
};
HMR_MESSAGE_FIELDS(ServiceRequest, id, pickup, dropoff, type, demand_kg, arrival_ms, earliest_ms, deadline_ms,
                   constraint, priority);

struct RequestNotice {
  std::int64_t id = 0;  // key: request.id
  ServiceRequest request{};

  bool operator==(const RequestNotice&) const = default;
};
HMR_MESSAGE_FIELDS(RequestNotice, id, request);

struct RequestCancel {
  std::int64_t id = 0;  // key
  std::int64_t time_ms = 0;

  bool operator==(const RequestCancel&) const = default;
};
HMR_MESSAGE_FIELDS(RequestCancel, id, time_ms);

struct AuctionCall {
  std::int64_t request_id = 0;  // key
  std::uint32_t round = 0;      // key
  std::uint32_t stage = 0;      // key
  std::string auctioneer{};
  std::int64_t closes_ms = 0;
  ServiceRequest request{};  // the request auctioned, so that a robot can bid on the call alone
  std::string holder{};      // a hand-over's: the robot giving it up

  bool operator==(const AuctionCall&) const = default;
};
HMR_MESSAGE_FIELDS(AuctionCall, request_id, round, stage, auctioneer, closes_ms, request, holder);

struct Bid {
  std::int64_t request_id = 0;  // key
  std::uint32_t round = 0;      // key
  std::string robot{};          // key
  Infeasibility status = Infeasibility::none;
  std::int64_t penalty_ms = 0;
  std::int64_t marginal_penalty_ms = 0;
  std::int64_t completion_ms = 0;
  double efficiency = 0;
  double used_energy_j = 0;
  double remaining_energy_j = 0;
  std::uint32_t plan_version = 0;
  std::string auctioneer{};  // addressee: see dds::make_addressed_reader
  std::int64_t swap_request_id = -1;  // hmr-odta+: the request it could give up for this one
  std::int64_t swap_marginal_penalty_ms = 0;
  std::int64_t swap_saving_ms = 0;

  bool operator==(const Bid&) const = default;
};
HMR_MESSAGE_FIELDS(Bid, request_id, round, robot, status, penalty_ms, marginal_penalty_ms, completion_ms, efficiency,
                   used_energy_j, remaining_energy_j, plan_version, auctioneer, swap_request_id,
                   swap_marginal_penalty_ms, swap_saving_ms);

struct Offer {
  std::int64_t request_id = 0;  // key
  std::uint32_t round = 0;      // key
  std::string auctioneer{};
  std::string robot{};  // addressee: see dds::make_addressed_reader
  std::int64_t time_ms = 0;
  std::string holder{};              // a hand-over's reservation: take it over from this robot
  bool withdrawn = false;            // the reservation is off
  std::int64_t give_up_request_id = -1;  // a swap: take this offer's request in place of this one,
  std::string give_up_to{};              // handed to this robot
  std::uint32_t give_up_round = 0;       // in this round of it

  bool operator==(const Offer&) const = default;
};
HMR_MESSAGE_FIELDS(Offer, request_id, round, auctioneer, robot, time_ms, holder, withdrawn, give_up_request_id,
                   give_up_to, give_up_round);

enum class AwardState { ASSIGNED, REJECTED };

struct Award {
  std::int64_t request_id = 0;  // key
  std::uint32_t round = 0;
  std::string auctioneer{};
  std::string robot{};
  AwardState state = AwardState::ASSIGNED;
  Infeasibility reason = Infeasibility::none;
  std::int64_t time_ms = 0;

  bool operator==(const Award&) const = default;
};
HMR_MESSAGE_FIELDS(Award, request_id, round, auctioneer, robot, state, reason, time_ms);

struct AwardReply {
  std::int64_t request_id = 0;  // key
  std::uint32_t round = 0;      // key
  std::string robot{};
  bool accepted = false;
  std::string auctioneer{};  // addressee: see dds::make_addressed_reader

  bool operator==(const AwardReply&) const = default;
};
HMR_MESSAGE_FIELDS(AwardReply, request_id, round, robot, accepted, auctioneer);

struct TaskEvent {
  std::string robot{};  // key
  std::uint64_t sequence = 0;
  TaskEventKind kind = TaskEventKind::picked_up;
  std::int64_t request_id = -1;
  std::int64_t time_ms = 0;
  std::string location{};
  double energy_j = 0;
  double load_kg = 0;
  std::int64_t penalty_ms = 0;

  bool operator==(const TaskEvent&) const = default;
};
HMR_MESSAGE_FIELDS(TaskEvent, robot, sequence, kind, request_id, time_ms, location, energy_j, load_kg, penalty_ms);

struct LegRecord {
  std::string robot{};  // key
  std::uint64_t sequence = 0;
  std::string from{};
  std::string to{};
  double meters = 0;
  double speed_mps = 0;
  std::int64_t planned_ms = 0;
  std::int64_t actual_ms = 0;
  std::int64_t time_ms = 0;
  double model_j = 0;
  double used_j = 0;

  bool operator==(const LegRecord&) const = default;
};
HMR_MESSAGE_FIELDS(LegRecord, robot, sequence, from, to, meters, speed_mps, planned_ms, actual_ms, time_ms, model_j,
                   used_j);

struct RobotState {
  std::string robot{};  // key
  std::int64_t time_ms = 0;
  double x = 0;
  double y = 0;
  double yaw = 0;
  double energy_j = 0;
  double load_kg = 0;
  RobotStatus status = RobotStatus::free;
  std::string location{};
  std::vector<std::int64_t> srl{};
  std::uint32_t plan_version = 0;
  std::uint32_t fleet_seen = 0;  // robots the agent sees alive, itself included

  bool operator==(const RobotState&) const = default;
};
HMR_MESSAGE_FIELDS(RobotState, robot, time_ms, x, y, yaw, energy_j, load_kg, status, location, srl, plan_version,
                   fleet_seen);

struct Waypoint {
  double x = 0;
  double y = 0;

  bool operator==(const Waypoint&) const = default;
};
HMR_MESSAGE_FIELDS(Waypoint, x, y);

enum class MotionGoal { HOLD, FOLLOW, CHARGE };

struct MotionCommand {
  std::string robot{};  // key
  std::uint32_t command_id = 0;
  MotionGoal goal = MotionGoal::HOLD;
  std::vector<Waypoint> path{};
  double max_speed_mps = 0;
  double load_kg = 0;
  std::int64_t charge_ms = 0;
  bool urgent = false;

  bool operator==(const MotionCommand&) const = default;
};
HMR_MESSAGE_FIELDS(MotionCommand, robot, command_id, goal, path, max_speed_mps, load_kg, charge_ms, urgent);

// Written once by each agent; its instance state tells peers whether the robot is alive.
struct RobotPresence {
  std::string robot{};  // key
  std::int64_t since_ms = 0;

  bool operator==(const RobotPresence&) const = default;
};
HMR_MESSAGE_FIELDS(RobotPresence, robot, since_ms);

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
HMR_MESSAGE_FIELDS(WorldRobot, robot, time_ms, x, y, yaw, speed_mps, energy_j, charging, command_id, command_done);

// No key: one instance, the latest tick.
struct Clock {
  std::int64_t time_ms = 0;
  double real_time_factor = 1;

  bool operator==(const Clock&) const = default;
};
HMR_MESSAGE_FIELDS(Clock, time_ms, real_time_factor);

}  // namespace hmr::msg
