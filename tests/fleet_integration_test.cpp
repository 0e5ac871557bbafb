// The whole fleet as users run it: sim_world, request_server and one robot_agent process per
// robot, over real Cyclone DDS (this test's own domain) and real HTTP (its own port).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <map>
#include <memory>
#include <set>

#include "hmr/fleet.hpp"
#include "process_harness.hpp"

// After Eigen-free headers only: httplib pulls in <resolv.h> (see experiments/hmr_load.cpp).
#include <httplib.h>

namespace hmr {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

// A fleet of `per_class` robots of each of the paper's classes, written for this test.
std::filesystem::path small_fleet(const std::filesystem::path& dir, int per_class) {
  Fleet fleet = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  for (auto& c : fleet.classes) c.robot_count = per_class;
  const auto path = dir / "fleet.json";
  std::ofstream(path) << fleet.to_json().dump(2);
  return path;
}

class RunningFleet {
 public:
  RunningFleet(const std::string& name, int domain, int port, int per_class, double rtf) : port_(port) {
    dir_ = test::test_dir(name);
    fleet_file_ = small_fleet(dir_, per_class);
    const std::string dom = std::to_string(domain);
    // Loopback only, so the test meets no other fleet on this machine.
    env_ = {"CYCLONEDDS_URI=file://" + std::string(HMR_DATA_DIR) + "/cyclonedds/unicast.xml"};
    const auto bin = test::bin_dir();
    world_ = std::make_unique<test::ChildProcess>(
        std::vector<std::string>{(bin / "sim_world").string(), "--fleet", fleet_file_.string(), "--domain", dom,
                                 "--rtf", std::to_string(rtf)},
        dir_ / "sim_world.log", env_);
    server_ = std::make_unique<test::ChildProcess>(
        std::vector<std::string>{(bin / "request_server").string(), "--fleet", fleet_file_.string(), "--domain", dom,
                                 "--port", std::to_string(port), "--db", (dir_ / "requests.db").string(), "--trace",
                                 (dir_ / "trace.jsonl").string()},
        dir_ / "request_server.log", env_);
    const Fleet fleet = Fleet::load(fleet_file_);
    for (const RobotId& id : fleet.robots())
      agents_.push_back(std::make_unique<test::ChildProcess>(
          std::vector<std::string>{(bin / "robot_agent").string(), "--robot", id.str(), "--fleet", fleet_file_.string(),
                                   "--domain", dom},
          dir_ / (id.str() + ".log"), env_));
    robots_ = fleet.robot_count();
  }

  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_tcp_nodelay(true);
    c.set_keep_alive(true);
    return c;
  }
  // Every robot reports (so the fleet has discovered itself) within the deadline.
  bool up(std::chrono::milliseconds timeout) {
    auto http = client();
    return test::eventually(
        [&] {
          const auto r = http.Get("/api/v1/robots");
          if (!r || r->status != 200) return false;
          std::size_t alive = 0;
          const json robots = json::parse(r->body);
          for (const auto& [id, state] : robots.items()) alive += state.value("alive", false);
          return alive == robots_;
        },
        timeout, 200ms);
  }
  json get(const std::string& path) {
    auto http = client();
    const auto r = http.Get(path);
    return r && r->status == 200 ? json::parse(r->body) : json();
  }
  std::vector<json> trace() const {
    std::vector<json> lines;
    std::ifstream in(dir_ / "trace.jsonl");
    for (std::string line; std::getline(in, line);) lines.push_back(json::parse(line));
    return lines;
  }
  std::string logs() const {
    std::string all = "--- sim_world\n" + world_->log() + "--- request_server\n" + server_->log();
    for (const auto& a : agents_) all += "--- agent\n" + a->log();
    return all;
  }

 private:
  int port_;
  std::filesystem::path dir_, fleet_file_;
  std::vector<std::string> env_;
  std::unique_ptr<test::ChildProcess> world_, server_;
  std::vector<std::unique_ptr<test::ChildProcess>> agents_;
  std::size_t robots_ = 0;
};

TEST(FleetIntegration, ASmallFleetServesScriptedRequestsEndToEnd) {
  RunningFleet fleet("small_fleet", 51, 18951, 2, 20.0);
  ASSERT_TRUE(fleet.up(90s)) << fleet.logs();
  auto http = fleet.client();
  const double now = fleet.get("/healthz").value("time_s", 0.0);
  // Loose deadlines: every one of these can be done; the last cannot (a hard deadline that has
  // already all but passed).
  const std::vector<json> script = {
      {{"pickup", "Pharmacy"}, {"dropoff", "GeneralWard2"}, {"type", "T1"}, {"demand_kg", 5}},
      {{"pickup", "Lab"}, {"dropoff", "Emergency"}, {"type", "T2"}, {"demand_kg", 3}},  // CL0 only
      {{"pickup", "Store"}, {"dropoff", "ICU"}, {"type", "T6"}, {"demand_kg", 40}},
      {{"pickup", "Reception"}, {"dropoff", "Radiology"}, {"type", "T4"}, {"demand_kg", 20}},
      {{"pickup", "Kitchen"}, {"dropoff", "GeneralWard3"}, {"type", "T7"}, {"demand_kg", 10}},
      {{"pickup", "WaitingRoom"}, {"dropoff", "OperationTheatre"}, {"type", "T3"}, {"demand_kg", 2}},
  };
  std::vector<std::int64_t> ids;
  for (json body : script) {
    body["deadline"] = now + 3000;
    body["constraint"] = ids.size() % 2 ? "hard" : "soft";
    const auto r = http.Post("/api/v1/requests", body.dump(), "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 201) << r->body;
    ids.push_back(json::parse(r->body)["id"]);
  }
  json impossible = {{"pickup", "Emergency"}, {"dropoff", "GeneralWard3"}, {"type", "T1"}, {"demand_kg", 1},
                     {"deadline", now + 2}, {"constraint", "hard"}};
  const auto r = http.Post("/api/v1/requests", impossible.dump(), "application/json");
  ASSERT_TRUE(r && r->status == 201);
  const std::int64_t rejected_id = json::parse(r->body)["id"];

  auto status = [&](std::int64_t id) { return fleet.get("/api/v1/requests/" + std::to_string(id)).value("status", ""); };
  const bool resolved = test::eventually(
      [&] {
        for (auto id : ids)
          if (status(id) != "completed") return false;
        return status(rejected_id) == "rejected";
      },
      180s, 500ms);
  ASSERT_TRUE(resolved) << fleet.logs();

  const Fleet classes = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const json req = fleet.get("/api/v1/requests/" + std::to_string(ids[i]));
    const auto robot = RobotId::parse(req["robot"].get<std::string>());
    ASSERT_TRUE(robot);
    EXPECT_TRUE(classes.robot_class(robot->cls).serves(*classes.find_type(script[i]["type"].get<std::string>())))
        << "request " << ids[i] << " went to " << robot->str();
    EXPECT_LE(req["picked_up_time"].get<double>(), req["delivered_time"].get<double>());
    if (req["constraint"] == "hard") {
      EXPECT_EQ(req["penalty_s"].get<double>(), 0.0);
    }
  }
  EXPECT_EQ(fleet.get("/api/v1/requests/" + std::to_string(rejected_id))["reason"], "hard deadline missed");

  // The trace: every request received, awarded once (or rejected), picked up, delivered, in order.
  std::map<std::int64_t, std::vector<std::string>> events;
  for (const json& line : fleet.trace())
    if (line["request"].is_number()) events[line["request"]].push_back(line["event"]);
  for (auto id : ids)
    EXPECT_EQ(events[id], (std::vector<std::string>{"received", "awarded", "picked_up", "delivered"})) << id;
  EXPECT_EQ(events[rejected_id], (std::vector<std::string>{"received", "rejected"}));
}

}  // namespace
}  // namespace hmr
