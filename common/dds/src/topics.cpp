#include "hmr/dds/topics.hpp"

#include <type_traits>

namespace hmr::dds {

namespace {

using namespace std::chrono_literals;

struct Spec {
  const char* name;
  Qos qos;  // readers and writers alike
};

// Reliable and keep-last 1 everywhere but the best-effort streams and the task event log.
Qos durable() { return Qos{}.reliable().transient_local().keep_last(1); }
Qos transient() { return Qos{}.reliable().volatile_().keep_last(1); }
Qos stream() { return Qos{}.best_effort().volatile_().keep_last(1); }

Spec spec(std::type_identity<msg::ServiceRequest>) { return {"hmr/requests", durable()}; }
Spec spec(std::type_identity<msg::RequestNotice>) { return {"hmr/request_notices", transient()}; }
Spec spec(std::type_identity<msg::RequestCancel>) { return {"hmr/cancels", durable()}; }
Spec spec(std::type_identity<msg::AuctionCall>) { return {"hmr/auction_calls", transient()}; }
Spec spec(std::type_identity<msg::Bid>) { return {"hmr/bids", transient()}; }
Spec spec(std::type_identity<msg::Offer>) { return {"hmr/offers", transient()}; }
Spec spec(std::type_identity<msg::Award>) { return {"hmr/awards", durable()}; }
Spec spec(std::type_identity<msg::AwardReply>) { return {"hmr/award_replies", transient()}; }
Spec spec(std::type_identity<msg::TaskEvent>) { return {"hmr/task_events", durable().keep_last(256)}; }
// A robot's last 64 legs stay for agents that join later: a restarted robot starts calibrated.
Spec spec(std::type_identity<msg::LegRecord>) { return {"hmr/legs", durable().keep_last(64)}; }
Spec spec(std::type_identity<msg::RobotState>) { return {"hmr/robot_states", transient().liveliness_automatic(10s)}; }
Spec spec(std::type_identity<msg::RobotPresence>) {
  return {"hmr/robot_presence", durable().liveliness_automatic(10s)};
}
Spec spec(std::type_identity<msg::MotionCommand>) { return {"hmr/motion_commands", durable()}; }
Spec spec(std::type_identity<msg::WorldRobot>) { return {"hmr/world_robots", stream()}; }
Spec spec(std::type_identity<msg::Clock>) { return {"hmr/clock", stream()}; }

}  // namespace

std::string robot_partition(const std::string& robot) { return "robot/" + robot; }
int auctioneer_group(int robot_index) {
  const int g = robot_index % kAuctioneerGroups;
  return g < 0 ? g + kAuctioneerGroups : g;
}
std::string auctioneer_partition(int robot_class) { return "auctioneers/CL" + std::to_string(robot_class); }
std::string auctioneer_partition(int robot_class, int group) {
  return "auctioneers/CL" + std::to_string(robot_class) + "/G" + std::to_string(group);
}

template <class M>
const char* TopicSpec<M>::name() {
  return spec(std::type_identity<M>{}).name;
}

template <class M>
Qos TopicSpec<M>::reader_qos() {
  return spec(std::type_identity<M>{}).qos;
}

// Writers never dispose implicitly: a writer that goes away (a crash or a clean exit alike)
// leaves its instances no_writers; disposing is a decision of the protocol (a resolved request).
template <class M>
Qos TopicSpec<M>::writer_qos() {
  return spec(std::type_identity<M>{}).qos.autodispose_unregistered(false);
}

#define HMR_DDS_SPEC(M) template struct TopicSpec<msg::M>;
HMR_MESSAGE_TOPICS(HMR_DDS_SPEC)
#undef HMR_DDS_SPEC

}  // namespace hmr::dds
