// Every conversion between hmr::msg and the C types of idl/hmr_fleet.idl, in one place.
// Strings are C strings on the wire: an embedded '\0' cuts a std::string short.
#include "wire.hpp"

#include <cstring>

namespace hmr::dds::detail {

namespace {

char* dup(const std::string& s) { return dds_string_dup(s.c_str()); }
std::string str(const char* s) { return s ? std::string(s) : std::string(); }

// The C and C++ enums list the same enumerators in the same order (both come from the IDL).
template <class To, class From>
To as(From value) {
  return static_cast<To>(static_cast<int>(value));
}

#define HMR_SAME_ENUM(E, last) \
  static_assert(static_cast<int>(msg::E::last) == static_cast<int>(hmr_msg_##last), #E " differs from the IDL");
HMR_SAME_ENUM(TimeConstraint, SOFT)
HMR_SAME_ENUM(Infeasibility, DEADLINE)
HMR_SAME_ENUM(AwardState, REJECTED)
HMR_SAME_ENUM(TaskEventKind, ROBOT_FAILED)
HMR_SAME_ENUM(RobotStatus, FAILED)
HMR_SAME_ENUM(MotionGoal, CHARGE)
#undef HMR_SAME_ENUM

}  // namespace

void Wire<msg::ServiceRequest>::to_c(const msg::ServiceRequest& in, C& out) {
  out.id = in.id;
  out.pickup = dup(in.pickup);
  out.dropoff = dup(in.dropoff);
  out.type = dup(in.type);
  out.demand_kg = in.demand_kg;
  out.arrival_ms = in.arrival_ms;
  out.earliest_ms = in.earliest_ms;
  out.deadline_ms = in.deadline_ms;
  out.constraint = as<hmr_msg_TimeConstraint>(in.constraint);
}

msg::ServiceRequest Wire<msg::ServiceRequest>::from_c(const C& in) {
  return {.id = in.id,
          .pickup = str(in.pickup),
          .dropoff = str(in.dropoff),
          .type = str(in.type),
          .demand_kg = in.demand_kg,
          .arrival_ms = in.arrival_ms,
          .earliest_ms = in.earliest_ms,
          .deadline_ms = in.deadline_ms,
          .constraint = as<msg::TimeConstraint>(in.constraint)};
}

void Wire<msg::RequestNotice>::to_c(const msg::RequestNotice& in, C& out) {
  out.id = in.id;
  Wire<msg::ServiceRequest>::to_c(in.request, out.request);
}

msg::RequestNotice Wire<msg::RequestNotice>::from_c(const C& in) {
  return {.id = in.id, .request = Wire<msg::ServiceRequest>::from_c(in.request)};
}

void Wire<msg::RequestCancel>::to_c(const msg::RequestCancel& in, C& out) {
  out.id = in.id;
  out.time_ms = in.time_ms;
}

msg::RequestCancel Wire<msg::RequestCancel>::from_c(const C& in) {
  return {.id = in.id, .time_ms = in.time_ms};
}

void Wire<msg::AuctionCall>::to_c(const msg::AuctionCall& in, C& out) {
  out.request_id = in.request_id;
  out.round = in.round;
  out.stage = in.stage;
  out.auctioneer = dup(in.auctioneer);
  out.closes_ms = in.closes_ms;
  Wire<msg::ServiceRequest>::to_c(in.request, out.request);
}

msg::AuctionCall Wire<msg::AuctionCall>::from_c(const C& in) {
  return {.request_id = in.request_id,
          .round = in.round,
          .stage = in.stage,
          .auctioneer = str(in.auctioneer),
          .closes_ms = in.closes_ms,
          .request = Wire<msg::ServiceRequest>::from_c(in.request)};
}

void Wire<msg::Bid>::to_c(const msg::Bid& in, C& out) {
  out.request_id = in.request_id;
  out.round = in.round;
  out.robot = dup(in.robot);
  out.status = as<hmr_msg_Infeasibility>(in.status);
  out.penalty_ms = in.penalty_ms;
  out.marginal_penalty_ms = in.marginal_penalty_ms;
  out.completion_ms = in.completion_ms;
  out.efficiency = in.efficiency;
  out.used_energy_j = in.used_energy_j;
  out.remaining_energy_j = in.remaining_energy_j;
  out.plan_version = in.plan_version;
  out.auctioneer = dup(in.auctioneer);
}

msg::Bid Wire<msg::Bid>::from_c(const C& in) {
  return {.request_id = in.request_id,
          .round = in.round,
          .robot = str(in.robot),
          .status = as<msg::Infeasibility>(in.status),
          .penalty_ms = in.penalty_ms,
          .marginal_penalty_ms = in.marginal_penalty_ms,
          .completion_ms = in.completion_ms,
          .efficiency = in.efficiency,
          .used_energy_j = in.used_energy_j,
          .remaining_energy_j = in.remaining_energy_j,
          .plan_version = in.plan_version,
          .auctioneer = str(in.auctioneer)};
}

void Wire<msg::Offer>::to_c(const msg::Offer& in, C& out) {
  out.request_id = in.request_id;
  out.round = in.round;
  out.auctioneer = dup(in.auctioneer);
  out.robot = dup(in.robot);
  out.time_ms = in.time_ms;
}

msg::Offer Wire<msg::Offer>::from_c(const C& in) {
  return {.request_id = in.request_id,
          .round = in.round,
          .auctioneer = str(in.auctioneer),
          .robot = str(in.robot),
          .time_ms = in.time_ms};
}

void Wire<msg::Award>::to_c(const msg::Award& in, C& out) {
  out.request_id = in.request_id;
  out.round = in.round;
  out.auctioneer = dup(in.auctioneer);
  out.robot = dup(in.robot);
  out.state = as<hmr_msg_AwardState>(in.state);
  out.reason = as<hmr_msg_Infeasibility>(in.reason);
  out.time_ms = in.time_ms;
}

msg::Award Wire<msg::Award>::from_c(const C& in) {
  return {.request_id = in.request_id,
          .round = in.round,
          .auctioneer = str(in.auctioneer),
          .robot = str(in.robot),
          .state = as<msg::AwardState>(in.state),
          .reason = as<msg::Infeasibility>(in.reason),
          .time_ms = in.time_ms};
}

void Wire<msg::AwardReply>::to_c(const msg::AwardReply& in, C& out) {
  out.request_id = in.request_id;
  out.round = in.round;
  out.robot = dup(in.robot);
  out.accepted = in.accepted;
  out.auctioneer = dup(in.auctioneer);
}

msg::AwardReply Wire<msg::AwardReply>::from_c(const C& in) {
  return {.request_id = in.request_id,
          .round = in.round,
          .robot = str(in.robot),
          .accepted = in.accepted,
          .auctioneer = str(in.auctioneer)};
}

void Wire<msg::TaskEvent>::to_c(const msg::TaskEvent& in, C& out) {
  out.robot = dup(in.robot);
  out.sequence = in.sequence;
  out.kind = as<hmr_msg_TaskEventKind>(in.kind);
  out.request_id = in.request_id;
  out.time_ms = in.time_ms;
  out.location = dup(in.location);
  out.energy_j = in.energy_j;
  out.load_kg = in.load_kg;
  out.penalty_ms = in.penalty_ms;
}

msg::TaskEvent Wire<msg::TaskEvent>::from_c(const C& in) {
  return {.robot = str(in.robot),
          .sequence = in.sequence,
          .kind = as<msg::TaskEventKind>(in.kind),
          .request_id = in.request_id,
          .time_ms = in.time_ms,
          .location = str(in.location),
          .energy_j = in.energy_j,
          .load_kg = in.load_kg,
          .penalty_ms = in.penalty_ms};
}

void Wire<msg::RobotState>::to_c(const msg::RobotState& in, C& out) {
  out.robot = dup(in.robot);
  out.time_ms = in.time_ms;
  out.x = in.x;
  out.y = in.y;
  out.yaw = in.yaw;
  out.energy_j = in.energy_j;
  out.load_kg = in.load_kg;
  out.status = as<hmr_msg_RobotStatus>(in.status);
  out.location = dup(in.location);
  const auto n = static_cast<std::uint32_t>(in.srl.size());
  out.srl._maximum = out.srl._length = n;
  out.srl._buffer = n ? dds_sequence_long_long_allocbuf(n) : nullptr;
  out.srl._release = true;  // dds_sample_free releases the buffer
  if (n) std::memcpy(out.srl._buffer, in.srl.data(), n * sizeof(std::int64_t));
  out.plan_version = in.plan_version;
}

msg::RobotState Wire<msg::RobotState>::from_c(const C& in) {
  return {.robot = str(in.robot),
          .time_ms = in.time_ms,
          .x = in.x,
          .y = in.y,
          .yaw = in.yaw,
          .energy_j = in.energy_j,
          .load_kg = in.load_kg,
          .status = as<msg::RobotStatus>(in.status),
          .location = str(in.location),
          .srl = std::vector<std::int64_t>(in.srl._buffer, in.srl._buffer + in.srl._length),
          .plan_version = in.plan_version};
}

void Wire<msg::MotionCommand>::to_c(const msg::MotionCommand& in, C& out) {
  out.robot = dup(in.robot);
  out.command_id = in.command_id;
  out.goal = as<hmr_msg_MotionGoal>(in.goal);
  const auto n = static_cast<std::uint32_t>(in.path.size());
  out.path._maximum = out.path._length = n;
  out.path._buffer = n ? dds_sequence_hmr_msg_Waypoint_allocbuf(n) : nullptr;
  out.path._release = true;
  for (std::uint32_t i = 0; i < n; ++i) out.path._buffer[i] = {in.path[i].x, in.path[i].y};
  out.max_speed_mps = in.max_speed_mps;
  out.load_kg = in.load_kg;
  out.charge_ms = in.charge_ms;
}

msg::MotionCommand Wire<msg::MotionCommand>::from_c(const C& in) {
  msg::MotionCommand out{.robot = str(in.robot),
                         .command_id = in.command_id,
                         .goal = as<msg::MotionGoal>(in.goal),
                         .path = {},
                         .max_speed_mps = in.max_speed_mps,
                         .load_kg = in.load_kg,
                         .charge_ms = in.charge_ms};
  out.path.reserve(in.path._length);
  for (std::uint32_t i = 0; i < in.path._length; ++i) out.path.push_back({in.path._buffer[i].x, in.path._buffer[i].y});
  return out;
}

void Wire<msg::WorldRobot>::to_c(const msg::WorldRobot& in, C& out) {
  out.robot = dup(in.robot);
  out.time_ms = in.time_ms;
  out.x = in.x;
  out.y = in.y;
  out.yaw = in.yaw;
  out.speed_mps = in.speed_mps;
  out.energy_j = in.energy_j;
  out.charging = in.charging;
  out.command_id = in.command_id;
  out.command_done = in.command_done;
}

msg::WorldRobot Wire<msg::WorldRobot>::from_c(const C& in) {
  return {.robot = str(in.robot),
          .time_ms = in.time_ms,
          .x = in.x,
          .y = in.y,
          .yaw = in.yaw,
          .speed_mps = in.speed_mps,
          .energy_j = in.energy_j,
          .charging = in.charging,
          .command_id = in.command_id,
          .command_done = in.command_done};
}

void Wire<msg::RobotPresence>::to_c(const msg::RobotPresence& in, C& out) {
  out.robot = dup(in.robot);
  out.since_ms = in.since_ms;
}

msg::RobotPresence Wire<msg::RobotPresence>::from_c(const C& in) {
  return {.robot = str(in.robot), .since_ms = in.since_ms};
}

void Wire<msg::Clock>::to_c(const msg::Clock& in, C& out) {
  out.time_ms = in.time_ms;
  out.real_time_factor = in.real_time_factor;
}

msg::Clock Wire<msg::Clock>::from_c(const C& in) {
  return {.time_ms = in.time_ms, .real_time_factor = in.real_time_factor};
}

}  // namespace hmr::dds::detail
