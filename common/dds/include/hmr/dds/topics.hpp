// The one place where each message type gets its topic name and QoS; every writer and reader of
// the fleet is made here, so both ends always agree. Why each choice: docs/protocol.md.
#pragma once

#include <string>
#include <utility>

#include "hmr/dds/entities.hpp"
#include "hmr/msg/messages.hpp"

namespace hmr::dds {

// Defined for every hmr::msg type that has a topic (HMR_MESSAGE_TOPICS), in topics.cpp.
template <class M>
struct TopicSpec {
  static const char* name();  // e.g. "hmr/requests"
  static Qos reader_qos();
  static Qos writer_qos();
};

// A writer or reader of M's topic with its QoS. The Topic entity is only needed while creating
// it (Cyclone keeps the type alive for the writer), so none is held. Every reader may be given
// its data listener (Reader<M>::Listener), set as it is created: nothing it receives comes before it.
template <class M>
Writer<M> make_writer(Participant& participant) {
  Topic<M> topic(participant, TopicSpec<M>::name());
  return Writer<M>(participant, topic, TopicSpec<M>::writer_qos());
}

template <class M>
Reader<M> make_reader(Participant& participant, typename Reader<M>::Listener on_data = {}) {
  Topic<M> topic(participant, TopicSpec<M>::name());
  return Reader<M>(participant, topic, TopicSpec<M>::reader_qos(), std::move(on_data));
}

// Bids and award replies go to one robot, the auctioneer named in them, yet every agent reads
// the topic (any may be an auctioneer): an addressed reader keeps only those for `addressee`,
// so an auction of 80 robots wakes its auctioneer 80 times instead of every agent 80 times.
// The filter runs at the receiver, though: every process whose reader matches the writer still
// receives, parses and acknowledges the sample. So readers are split by partition too. Bids,
// the one message of an auction every robot sends, go out in the auctioneer's group partition,
// one per small group of its class (robot index mod kAuctioneerGroups): with the paper's 20
// robots per class a bid reaches 5 processes, not the class's 20, where the filter drops it but
// at the auctioneer. Each agent keeps a bid writer per class and group, so more groups mean more
// endpoints to discover and hold (memory) in every process. Offers and replies, one of each per
// auction, go out in their addressee's class partition (the winner's, the auctioneer's).
inline constexpr int kAuctioneerGroups = 4;
int auctioneer_group(int robot_index);  // robot_index mod kAuctioneerGroups
std::string auctioneer_partition(int robot_class, int group);  // bids: "auctioneers/CL1/G2"
std::string auctioneer_partition(int robot_class);             // offers, replies: "auctioneers/CL1"

template <class M>
Reader<M> make_addressed_reader(Participant& participant, std::string addressee, const std::string& partition,
                                typename Reader<M>::Listener on_data = {}) {
  Topic<M> topic(participant, TopicSpec<M>::name());  // its own entity: the filter is set on it
  return Reader<M>(participant, topic, TopicSpec<M>::reader_qos().partition(partition), std::move(addressee),
                   std::move(on_data));
}

// A reader of M's topic that keeps only what `keep` accepts (a pure function of the sample, run on
// Cyclone's receive thread). Each gets its own Topic entity, which carries the filter.
template <class M>
Reader<M> make_filtered_reader(Participant& participant, std::function<bool(const M&)> keep,
                               typename Reader<M>::Listener on_data = {}) {
  Topic<M> topic(participant, TopicSpec<M>::name());
  return Reader<M>(participant, topic, TopicSpec<M>::reader_qos(), std::move(keep), std::move(on_data));
}

// The same, in `partition`.
template <class M>
Reader<M> make_filtered_reader(Participant& participant, const std::string& partition,
                               std::function<bool(const M&)> keep, typename Reader<M>::Listener on_data = {}) {
  Topic<M> topic(participant, TopicSpec<M>::name());
  return Reader<M>(participant, topic, TopicSpec<M>::reader_qos().partition(partition), std::move(keep),
                   std::move(on_data));
}

// One robot's own data (its body's WorldRobot) travels in the robot's partition, so its agent
// receives that robot only rather than the whole fleet's. Readers of every robot use
// kEveryRobotPartition.
std::string robot_partition(const std::string& robot);  // "robot/R0_3"
inline constexpr const char* kEveryRobotPartition = "robot/*";

template <class M>
Writer<M> make_writer(Participant& participant, const std::string& partition) {
  Topic<M> topic(participant, TopicSpec<M>::name());
  return Writer<M>(participant, topic, TopicSpec<M>::writer_qos().partition(partition));
}

template <class M>
Reader<M> make_reader(Participant& participant, const std::string& partition,
                      typename Reader<M>::Listener on_data = {}) {
  Topic<M> topic(participant, TopicSpec<M>::name());
  return Reader<M>(participant, topic, TopicSpec<M>::reader_qos().partition(partition), std::move(on_data));
}

#define HMR_DDS_EXTERN_SPEC(M) extern template struct TopicSpec<msg::M>;
HMR_MESSAGE_TOPICS(HMR_DDS_EXTERN_SPEC)
#undef HMR_DDS_EXTERN_SPEC

}  // namespace hmr::dds
