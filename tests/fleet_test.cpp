#include "hmr/fleet.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "hmr/validation.hpp"
#include "test_support.hpp"

namespace hmr {
namespace {

const std::string kErUa = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
const std::string kUrUa = std::string(HMR_DATA_DIR) + "/config/fleet-ur-ua.json";

TEST(Fleet, ShippedErUaMatchesPaperTables) {
  const Fleet fleet = Fleet::load(kErUa);
  ASSERT_EQ(fleet.classes.size(), 4u);
  ASSERT_EQ(fleet.types.size(), 7u);
  EXPECT_EQ(fleet.robot_count(), 80u);
  // Table 1
  EXPECT_EQ(fleet.classes[0].start_dock, "Dock2");
  EXPECT_EQ(fleet.classes[1].start_dock, "Dock3");
  EXPECT_EQ(fleet.classes[3].start_dock, "Dock1");
  EXPECT_DOUBLE_EQ(fleet.classes[0].speed_mps, 1.5);
  EXPECT_DOUBLE_EQ(fleet.classes[3].speed_mps, 0.5);
  EXPECT_DOUBLE_EQ(fleet.classes[2].capacity_kg, 85);
  EXPECT_DOUBLE_EQ(fleet.classes[1].initial_energy_j, 5000);
  EXPECT_DOUBLE_EQ(fleet.classes[0].weight_kg, 90);
  // Table 2 and eq. 5
  EXPECT_DOUBLE_EQ(fleet.efficiency(0), 1.0);
  EXPECT_DOUBLE_EQ(fleet.efficiency(1), 3.0 / 7.0);
  EXPECT_DOUBLE_EQ(fleet.efficiency(2), 2.0 / 7.0);
  EXPECT_DOUBLE_EQ(fleet.efficiency(3), 2.0 / 7.0);
  EXPECT_TRUE(fleet.classes[1].serves(*fleet.find_type("T3")));
  EXPECT_FALSE(fleet.classes[1].serves(*fleet.find_type("T2")));
  EXPECT_TRUE(fleet.classes[3].serves(*fleet.find_type("T7")));
  EXPECT_FALSE(fleet.classes[3].serves(*fleet.find_type("T1")));
}

TEST(Fleet, ShippedUrUaHasUnequalClasses) {
  const Fleet fleet = Fleet::load(kUrUa);
  std::vector<int> counts;
  for (const auto& c : fleet.classes) counts.push_back(c.robot_count);
  EXPECT_EQ(counts, (std::vector<int>{13, 20, 22, 25}));
  EXPECT_EQ(fleet.robot_count(), 80u);
}

TEST(Fleet, RobotsAreListedClassByClassWithPaperIds) {
  const Fleet fleet = Fleet::load(kUrUa);
  const auto robots = fleet.robots();
  ASSERT_EQ(robots.size(), 80u);
  EXPECT_EQ(robots.front().str(), "R0_0");
  EXPECT_EQ(robots[13].str(), "R1_0");
  EXPECT_EQ(robots.back().str(), "R3_24");
  EXPECT_TRUE(fleet.contains({3, 24}));
  EXPECT_FALSE(fleet.contains({3, 25}));
  EXPECT_FALSE(fleet.contains({4, 0}));
}

TEST(RobotId, ParsesOnlyWellFormedIds) {
  EXPECT_EQ(RobotId::parse("R2_17"), (RobotId{2, 17}));
  EXPECT_EQ(RobotId::parse("R10_0"), (RobotId{10, 0}));
  for (const char* bad : {"", "R", "R1", "R1_", "R_1", "X1_2", "R1_2x", "R-1_2", "R1__2"})
    EXPECT_FALSE(RobotId::parse(bad)) << bad;
}

TEST(Fleet, JsonRoundTripKeepsEverything) {
  const Fleet fleet = Fleet::load(kErUa);
  const Fleet again = Fleet::from_json(fleet.to_json());
  EXPECT_EQ(again.to_json(), fleet.to_json());
}

TEST(Fleet, TravelModelIsOptionalAndKept) {
  nlohmann::json doc = Fleet::load(kErUa).to_json();
  doc["classes"][0].erase("travel");
  doc["classes"][1]["travel"] = {{"fixed_s", 2.5}, {"pace", 0.8}, {"bound_fixed_s", 4.0}, {"bound_pace", 0.6}};
  const Fleet fleet = Fleet::from_json(doc);
  EXPECT_EQ(fleet.classes[0].travel, TravelModel{});  // the paper's: d / v
  EXPECT_EQ(fleet.classes[1].travel, (TravelModel{{2.5, 0.8}, {4.0, 0.6}}));
  EXPECT_EQ(Fleet::from_json(fleet.to_json()).classes[1].travel, fleet.classes[1].travel);
}

TEST(Fleet, RefusesABoundFasterThanTheExpectedTimeAndTheOldSpeedFactor) {
  nlohmann::json doc = Fleet::load(kErUa).to_json();
  doc["classes"][1]["travel"] = {{"fixed_s", 2.5}, {"pace", 0.8}, {"bound_fixed_s", 4.0}, {"bound_pace", 0.9}};
  doc["classes"][2]["planning_speed_factor"] = 0.7;
  try {
    Fleet::from_json(doc, "bad.json");
    FAIL() << "accepted a bound faster than the expected time";
  } catch (const ValidationError& e) {
    ASSERT_EQ(e.errors().size(), 2u);
    EXPECT_EQ(e.errors()[0].field, "classes[1].travel.bound_pace");
    EXPECT_EQ(e.errors()[1].field, "classes[2].planning_speed_factor");
    EXPECT_NE(e.errors()[1].reason.find("travel"), std::string::npos) << e.errors()[1].reason;
  }
}

TEST(Fleet, EnergyFactorIsOptionalKeptAndChecked) {
  nlohmann::json doc = Fleet::load(kErUa).to_json();
  EXPECT_DOUBLE_EQ(Fleet::from_json(doc).classes[0].energy_factor, Fleet::load(kErUa).classes[0].energy_factor);
  doc["classes"][0].erase("energy_factor");
  EXPECT_DOUBLE_EQ(Fleet::from_json(doc).classes[0].energy_factor, 1.0);  // the paper's eq. 3
  doc["classes"][0]["energy_factor"] = 0.8;
  try {
    Fleet::from_json(doc);
    FAIL() << "an energy factor under 1 was accepted";
  } catch (const ValidationError& e) {
    ASSERT_EQ(e.errors().size(), 1u);
    EXPECT_EQ(e.errors()[0].field, "classes[0].energy_factor");
  }
}

TEST(Fleet, HardDeadlineMarginIsOptionalAndKept) {
  nlohmann::json doc = Fleet::load(kErUa).to_json();
  doc["hard_deadline_margin_s"] = 10;
  EXPECT_DOUBLE_EQ(Fleet::from_json(doc).hard_deadline_margin_s, 10.0);
  doc.erase("hard_deadline_margin_s");
  EXPECT_DOUBLE_EQ(Fleet::from_json(doc).hard_deadline_margin_s, 0.0);  // the paper's
  doc["hard_deadline_margin_s"] = -2;
  EXPECT_THROW(Fleet::from_json(doc), ValidationError);
}

TEST(Fleet, ReportsEveryBadFieldByName) {
  nlohmann::json doc = Fleet::load(kErUa).to_json();
  doc["classes"][1]["speed_mps"] = -1;
  doc["classes"][2].erase("weight_kg");
  doc["classes"][3]["types"][0] = "T9";
  doc["classes"][0]["robots"] = 2.5;
  doc["classes"][2]["travel"]["pace"] = 1.5;
  try {
    Fleet::from_json(doc, "bad.json");
    FAIL() << "accepted a bad fleet";
  } catch (const ValidationError& e) {
    std::vector<std::string> fields;
    for (const auto& f : e.errors()) fields.push_back(f.field);
    EXPECT_EQ(fields, (std::vector<std::string>{"classes[0].robots", "classes[1].speed_mps", "classes[2].weight_kg",
                                                "classes[2].travel.pace", "classes[3].types[0]"}));
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos);
  }
}

TEST(Fleet, RefusesTypesNoClassServes) {
  nlohmann::json doc = Fleet::load(kErUa).to_json();
  doc["classes"][0]["types"] = {"T1"};  // T2 and T5 were served by CL0 only
  try {
    Fleet::from_json(doc);
    FAIL();
  } catch (const ValidationError& e) {
    ASSERT_EQ(e.errors().size(), 2u);
    EXPECT_EQ(e.errors()[0].field, "request_types[1]");
    EXPECT_EQ(e.errors()[1].field, "request_types[4]");
  }
}

TEST(Fleet, StartDocksMustBeDocksOfTheMap) {
  Fleet fleet = Fleet::load(kErUa);
  const DistanceTable map = test::corridor({{"Dock1", 0}, {"Dock2", 5}, {"Dock3", 9}, {"A", 3}}, {"Dock1", "Dock2", "Dock3"});
  EXPECT_NO_THROW(fleet.check_against(map));
  fleet.classes[2].start_dock = "A";
  EXPECT_THROW(fleet.check_against(map), ValidationError);
}

TEST(Fleet, MissingFileIsAClearError) {
  try {
    Fleet::load("/nonexistent/fleet.json");
    FAIL();
  } catch (const ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be opened"), std::string::npos);
  }
}

}  // namespace
}  // namespace hmr
