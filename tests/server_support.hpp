// Shared by the request server tests: the shipped fleet and map, a fresh folder per test, a
// recording FleetLink (the test double at the fleet boundary) and a whole server stack on a port
// of its own.
#pragma once

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/server/access.hpp"
#include "hmr/server/fleet_link.hpp"
#include "hmr/server/http_server.hpp"
#include "hmr/server/request_service.hpp"
#include "hmr/server/request_store.hpp"
#include "shipped_data.hpp"
// After Eigen (via map.hpp): httplib.h pulls in <resolv.h>, whose `_res` macro breaks Eigen.
#include <httplib.h>

namespace hmr::server::test {

using nlohmann::json;

inline const Fleet& fleet() { return hmr::test::shipped_fleet(); }
inline const Map& map() { return hmr::test::shipped_map(); }

// A folder of its own under the system temp dir, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = "hmr-server-" + std::to_string(::getpid()) + "-";
    name += info ? std::string(info->test_suite_name()) + "." + info->name() : "x";
    static std::atomic<int> counter{0};
    name += "-" + std::to_string(counter++);
    path_ = std::filesystem::temp_directory_path() / name;
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Records what the server tells the fleet; the clock is set by the test.
class RecordingLink : public FleetLink {
 public:
  void publish_request(const ServiceRequest& r) override {
    const std::lock_guard lock(mutex_);
    published_.push_back(r);
  }
  void publish_cancel(RequestId id, Millis t) override {
    const std::lock_guard lock(mutex_);
    cancels_.emplace_back(id, t);
  }
  void retract(RequestId id) override {
    const std::lock_guard lock(mutex_);
    retracted_.push_back(id);
  }
  Millis now() const override { return time.load(); }

  std::vector<ServiceRequest> published() const {
    const std::lock_guard lock(mutex_);
    return published_;
  }
  std::vector<RequestId> published_ids() const {
    std::vector<RequestId> ids;
    for (const auto& r : published()) ids.push_back(r.id);
    return ids;
  }
  std::vector<std::pair<RequestId, Millis>> cancels() const {
    const std::lock_guard lock(mutex_);
    return cancels_;
  }
  std::vector<RequestId> retracted() const {
    const std::lock_guard lock(mutex_);
    return retracted_;
  }

  std::atomic<Millis> time{0};

 private:
  mutable std::mutex mutex_;
  std::vector<ServiceRequest> published_;
  std::vector<std::pair<RequestId, Millis>> cancels_;
  std::vector<RequestId> retracted_;
};

// A request every rule accepts at times before 400 s.
inline json good_request() {
  return {{"pickup", "Pharmacy"}, {"dropoff", "ICU"},       {"type", "T1"},
          {"demand_kg", 5},       {"deadline", 400},        {"constraint", "hard"}};
}

// Store, service and HTTP server on a free port of their own, stopped on destruction. Tokens are
// on, as in every deployment: the token file sits beside the database, and client() carries an
// operator's token unless given another (an empty one sends none).
struct Stack {
  Stack(const std::filesystem::path& db, FleetLink& link, ServiceOptions service_options = {},
        HttpOptions http_options = {})
      : store(db, fleet(), map().distances()),
        service(fleet(), map(), store, link, std::move(service_options)),
        tokens(db.parent_path() / (db.stem().string() + "-tokens.db")),
        operator_token(tokens.add(Role::operator_role, "test-operator").token) {
    http_options.port = 0;
    http_options.tokens = &tokens;
    http = std::make_unique<HttpServer>(service, http_options);
    port = http->start();
    EXPECT_TRUE(http->wait_until_ready(std::chrono::seconds(10)));
  }
  ~Stack() { http->stop(); }
  std::unique_ptr<httplib::Client> client() const { return client(operator_token); }
  std::unique_ptr<httplib::Client> client(const std::string& token) const {
    auto c = std::make_unique<httplib::Client>("127.0.0.1", port);
    if (!token.empty()) c->set_bearer_token_auth(token.c_str());
    c->set_keep_alive(true);
    // The client writes headers and body separately: with Nagle on, the body waits for the
    // server's delayed ACK, 40 ms a request (curl disables Nagle by default too).
    c->set_tcp_nodelay(true);
    c->set_read_timeout(10, 0);
    return c;
  }

  RequestStore store;
  RequestService service;
  TokenStore tokens;
  std::string operator_token;
  std::unique_ptr<HttpServer> http;
  int port = 0;
};

// POST /api/v1/requests with `body` as JSON.
inline httplib::Result post(httplib::Client& c, const json& body) {
  return c.Post("/api/v1/requests", body.dump(), "application/json");
}

inline json body_of(const httplib::Result& r) {
  if (!r) return json();
  return json::parse(r->body, nullptr, false);
}

}  // namespace hmr::server::test
