#include "hmr/request.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "hmr/validation.hpp"
#include "test_support.hpp"

namespace hmr {
namespace {

using nlohmann::json;

class RequestValidation : public ::testing::Test {
 protected:
  Fleet fleet = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  DistanceTable map = test::corridor({{"Dock1", 0}, {"Pharmacy", 10}, {"Ward", 40}, {"Dock2", 50}, {"Dock3", 60}},
                                     {"Dock1", "Dock2", "Dock3"});
  json good = {{"pickup", "Pharmacy"}, {"dropoff", "Ward"},     {"type", "T1"},        {"demand_kg", 5},
               {"earliest_time", 12.5}, {"deadline", 300},      {"constraint", "hard"}};

  std::vector<FieldError> errors_of(const json& body, Millis arrival = 10000) {
    try {
      parse_request(body, 7, arrival, fleet, map);
    } catch (const ValidationError& e) {
      return e.errors();
    }
    return {};
  }
};

TEST_F(RequestValidation, AcceptsAGoodRequest) {
  const ServiceRequest r = parse_request(good, 7, 10000, fleet, map);
  EXPECT_EQ(r.id, 7);
  EXPECT_EQ(r.pickup, map.find("Pharmacy"));
  EXPECT_EQ(r.dropoff, map.find("Ward"));
  EXPECT_EQ(r.type, 0);
  EXPECT_DOUBLE_EQ(r.demand_kg, 5);
  EXPECT_EQ(r.arrival, 10000);
  EXPECT_EQ(r.earliest, 12500);
  EXPECT_EQ(r.deadline, 300000);
  EXPECT_TRUE(r.hard());
}

TEST_F(RequestValidation, EarliestTimeDefaultsToArrival) {
  good.erase("earliest_time");
  EXPECT_EQ(parse_request(good, 1, 10000, fleet, map).earliest, 10000);
}

TEST_F(RequestValidation, JsonRoundTrip) {
  const ServiceRequest r = parse_request(good, 7, 10000, fleet, map);
  json again = request_to_json(r, fleet, map);
  EXPECT_EQ(again["id"], 7);
  EXPECT_EQ(again["arrival_time"], 10.0);
  again.erase("id");
  again.erase("arrival_time");
  EXPECT_EQ(parse_request(again, 7, 10000, fleet, map), r);
}

TEST_F(RequestValidation, TypeMustBeServedAndDemandWithinACapableClass) {
  json b = good;
  b["type"] = "T9";
  EXPECT_EQ(errors_of(b), (std::vector<FieldError>{{"type", "must be one of T1, T2, T3, T4, T5, T6, T7"}}));
  // T2 is served by CL0 only, whose capacity is 60 kg: eqs. 6 and 9 together.
  b["type"] = "T2";
  b["demand_kg"] = 61;
  const auto errors = errors_of(b);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].field, "demand_kg");
  EXPECT_NE(errors[0].reason.find("largest 60 kg"), std::string::npos) << errors[0].reason;
  b["type"] = "T7";  // CL0 (60 kg) and CL3 (95 kg) serve T7
  EXPECT_TRUE(errors_of(b).empty());
  b["demand_kg"] = 95.5;
  EXPECT_EQ(errors_of(b).size(), 1u);
}

TEST_F(RequestValidation, ReportsEveryFailingFieldAtOnce) {
  const json bad = {{"pickup", "Nowhere"}, {"dropoff", 3},          {"type", "T1"},         {"demand_kg", -2},
                    {"earliest_time", 50}, {"deadline", 40},        {"constraint", "firm"}, {"priority", 1}};
  std::vector<std::string> fields;
  for (const auto& e : errors_of(bad)) fields.push_back(e.field);
  EXPECT_EQ(fields, (std::vector<std::string>{"priority", "pickup", "dropoff", "demand_kg", "deadline", "constraint"}));
}

TEST_F(RequestValidation, RequiredFieldsAreNamed) {
  std::vector<std::string> fields;
  for (const auto& e : errors_of(json::object())) fields.push_back(e.field);
  EXPECT_EQ(fields,
            (std::vector<std::string>{"pickup", "dropoff", "type", "demand_kg", "deadline", "constraint"}));
  EXPECT_EQ(errors_of(json::array()), (std::vector<FieldError>{{"(body)", "must be a JSON object"}}));
}

TEST_F(RequestValidation, DeadlineMustFollowEarliestAndArrival) {
  json b = good;
  b["deadline"] = 12.5;  // equal to earliest
  ASSERT_EQ(errors_of(b).size(), 1u);
  EXPECT_EQ(errors_of(b)[0].field, "deadline");
  b.erase("earliest_time");
  b["deadline"] = 9;  // before the arrival at 10 s
  ASSERT_EQ(errors_of(b).size(), 1u);
  EXPECT_NE(errors_of(b)[0].reason.find("arrival"), std::string::npos);
  b["deadline"] = "soon";
  EXPECT_EQ(errors_of(b), (std::vector<FieldError>{{"deadline", "must be a number"}}));
}

TEST_F(RequestValidation, PriorityDefaultsToRoutineAndMustBeNamed) {
  EXPECT_EQ(parse_request(good, 7, 10000, fleet, map).priority, Priority::routine);
  for (auto [name, priority] : {std::pair{"routine", Priority::routine}, {"urgent", Priority::urgent}, {"stat", Priority::stat}}) {
    json b = good;
    b["priority"] = name;
    const ServiceRequest r = parse_request(b, 7, 10000, fleet, map);
    EXPECT_EQ(r.priority, priority);
    EXPECT_EQ(request_to_json(r, fleet, map)["priority"], name);
  }
  for (const json& bad : {json("STAT"), json("high"), json(1), json(nullptr)}) {
    json b = good;
    b["priority"] = bad;
    EXPECT_EQ(errors_of(b), (std::vector<FieldError>{{"priority", "must be \"stat\", \"urgent\" or \"routine\""}}))
        << bad;
  }
}

TEST(Penalty, IsLatenessOrZero) {
  EXPECT_EQ(penalty(100, 150), 0);
  EXPECT_EQ(penalty(150, 150), 0);
  EXPECT_EQ(penalty(151, 150), 1);
  EXPECT_EQ(penalty(5000, 1000), 4000);
}

TEST(Penalty, IsWeightedByPriorityInPlanning) {
  ServiceRequest r;
  r.deadline = 1000;
  EXPECT_EQ(weighted_penalty(r, 5000), 4000);  // routine: eq. 1 exactly
  r.priority = Priority::urgent;
  EXPECT_EQ(weighted_penalty(r, 5000), 12000);
  r.priority = Priority::stat;
  EXPECT_EQ(weighted_penalty(r, 5000), 40000);
  EXPECT_EQ(weighted_penalty(r, 1000), 0);  // on time costs nothing at any priority
}

}  // namespace
}  // namespace hmr
