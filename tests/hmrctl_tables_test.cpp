// What hmrctl prints from the server's answers, and the exit code of each answer, without a server.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "hmr/ctl/api.hpp"
#include "hmr/ctl/tables.hpp"

namespace hmr::ctl {
namespace {

using nlohmann::json;

TEST(hmrctl_tables, ColumnsAlignAndNumbersAlignRight) {
  Table t({{"id", true}, {"name"}, {"note"}});
  t.add({"7", "Pharmacy", ""});
  t.add({"12", "ICU", "x"});
  EXPECT_EQ(t.str(),
            "id  name      note\n"
            " 7  Pharmacy\n"
            "12  ICU       x\n");
}

TEST(hmrctl_tables, RobotsInClassThenIndexOrderWithTheirClass) {
  const json robots = json::parse(R"({
    "R0_10": {"robot": "R0_10", "alive": true, "status": "busy", "x": 1.25, "y": 12.5, "energy_j": 3870.4,
              "load_kg": 5, "location": ""},
    "R0_2": {"robot": "R0_2", "alive": true, "status": "free", "x": 4.5, "y": 3.5, "energy_j": 4000,
             "load_kg": 0, "location": "Dock1"},
    "R1_0": {"robot": "R1_0", "alive": false}})");
  EXPECT_EQ(robots_table(robots),
            "robot  class  status    x     y  battery J  load kg  location  alive\n"
            "R0_2   CL0    free    4.5   3.5       4000      0.0  Dock1     yes\n"
            "R0_10  CL0    busy    1.2  12.5       3870      5.0  -         yes\n"
            "R1_0   CL1    -         -     -          -        -  -         no\n");
  EXPECT_EQ(robots_table(json::object()), "no robot has reported (a --standalone server has none)\n");
}

TEST(hmrctl_tables, EachRequestSaysWhatHappenedLast) {
  const auto request = [](const char* status, json extra) {
    json r = {{"id", 1},          {"status", status},     {"type", "T1"},       {"pickup", "Pharmacy"},
              {"dropoff", "ICU"}, {"demand_kg", 5.0},     {"arrival_time", 0.5}, {"deadline", 400.0},
              {"constraint", "hard"}, {"robot", nullptr}};
    r.update(extra);
    return r;
  };
  const std::string table = requests_table({
      request("pending", json::object()),
      request("in_progress", {{"robot", "R1_2"}, {"awarded_time", 3.0}}),
      request("in_progress", {{"robot", "R1_2"}, {"awarded_time", 3.0}, {"picked_up_time", 9.04}}),
      request("completed", {{"robot", "R1_2"}, {"delivered_time", 120.0}, {"penalty_s", 0.0}}),
      request("rejected", {{"reason", "hard deadline missed"}}),
      request("cancelled", {{"cancelled_time", 5.586}}),
  });
  EXPECT_NE(table.find("id  status       type  pickup    dropoff   kg  arrival      deadline  robot  latest\n"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find(" 1  pending      T1    Pharmacy  ICU      5.0    0.5 s  400.0 s hard  -      -\n"), std::string::npos)
      << table;
  for (const char* latest : {"R1_2   awarded 3.0 s\n", "R1_2   picked up 9.0 s\n", "R1_2   delivered 120.0 s, penalty 0.0 s\n",
                             "-      hard deadline missed\n", "-      cancelled 5.6 s\n"})
    EXPECT_NE(table.find(latest), std::string::npos) << latest << "\n" << table;
}

TEST(hmrctl_tables, DetailsShowEveryFieldWithTimesInSeconds) {
  const json r = json::parse(R"({"id":1,"pickup":"Pharmacy","dropoff":"ICU","type":"T1","demand_kg":5.0,
    "arrival_time":0.495,"earliest_time":0.495,"deadline":400.0,"constraint":"hard","status":"in_progress",
    "robot":"R1_2","awarded_time":3.0,"picked_up_time":9.0,"delivered_time":null,"cancelled_time":null,
    "penalty_s":null,"reason":null,"submitted_by":"ward3-handheld","link":"/api/v1/requests/1"})");
  const std::string details = request_details(r);
  for (const char* line : {"request       1\n", "status        in_progress\n", "demand        5.0 kg\n",
                           "arrival       0.495 s\n", "deadline      400.000 s\n", "picked up     9.000 s\n",
                           "delivered     -\n", "submitted by  ward3-handheld\n"})
    EXPECT_NE(details.find(line), std::string::npos) << line << "\n" << details;
}

TEST(hmrctl_tables, WatchLineCountsByStatusAndNamesTheWatched) {
  WatchView view;
  view.health = json::parse(R"({"time_s": 12.34, "robots_alive": 8,
    "requests": {"total": 3, "pending": 1, "in_progress": 1, "completed": 0, "rejected": 0, "cancelled": 1}})");
  view.watched = {{{"id", 2}, {"status", "in_progress"}}, {{"id", 3}, {"status", "cancelled"}}};
  EXPECT_EQ(watch_line(view),
            "t 12.3 s  requests 3: pending 1  in_progress 1  completed 0  rejected 0  cancelled 1  robots alive 8"
            "  watched: 2 in_progress, 3 cancelled");
}

TEST(hmrctl_api, EachAnswerHasItsExitCode) {
  EXPECT_EQ(exit_code_for_status(200), kSuccess);
  EXPECT_EQ(exit_code_for_status(201), kSuccess);
  EXPECT_EQ(exit_code_for_status(400), kRefused);
  EXPECT_EQ(exit_code_for_status(404), kRefused);
  EXPECT_EQ(exit_code_for_status(409), kRefused);
  EXPECT_EQ(exit_code_for_status(401), kDenied);
  EXPECT_EQ(exit_code_for_status(403), kDenied);
  EXPECT_EQ(exit_code_for_status(503), kUnreachable);
}

TEST(hmrctl_api, AnErrorAnswerIsSaidWithEveryField) {
  EXPECT_EQ(describe_error_answer("POST", "/api/v1/requests", 400,
                                  R"({"error":"invalid request","fields":[
                                      {"field":"pickup","reason":"'Nowhere' is not a location of the map"},
                                      {"field":"demand_kg","reason":"must not be negative"}]})"),
            "POST /api/v1/requests: 400 invalid request\n"
            "  pickup: 'Nowhere' is not a location of the map\n"
            "  demand_kg: must not be negative");
  // A 409's reason is already in its error; a 403's is not.
  EXPECT_EQ(describe_error_answer("DELETE", "/api/v1/requests/3", 409,
                                  R"({"error":"request 3 cannot be cancelled: already cancelled","id":3,
                                      "reason":"already cancelled","status":"cancelled"})"),
            "DELETE /api/v1/requests/3: 409 request 3 cannot be cancelled: already cancelled");
  EXPECT_EQ(describe_error_answer("POST", "/api/v1/requests", 403,
                                  R"({"error":"forbidden","role":"viewer","reason":"a viewer token may not POST /api/v1/requests"})"),
            "POST /api/v1/requests: 403 forbidden: a viewer token may not POST /api/v1/requests");
  EXPECT_EQ(describe_error_answer("GET", "/x", 502, "Bad Gateway"), "GET /x: 502 Bad Gateway");
}

TEST(hmrctl_api, IdempotencyKeysAreNewEachTimeAndVisibleAscii) {
  const std::string a = new_idempotency_key(), b = new_idempotency_key();
  EXPECT_NE(a, b);
  EXPECT_LE(a.size(), 255u);
  for (const char c : a) EXPECT_TRUE(c > 32 && c < 127) << a;
}

}  // namespace
}  // namespace hmr::ctl
