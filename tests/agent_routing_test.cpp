// The agent node's routing, without DDS: which samples wake a robot at once (its readers'
// filters) and which partition each answer it writes goes to (docs/protocol.md).
#include "hmr/agent/routing.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "hmr/auction.hpp"

namespace hmr::agent {
namespace {

// The paper's fleet: 4 classes of 20 robots; T2 (telemedicine) is served by CL0 alone.
const Fleet& fleet() {
  static const Fleet f = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  return f;
}

Routing routing_of(const std::string& robot) { return Routing(fleet(), *RobotId::parse(robot)); }

msg::RequestNotice notice(std::int64_t id, const std::string& type) { return {id, {.id = id, .type = type}}; }

bool in(const std::vector<int>& classes, int c) {
  return std::find(classes.begin(), classes.end(), c) != classes.end();
}

TEST(AgentRouting, ABidGoesToItsAuctioneersGroupAnOfferAndAReplyToTheirAddresseesClass) {
  const Routing r = routing_of("R0_3");
  EXPECT_EQ(r.route(msg::Bid{.robot = "R0_3", .auctioneer = "R1_6"}), (Route{{1, 6}, Reach::bid_group}));
  EXPECT_EQ(r.route(msg::Offer{.auctioneer = "R0_3", .robot = "R2_1"}), (Route{{2, 1}, Reach::class_partition}));
  EXPECT_EQ(r.route(msg::AwardReply{.robot = "R0_3", .auctioneer = "R3_19"}), (Route{{3, 19}, Reach::class_partition}));
}

TEST(AgentRouting, RefusesToAnswerNamesNotInTheFleet) {
  const Routing r = routing_of("R0_3");
  for (const std::string name : {"R4_0", "R0_20", "R0_-1", "robot", ""}) {
    EXPECT_EQ(r.route(msg::Bid{.auctioneer = name}), std::nullopt) << name;
    EXPECT_EQ(r.route(msg::Offer{.robot = name}), std::nullopt) << name;
    EXPECT_EQ(r.route(msg::AwardReply{.auctioneer = name}), std::nullopt) << name;
  }
  EXPECT_EQ(addressee(msg::Bid{.robot = "R0_3", .auctioneer = "R4_0"}), "R4_0");
  EXPECT_EQ(addressee(msg::Offer{.auctioneer = "R0_3", .robot = "R4_0"}), "R4_0");
}

// Request 5 of 4 classes: algorithm 2's auctioneer is R1_1 (class 5 mod 4, robot 5 / 4).
TEST(AgentRouting, ANoticeWakesItsAuctioneerAndTheFirstStageBiddersOnly) {
  const auto t2 = notice(5, "T2");
  EXPECT_TRUE(routing_of("R1_1").wakes_for(t2)) << "the auctioneer, though its class does not serve T2";
  EXPECT_TRUE(routing_of("R0_0").wakes_for(t2));
  EXPECT_TRUE(routing_of("R0_19").wakes_for(t2));
  EXPECT_FALSE(routing_of("R1_2").wakes_for(t2));
  EXPECT_FALSE(routing_of("R2_1").wakes_for(t2));
  // A type no class knows: only the auctioneer; a negative id (no request): nobody.
  EXPECT_TRUE(routing_of("R1_1").wakes_for(notice(5, "T99")));
  EXPECT_FALSE(routing_of("R0_0").wakes_for(notice(5, "T99")));
  EXPECT_FALSE(routing_of("R0_0").wakes_for(notice(-3, "T2")));

  for (const std::string type : {"T1", "T4", "T6"}) {
    const auto first = bidding_classes(fleet(), *fleet().find_type(type), 0);
    for (std::int64_t id = 0; id < 12; ++id)
      for (const RobotId robot : fleet().robots())
        EXPECT_EQ(Routing(fleet(), robot).wakes_for(notice(id, type)),
                  robot == auctioneer(id, fleet()) || in(first, robot.cls))
            << type << " request " << id << " at " << robot.str();
  }
}

TEST(AgentRouting, ACallAsksTheClassesOfItsStageButNotItsAuctioneer) {
  for (unsigned stage = 0; stage < kBiddingStages; ++stage) {
    const auto asked = bidding_classes(fleet(), *fleet().find_type("T1"), stage);
    ASSERT_FALSE(asked.empty()) << "T1 has bidders in both stages";
    const msg::AuctionCall call{
        .request_id = 8, .stage = stage, .auctioneer = "R0_2", .request = {.id = 8, .type = "T1"}};
    for (const RobotId robot : fleet().robots())
      EXPECT_EQ(Routing(fleet(), robot).asked(call), robot.str() != "R0_2" && in(asked, robot.cls))
          << "stage " << stage << " at " << robot.str();
  }
  const msg::AuctionCall t2{.stage = 1, .auctioneer = "R1_0", .request = {.type = "T2"}};
  EXPECT_FALSE(routing_of("R0_0").asked(t2)) << "T2 has no second stage";
  EXPECT_TRUE(routing_of("R0_0").asked({.stage = 0, .auctioneer = "R1_0", .request = {.type = "T2"}}));
}

}  // namespace
}  // namespace hmr::agent
