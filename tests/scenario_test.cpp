#include "hmr/eval/scenario.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>

#include "hmr/validation.hpp"
#include "test_support.hpp"

namespace hmr {
namespace {

class ScenarioTest : public ::testing::Test {
 protected:
  Fleet fleet = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  DistanceTable map = test::hospital_corridor();
};

TEST_F(ScenarioTest, SameSeedSameStreamOtherSeedOtherStream) {
  ScenarioParams p;
  p.requests = 50;
  const Scenario a = generate_scenario(p, fleet, map);
  EXPECT_EQ(a.requests, generate_scenario(p, fleet, map).requests);
  p.seed = 2;
  EXPECT_NE(a.requests, generate_scenario(p, fleet, map).requests);
}

TEST_F(ScenarioTest, RequestsFollowSectionFiveTwo) {
  ScenarioParams p;
  p.requests = 400;
  p.max_earliest_delay_s = 30;
  for (auto config : {DeadlineConfig::e, DeadlineConfig::two_e, DeadlineConfig::five_to_ten_e, DeadlineConfig::mixed}) {
    p.deadlines = config;
    const Scenario s = generate_scenario(p, fleet, map);
    ASSERT_EQ(s.requests.size(), 400u);
    Millis previous = 0;
    int hard = 0;
    std::set<int> factors_seen;
    for (std::size_t i = 0; i < s.requests.size(); ++i) {
      const ServiceRequest& r = s.requests[i];
      EXPECT_EQ(r.id, static_cast<RequestId>(i + 1));
      EXPECT_GE(r.arrival - previous, 0);
      EXPECT_LE(r.arrival - previous, 10000);  // inter-arrival uniform in 0..10 s
      previous = r.arrival;
      EXPECT_NE(r.pickup, r.dropoff);
      EXPECT_FALSE(map.is_dock(r.pickup));
      EXPECT_GE(r.earliest, r.arrival);
      EXPECT_LE(r.earliest - r.arrival, seconds_to_millis(p.max_earliest_delay_s));
      double capacity = 0;
      for (const auto& c : fleet.classes)
        if (c.serves(r.type)) capacity = std::max(capacity, c.capacity_kg);
      EXPECT_GE(r.demand_kg, 1.0);
      EXPECT_LE(r.demand_kg, capacity / 2 + 0.05);
      // DD = factor × E, E = distance / slowest speed (0.5 m/s).
      const double e = map.meters(r.pickup, r.dropoff) / 0.5;
      const double factor = millis_to_seconds(r.deadline - r.earliest) / e;
      if (config == DeadlineConfig::e) {
        EXPECT_NEAR(factor, 1.0, 1e-3);
      }
      if (config == DeadlineConfig::two_e) {
        EXPECT_NEAR(factor, 2.0, 1e-3);
      }
      if (config == DeadlineConfig::five_to_ten_e) {
        EXPECT_GE(factor, 5.0 - 1e-3);
        EXPECT_LE(factor, 10.0 + 1e-3);
      }
      if (factor < 1.5) factors_seen.insert(1);
      else if (factor < 3) factors_seen.insert(2);
      else factors_seen.insert(5);
      hard += r.hard();
    }
    EXPECT_GT(hard, 150);
    EXPECT_LT(hard, 250);
    if (config == DeadlineConfig::mixed) {
      EXPECT_EQ(factors_seen.size(), 3u);  // all three mixed in
    }
  }
}

// A share of stat (and urgent) requests changes nothing but priorities: the stream compared
// with and without them is the same stream.
TEST_F(ScenarioTest, PrioritiesAreDrawnApartFromTheStream) {
  ScenarioParams p;
  p.requests = 1000;
  const Scenario routine = generate_scenario(p, fleet, map);
  for (const ServiceRequest& r : routine.requests) EXPECT_EQ(r.priority, Priority::routine);
  p.stat_fraction = 0.1;
  p.urgent_fraction = 0.2;
  Scenario mixed = generate_scenario(p, fleet, map);
  EXPECT_EQ(mixed.requests, generate_scenario(p, fleet, map).requests);  // seeded
  std::map<Priority, int> count;
  for (ServiceRequest& r : mixed.requests) {
    ++count[r.priority];
    r.priority = Priority::routine;
  }
  EXPECT_EQ(mixed.requests, routine.requests);
  EXPECT_NEAR(count[Priority::stat], 100, 30);
  EXPECT_NEAR(count[Priority::urgent], 200, 40);
  p.stat_fraction = 0.9;
  EXPECT_THROW(generate_scenario(p, fleet, map), std::invalid_argument);
}

TEST_F(ScenarioTest, FileRoundTrip) {
  ScenarioParams p;
  p.requests = 30;
  p.seed = 9;
  const Scenario s = generate_scenario(p, fleet, map);
  const auto path = std::filesystem::temp_directory_path() / ("hmr-scenario-" + std::to_string(::getpid()) + ".json");
  save_scenario(path, s, fleet, map);
  const Scenario back = load_scenario(path, fleet, map);
  std::filesystem::remove(path);
  EXPECT_EQ(back.requests, s.requests);
  EXPECT_EQ(back.name, s.name);
  EXPECT_EQ(back.params.seed, 9u);

  p.stat_fraction = 0.5;  // priorities go into the file and come back
  const Scenario prioritised = generate_scenario(p, fleet, map);
  const Scenario read = scenario_from_json(scenario_to_json(prioritised, fleet, map), fleet, map);
  EXPECT_EQ(read.requests, prioritised.requests);
  EXPECT_DOUBLE_EQ(read.params.stat_fraction, 0.5);
}

TEST_F(ScenarioTest, BadRequestsAreNamedByIndex) {
  ScenarioParams p;
  p.requests = 3;
  nlohmann::json doc = scenario_to_json(generate_scenario(p, fleet, map), fleet, map);
  doc["requests"][1]["pickup"] = "Mars";
  doc["requests"][2].erase("arrival_time");
  try {
    scenario_from_json(doc, fleet, map);
    FAIL();
  } catch (const ValidationError& e) {
    ASSERT_EQ(e.errors().size(), 2u);
    EXPECT_EQ(e.errors()[0].field, "requests[1].pickup");
    EXPECT_EQ(e.errors()[1].field, "requests[2].arrival_time");
  }
  doc["format"] = "other";
  EXPECT_THROW(scenario_from_json(doc, fleet, map), ValidationError);
}

// A field of the wrong type is a ValidationError naming it, not a json type_error that ends the
// process (fuzz_scenario_json found "version" as a string).
TEST_F(ScenarioTest, AWronglyTypedFieldIsNamed) {
  ScenarioParams p;
  p.requests = 1;
  const nlohmann::json good = scenario_to_json(generate_scenario(p, fleet, map), fleet, map);
  const std::vector<std::pair<std::string, nlohmann::json>> cases = {
      {"format", 1}, {"version", "1"}, {"name", 3}, {"generator.seed", "x"}, {"generator.deadlines", 2}};
  for (const auto& [field, value] : cases) {
    nlohmann::json doc = good;
    if (field.starts_with("generator.")) doc["generator"][field.substr(10)] = value;
    else doc[field] = value;
    try {
      scenario_from_json(doc, fleet, map);
      ADD_FAILURE() << field << " accepted";
    } catch (const ValidationError& e) {
      ASSERT_EQ(e.errors().size(), 1u);
      EXPECT_EQ(e.errors()[0].field, field);
    }
  }
}

TEST(DeadlineConfig, NamesRoundTrip) {
  for (const char* name : {"E", "2E", "5E-10E", "E-10E"}) {
    const auto c = parse_deadline_config(name);
    ASSERT_TRUE(c) << name;
    EXPECT_STREQ(to_string(*c), name);
  }
  EXPECT_FALSE(parse_deadline_config("3E"));
}

}  // namespace
}  // namespace hmr
