// The real request_server executable, as an operator runs it: options, exit codes, a request
// surviving SIGTERM and a restart on the same database.
#include <signal.h>

#include <chrono>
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
// database, and must not meet the fleets of tests running beside them.
class Process : public hmr::test::ChildProcess {
 public:
  Process(std::vector<std::string> args, const std::filesystem::path& output)
      : ChildProcess(with_exe(std::move(args)), output) {}
  std::string output() const { return log(); }

 private:
  static std::vector<std::string> with_exe(std::vector<std::string> args) {
    args.insert(args.begin(), REQUEST_SERVER_EXE);
    args.push_back("--standalone");
    return args;
  }
};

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
  std::string link;
  {
    Process server(args, dir / "run1.log");
    ASSERT_TRUE(wait_healthy(server, port)) << server.output();
    httplib::Client c("127.0.0.1", port);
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
  for (const char* option : {"--port", "--bind", "--db", "--fleet", "--map", "--trace", "--http-threads", "--domain",
                             "--standalone"})
    EXPECT_NE(out.find(option), std::string::npos) << option;
}

TEST(ServerExecutable, MisuseExitsTwo) {
  TempDir dir;
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"--port", "http"}, {"--port", "70000"}, {"--http-threads", "0"}, {"--colour"}}) {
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

}  // namespace
}  // namespace hmr::server
