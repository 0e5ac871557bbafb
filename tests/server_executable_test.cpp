// The real request_server executable, as an operator runs it: options, exit codes, a request
// surviving SIGTERM and a restart on the same database.
#include <signal.h>
#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <set>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process_harness.hpp"
#include "test_slot.hpp"
#include "server_support.hpp"  // before httplib.h: see there
#include <httplib.h>

namespace hmr::server {
namespace {

using nlohmann::json;
using test::TempDir;

// The server executable without DDS (--standalone): these tests are about HTTP and the
// database, and must not meet the fleets of tests running beside them. Its token file is
// tokens.db beside the output unless the arguments name one.
class Process : public hmr::test::ChildProcess {
 public:
  Process(std::vector<std::string> args, const std::filesystem::path& output)
      : ChildProcess(with_exe(std::move(args), output), output) {}
  std::string output() const { return log(); }

 private:
  static std::vector<std::string> with_exe(std::vector<std::string> args, const std::filesystem::path& output) {
    if (std::find(args.begin(), args.end(), "--tokens") == args.end())
      args.insert(args.end(), {"--tokens", (output.parent_path() / "tokens.db").string()});
    args.insert(args.begin(), REQUEST_SERVER_EXE);
    args.push_back("--standalone");
    return args;
  }
};

// `request_server token ...` on `tokens`, run to its end: its exit code and output.
struct TokenCommand {
  int exit_code = -1;
  std::string output;
};
TokenCommand token_command(const std::filesystem::path& tokens, std::vector<std::string> args) {
  args.insert(args.begin(), {REQUEST_SERVER_EXE, "token"});
  args.insert(args.begin() + 3, {"--tokens", tokens.string()});
  const auto log = tokens.parent_path() / "token-command.log";
  hmr::test::ChildProcess p(args, log);
  const int exit_code = p.wait(std::chrono::seconds(20)).value_or(-1);
  return {exit_code, p.log()};
}

// Polls until /healthz answers and the server has logged its start line, which it writes just
// after it starts serving (or until the process exits, or the deadline passes).
bool wait_healthy(Process& p, int port, std::chrono::seconds timeout = std::chrono::seconds(20)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  httplib::Client c("127.0.0.1", port);
  c.set_connection_timeout(0, 200000);
  while (std::chrono::steady_clock::now() < deadline) {
    if (const auto r = c.Get("/healthz");
        r && r->status == 200 && p.output().find("listening on") != std::string::npos)
      return true;
    if (p.wait(std::chrono::milliseconds(0))) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// The tests that need a known port (a restart on the same one, a clash on it) take it from the
// process's test slot; the others ask for any free port (--port 0).
TEST(ServerExecutable, KeepsARequestAcrossSigtermAndRestart) {
  TempDir dir;
  const int port = hmr::test::test_slot().port(0);
  const std::vector<std::string> args = {"--port", std::to_string(port), "--db", (dir / "q.db").string(),
                                         "--trace", (dir / "t.jsonl").string()};
  const std::string token =
      hmr::test::issue_token(REQUEST_SERVER_EXE, dir / "tokens.db", "device", "ward3-handheld", dir / "add.log");
  ASSERT_FALSE(token.empty());
  std::string link;
  {
    Process server(args, dir / "run1.log");
    ASSERT_TRUE(wait_healthy(server, port)) << server.output();
    httplib::Client c("127.0.0.1", port);
    c.set_bearer_token_auth(token.c_str());
    const auto r = c.Post("/api/v1/requests", test::good_request().dump(), "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 201) << r->body;
    link = r->get_header_value("Location");
    EXPECT_EQ(link, "/api/v1/requests/1");
    const auto g = c.Get(link.c_str());
    ASSERT_TRUE(g);
    EXPECT_EQ(json::parse(g->body)["status"], "pending");
    server.signal(SIGTERM);
    EXPECT_EQ(server.wait(std::chrono::seconds(20)), 0) << server.output();
    EXPECT_NE(server.output().find("stopping on SIGTERM"), std::string::npos) << server.output();
  }
  Process server(args, dir / "run2.log");
  ASSERT_TRUE(wait_healthy(server, port)) << server.output();
  EXPECT_NE(server.output().find("1 unresolved re-published"), std::string::npos) << server.output();
  httplib::Client c("127.0.0.1", port);
  c.set_bearer_token_auth(token.c_str());
  const auto g = c.Get(link.c_str());
  ASSERT_TRUE(g);
  EXPECT_EQ(g->status, 200);
  EXPECT_EQ(json::parse(g->body)["pickup"], "Pharmacy");
  const auto again = c.Post("/api/v1/requests", test::good_request().dump(), "application/json");
  ASSERT_TRUE(again);
  EXPECT_EQ(json::parse(again->body)["id"], 2);
  // Simulation time continued from where the first run stopped.
  EXPECT_GE(json::parse(again->body)["arrival_time"].get<double>(), json::parse(g->body)["arrival_time"].get<double>());
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(std::chrono::seconds(20)), 0) << server.output();
  std::ifstream trace(dir / "t.jsonl");
  int lines = 0;
  for (std::string line; std::getline(trace, line);) ++lines;
  EXPECT_EQ(lines, 2);  // received 1, received 2
}

TEST(ServerExecutable, HelpListsEveryOption) {
  TempDir dir;
  Process p({"--help"}, dir / "out.log");
  EXPECT_EQ(p.wait(std::chrono::seconds(20)), 0);
  const std::string out = p.output();
  for (const char* option : {"--port", "--bind", "--db", "--tokens", "--no-auth", "--fleet", "--map", "--trace",
                             "--max-connections", "--max-in-flight", "--domain", "--standalone"})
    EXPECT_NE(out.find(option), std::string::npos) << option;
}

TEST(ServerExecutable, MisuseExitsTwo) {
  TempDir dir;
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"--port", "http"}, {"--port", "70000"}, {"--max-connections", "0"}, {"--max-in-flight", "0"}, {"--colour"},
           {"--no-auth", "--bind", "0.0.0.0"}}) {
    Process p(args, dir / "out.log");
    EXPECT_EQ(p.wait(std::chrono::seconds(20)), 2) << args[0] << ": " << p.output();
    EXPECT_NE(p.output().find("request_server"), std::string::npos);
  }
}

TEST(ServerExecutable, BadFilesExitOneWithTheReason) {
  TempDir dir;
  {
    std::ofstream(dir / "junk.db") << "not a database, only text, but long enough to look like a file header......\n";
  }
  struct Case {
    std::vector<std::string> args;
    std::string says;
  };
  const std::vector<Case> cases = {
      {{"--fleet", (dir / "missing.json").string()}, "cannot be opened"},
      {{"--map", (dir / "missing.map").string()}, "missing.map"},
      {{"--db", (dir / "no" / "such" / "dir.db").string()}, "cannot open database"},
      {{"--db", (dir / "junk.db").string()}, "not a database"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = c.args;
    if (c.args[0] != "--db") args.insert(args.end(), {"--db", (dir / "q.db").string()});
    args.insert(args.end(), {"--port", "0"});
    Process p(args, dir / "out.log");
    EXPECT_EQ(p.wait(std::chrono::seconds(20)), 1) << c.args[1] << ": " << p.output();
    EXPECT_NE(p.output().find(c.says), std::string::npos) << p.output();
  }
}

TEST(ServerExecutable, ASecondServerOnTheSameDatabaseIsRefused) {
  TempDir dir;
  const int port = hmr::test::test_slot().port(1);
  Process first({"--port", std::to_string(port), "--db", (dir / "q.db").string()}, dir / "first.log");
  ASSERT_TRUE(wait_healthy(first, port)) << first.output();
  Process second({"--port", "0", "--db", (dir / "q.db").string()}, dir / "second.log");
  EXPECT_EQ(second.wait(std::chrono::seconds(20)), 1);
  EXPECT_NE(second.output().find("in use by another process"), std::string::npos) << second.output();
  // And a second one on the same port, with a database of its own.
  Process third({"--port", std::to_string(port), "--db", (dir / "other.db").string()}, dir / "third.log");
  EXPECT_EQ(third.wait(std::chrono::seconds(20)), 1);
  EXPECT_NE(third.output().find("cannot listen on 127.0.0.1:" + std::to_string(port)), std::string::npos)
      << third.output();
  first.signal(SIGTERM);
  EXPECT_EQ(first.wait(std::chrono::seconds(20)), 0) << first.output();
}

// The port a server started with --port 0 printed in its start line; 0 if it did not within 20 s.
int started_port(Process& server) {
  int port = 0;
  hmr::test::eventually(
      [&] {
        const std::string out = server.output();
        const auto at = out.find("listening on http");
        if (at == std::string::npos) return false;
        const auto host = out.find("://", at) + 3;
        port = std::stoi(out.substr(out.find(':', host) + 1));  // "http(s)://127.0.0.1:<port> (db ..."
        return true;
      },
      std::chrono::seconds(20), std::chrono::milliseconds(10));
  return port;
}

// The token command as an operator uses it against a running server: a token works from the
// request after `add`, is listed without its secret, and is refused from the request after `revoke`.
TEST(ServerExecutable, TokensIssuedAndRevokedByTheCommandCountFromTheNextRequest) {
  TempDir dir;
  Process server({"--port", "0", "--db", (dir / "q.db").string()}, dir / "server.log");
  const int port = started_port(server);
  ASSERT_GT(port, 0) << server.output();
  EXPECT_NE(server.output().find("no live token"), std::string::npos) << "a server nobody can use says so";
  httplib::Client c("127.0.0.1", port);
  EXPECT_EQ(c.Get("/api/v1/requests")->status, 401);

  const auto add = token_command(dir / "tokens.db", {"add", "--role", "operator", "--name", "night-shift"});
  EXPECT_EQ(add.exit_code, 0) << add.output;
  EXPECT_NE(add.output.find("shown only now"), std::string::npos) << add.output;
  const std::string token = add.output.substr(add.output.find("hmr_"), 4 + 2 + 64);  // hmr_<id 1>_<secret>
  ASSERT_EQ(token.rfind("hmr_1_", 0), 0u) << add.output;
  c.set_bearer_token_auth(token.c_str());
  EXPECT_EQ(c.Get("/api/v1/requests")->status, 200);

  const auto list = token_command(dir / "tokens.db", {"list"});
  EXPECT_EQ(list.exit_code, 0);
  EXPECT_NE(list.output.find("night-shift"), std::string::npos) << list.output;
  EXPECT_EQ(list.output.find(token.substr(6)), std::string::npos) << "the list shows no secret";

  EXPECT_EQ(token_command(dir / "tokens.db", {"revoke", "night-shift"}).exit_code, 0);
  EXPECT_EQ(c.Get("/api/v1/requests")->status, 401);
  EXPECT_EQ(token_command(dir / "tokens.db", {"revoke", "night-shift"}).exit_code, 1) << "nothing left to revoke";
  EXPECT_EQ(token_command(dir / "tokens.db", {"add", "--role", "root", "--name", "x"}).exit_code, 2);
  EXPECT_EQ(token_command(dir / "tokens.db", {"add", "--role", "viewer"}).exit_code, 2) << "no --name";
  EXPECT_EQ(token_command(dir / "tokens.db", {"remove"}).exit_code, 2);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(std::chrono::seconds(20)), 0) << server.output();
}

// HTTPS with the bench CA the deploy script makes: a client that trusts the CA gets in with its
// token; one that does not, or that speaks plain HTTP, gets nothing. Plain HTTP is served only on
// loopback, and a key that is not the certificate's stops the start.
TEST(ServerExecutable, ServesHttpsWithTheBenchCertificateAndPlainHttpOnlyOnLoopback) {
  TempDir dir;
  hmr::test::ChildProcess make({MAKE_BENCH_CERTS, "--out", (dir / "tls").string(), "--dns", "localhost", "--ip", "127.0.0.1"},
                               dir / "make-certs.log");
  ASSERT_EQ(make.wait(std::chrono::seconds(60)), 0) << make.log();
  const auto tls = dir / "tls";
  const std::string token = hmr::test::issue_token(REQUEST_SERVER_EXE, dir / "tokens.db", "device", "ward3", dir / "add.log");
  ASSERT_FALSE(token.empty());

  Process server({"--port", "0", "--db", (dir / "q.db").string(), "--tls-cert", (tls / "server.crt").string(),
                  "--tls-key", (tls / "server.key").string()},
                 dir / "server.log");
  const int port = started_port(server);
  ASSERT_GT(port, 0) << server.output();
  EXPECT_NE(server.output().find("listening on https://"), std::string::npos) << server.output();

  // By address, as the certificate names it: "localhost" may resolve to ::1 first, where nothing listens.
  httplib::SSLClient trusting("127.0.0.1", port);
  trusting.set_ca_cert_path((tls / "ca.crt").c_str());
  trusting.enable_server_certificate_verification(true);
  trusting.set_bearer_token_auth(token.c_str());
  const auto posted = trusting.Post("/api/v1/requests", test::good_request().dump(), "application/json");
  ASSERT_TRUE(posted) << httplib::to_string(posted.error());
  EXPECT_EQ(posted->status, 201) << posted->body;

  httplib::SSLClient stranger("127.0.0.1", port);  // the system's CAs only: the bench CA is not among them
  stranger.enable_server_certificate_verification(true);
  const auto refused = stranger.Get("/healthz");
  EXPECT_FALSE(refused) << "a client that does not trust the bench CA was answered";
  if (!refused) {
    EXPECT_EQ(refused.error(), httplib::Error::SSLServerVerification);
  }
  httplib::Client plain("127.0.0.1", port);
  plain.set_read_timeout(5, 0);
  EXPECT_FALSE(plain.Get("/healthz")) << "plain HTTP answered on the HTTPS port";
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(std::chrono::seconds(20)), 0) << server.output();

  Process open({"--bind", "0.0.0.0", "--port", "0", "--db", (dir / "q2.db").string()}, dir / "open.log");
  EXPECT_EQ(open.wait(std::chrono::seconds(20)), 2) << open.output();
  EXPECT_NE(open.output().find("only on a loopback --bind"), std::string::npos) << open.output();
  Process mismatched({"--port", "0", "--db", (dir / "q3.db").string(), "--tls-cert", (tls / "server.crt").string(),
                      "--tls-key", (tls / "ca.key").string()},
                     dir / "mismatched.log");
  EXPECT_EQ(mismatched.wait(std::chrono::seconds(20)), 1) << mismatched.output();
  EXPECT_NE(mismatched.output().find("cannot load the TLS key"), std::string::npos) << mismatched.output();
}

// A server on a port of its own with a device token: the fault tests' set-up.
struct RunningServer {
  RunningServer(const TempDir& dir, const std::string& name)
      : token(hmr::test::issue_token(REQUEST_SERVER_EXE, dir / "tokens.db", "device", "ward3", dir / (name + "-add.log"))),
        process({"--port", "0", "--db", (dir / "q.db").string()}, dir / (name + ".log")),
        port(started_port(process)) {}
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port);
    c.set_bearer_token_auth(token.c_str());
    c.set_read_timeout(30, 0);
    return c;
  }
  std::string token;
  Process process;
  int port;
};

// While another process holds the queue's write lock (a backup, a stuck tool: the database
// cannot be written), a POST is answered 503 with Retry-After, never a 201, and nothing is
// stored; once the lock is gone the server takes requests again, with the next id.
TEST(ServerFaults, WhileTheQueueCannotBeWrittenAPostIs503AndNothingIsStored) {
  TempDir dir;
  RunningServer server(dir, "server");
  ASSERT_GT(server.port, 0) << server.process.output();
  auto c = server.client();
  ASSERT_EQ(c.Post("/api/v1/requests", test::good_request().dump(), "application/json")->status, 201);

  sqlite3* lock = nullptr;
  ASSERT_EQ(sqlite3_open((dir / "q.db").c_str(), &lock), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(lock, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
  const auto refused = c.Post("/api/v1/requests", test::good_request().dump(), "application/json");
  ASSERT_TRUE(refused) << httplib::to_string(refused.error());
  EXPECT_EQ(refused->status, 503) << refused->body;
  EXPECT_EQ(refused->get_header_value("Retry-After"), "1");
  EXPECT_EQ(json::parse(refused->body)["error"], "request queue unavailable");
  EXPECT_NE(server.process.output().find("request queue unavailable on POST"), std::string::npos)
      << server.process.output();
  sqlite3_exec(lock, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(lock);

  const auto again = c.Post("/api/v1/requests", test::good_request().dump(), "application/json");
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 201) << again->body;
  EXPECT_EQ(json::parse(again->body)["id"], 2) << "the refused POST used up no id";
  const auto list = c.Get("/api/v1/requests");
  EXPECT_EQ(json::parse(list->body)["total"], 2);
  server.process.signal(SIGTERM);
  EXPECT_EQ(server.process.wait(std::chrono::seconds(20)), 0) << server.process.output();
}

// SIGTERM while eight devices post as fast as they can: the server stops cleanly, and every
// request it answered 201 is in the database, whole, after a restart.
TEST(ServerFaults, SigtermUnderLoadKeepsEveryRequestAnswered201) {
  TempDir dir;
  std::set<RequestId> acknowledged;
  {
    RunningServer server(dir, "server");
    ASSERT_GT(server.port, 0) << server.process.output();
    std::mutex mutex;
    std::atomic<bool> stop{false};
    std::atomic<int> answered{0};
    std::vector<std::thread> devices;
    for (int d = 0; d < 8; ++d)
      devices.emplace_back([&] {
        auto c = server.client();
        while (!stop) {
          const auto r = c.Post("/api/v1/requests", test::good_request().dump(), "application/json");
          if (!r) return;  // the server is gone
          if (r->status != 201) continue;
          const std::lock_guard lock(mutex);
          acknowledged.insert(json::parse(r->body)["id"].get<RequestId>());
          ++answered;
        }
      });
    ASSERT_TRUE(hmr::test::eventually([&] { return answered.load() >= 200; }, std::chrono::seconds(60),
                                      std::chrono::milliseconds(5)));
    server.process.signal(SIGTERM);
    EXPECT_EQ(server.process.wait(std::chrono::seconds(20)), 0) << server.process.output();
    stop = true;
    for (auto& t : devices) t.join();
  }
  ASSERT_GE(acknowledged.size(), 200u);
  RunningServer restarted(dir, "restarted");
  ASSERT_GT(restarted.port, 0) << restarted.process.output();
  auto c = restarted.client();
  std::set<RequestId> stored;
  for (std::int64_t offset = 0;; offset += 1000) {
    const json page = json::parse(c.Get(("/api/v1/requests?limit=1000&offset=" + std::to_string(offset)).c_str())->body);
    for (const auto& r : page["requests"]) {
      stored.insert(r["id"].get<RequestId>());
      EXPECT_EQ(r["pickup"], "Pharmacy");
    }
    if (page["requests"].size() < 1000) break;
  }
  for (const RequestId id : acknowledged) EXPECT_TRUE(stored.count(id)) << "request " << id << " was answered 201 and lost";
  std::printf("[ figures  ] %zu requests answered 201 before SIGTERM, %zu stored\n", acknowledged.size(), stored.size());
}

}  // namespace
}  // namespace hmr::server
