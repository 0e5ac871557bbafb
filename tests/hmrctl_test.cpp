// The real hmrctl executable against the real request_server (--standalone, bearer tokens on),
// as an operator and a script use it: what it prints, and its exit codes (hmrctl --help).
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process_harness.hpp"
#include "test_slot.hpp"

namespace {

using nlohmann::json;
namespace fs = std::filesystem;
using std::chrono::seconds;

struct Result {
  int exit_code = -1;
  std::string out, err;
};

// hmrctl run to its end. The environment's own HMR_SERVER and HMR_TOKEN are blanked, so the
// test's outcome does not depend on the shell it was started from.
Result run_hmrctl(const fs::path& dir, std::vector<std::string> args, std::vector<std::string> env = {}) {
  static std::atomic<int> runs{0};
  const std::string name = "hmrctl-" + std::to_string(runs++);
  args.insert(args.begin(), HMRCTL_EXE);
  env.insert(env.begin(), {"HMR_SERVER=", "HMR_TOKEN="});
  hmr::test::ChildProcess p(args, dir / (name + ".out"), env, dir / (name + ".err"));
  const auto code = p.wait(std::chrono::seconds(60));
  return {code.value_or(-1), p.log(), p.error_log()};
}

std::string show(const Result& r) { return "exit " + std::to_string(r.exit_code) + "\nstdout:\n" + r.out + "stderr:\n" + r.err; }

// A standalone server on this test's port with an operator's and a viewer's token, issued as
// docs/security.md says, in files as an operator keeps them.
class hmrctl : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = hmr::test::test_dir(std::string("hmrctl-") + info->name());
    for (const auto& [role, file] : {std::pair{"operator", &operator_token_}, std::pair{"viewer", &viewer_token_}}) {
      const std::string token = hmr::test::issue_token(REQUEST_SERVER_EXE, dir_ / "tokens.db", role,
                                                       std::string("test-") + role, dir_ / (std::string(role) + "-add.log"));
      ASSERT_FALSE(token.empty()) << role;
      *file = dir_ / (std::string(role) + ".token");
      std::ofstream(*file) << token << "\n";
    }
    port_ = hmr::test::test_slot().port(0);
    start_server("server.log");
  }
  // The server on this test's port and database, answering once this returns.
  void start_server(const std::string& log) {
    server_.emplace(std::vector<std::string>{REQUEST_SERVER_EXE, "--standalone", "--port", std::to_string(port_), "--db",
                                             (dir_ / "q.db").string(), "--tokens", (dir_ / "tokens.db").string()},
                    dir_ / log);
    ASSERT_TRUE(hmr::test::eventually([&] { return run({"health"}).exit_code == 0 || !server_->running(); },
                                      seconds(20), std::chrono::milliseconds(100)) &&
                server_->running())
        << server_->log();
  }
  void TearDown() override {
    if (!server_) return;
    server_->signal(SIGTERM);
    EXPECT_EQ(server_->wait(seconds(20)), 0) << server_->log();
  }

  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  // hmrctl against this server, as the operator unless the arguments name a token.
  Result run(std::vector<std::string> args, std::vector<std::string> env = {}) const {
    args.insert(args.end(), {"--server", url()});
    const bool names_token = std::find_if(args.begin(), args.end(), [](const std::string& a) {
                               return a == "--token" || a == "--token-file";
                             }) != args.end();
    if (!names_token && env.empty()) args.insert(args.end(), {"--token-file", operator_token_.string()});
    return run_hmrctl(dir_, args, env);
  }
  // Submits a good request; its id, or -1.
  long submit() const {
    const Result r = run({"submit", "--pickup", "Pharmacy", "--dropoff", "ICU", "--type", "T1", "--demand-kg", "5",
                       "--deadline-in", "400", "--constraint", "hard"});
    std::smatch m;
    if (r.exit_code != 0 || !std::regex_search(r.out, m, std::regex("submitted request (\\d+) \\(pending, arrived ")))
      return -1;
    return std::stol(m[1]);
  }

  fs::path dir_, operator_token_, viewer_token_;
  int port_ = 0;
  std::optional<hmr::test::ChildProcess> server_;
};

TEST_F(hmrctl, SubmitsThenShowsListsAndCancels) {
  const long id = submit();
  ASSERT_GT(id, 0);
  const std::string ids = std::to_string(id);

  const Result shown = run({"show", ids});
  ASSERT_EQ(shown.exit_code, 0) << show(shown);
  EXPECT_TRUE(std::regex_search(shown.out, std::regex("request +" + ids + "\n"))) << shown.out;
  EXPECT_TRUE(std::regex_search(shown.out, std::regex("status +pending\n"))) << shown.out;
  EXPECT_TRUE(std::regex_search(shown.out, std::regex("pickup +Pharmacy\n"))) << shown.out;
  EXPECT_TRUE(std::regex_search(shown.out, std::regex("submitted by +test-operator\n"))) << shown.out;
  // --deadline-in counts from the server's clock, which the arrival time is also read from.
  const Result raw = run({"show", ids, "--json"});
  ASSERT_EQ(raw.exit_code, 0) << show(raw);
  const json request = json::parse(raw.out);
  EXPECT_NEAR(request["deadline"].get<double>() - request["arrival_time"].get<double>(), 400, 1) << raw.out;

  const Result pending = run({"list", "--status", "pending", "--json"});
  ASSERT_EQ(pending.exit_code, 0) << show(pending);
  const json page = json::parse(pending.out);
  ASSERT_EQ(page["requests"].size(), 1u) << pending.out;
  EXPECT_EQ(page["requests"][0]["id"], id);
  EXPECT_EQ(page["total"], 1);
  const Result table = run({"list"});
  ASSERT_EQ(table.exit_code, 0) << show(table);
  EXPECT_TRUE(std::regex_search(table.out, std::regex("\n +" + ids + "  pending +T1 +Pharmacy +ICU +5.0 +[0-9.]+ s +[0-9.]+ s hard  -"))) << table.out;
  EXPECT_NE(table.out.find("1 of 1 requests, from offset 0"), std::string::npos) << table.out;

  const Result cancelled = run({"cancel", ids});
  ASSERT_EQ(cancelled.exit_code, 0) << show(cancelled);
  EXPECT_NE(cancelled.out.find("cancelled request " + ids + " at "), std::string::npos) << cancelled.out;
  EXPECT_TRUE(std::regex_search(run({"show", ids}).out, std::regex("status +cancelled\n")));
  EXPECT_EQ(json::parse(run({"list", "--status", "pending", "--json"}).out)["total"], 0);

  const Result again = run({"cancel", ids});
  EXPECT_EQ(again.exit_code, 1) << show(again);
  EXPECT_NE(again.err.find("409 request " + ids + " cannot be cancelled: already cancelled"), std::string::npos)
      << show(again);
}

TEST_F(hmrctl, ListAllPagesThroughEveryRequest) {
  for (int i = 0; i < 5; ++i) ASSERT_GT(submit(), 0);
  const Result all = run({"list", "--all", "--limit", "2", "--json"});
  ASSERT_EQ(all.exit_code, 0) << show(all);
  const json got = json::parse(all.out);
  ASSERT_EQ(got["requests"].size(), 5u) << all.out;
  for (int i = 0; i < 5; ++i) EXPECT_EQ(got["requests"][i]["id"], i + 1);
  const Result one_page = run({"list", "--limit", "2", "--offset", "1", "--json"});
  ASSERT_EQ(one_page.exit_code, 0) << show(one_page);
  EXPECT_EQ(json::parse(one_page.out)["requests"].size(), 2u);
  EXPECT_EQ(json::parse(one_page.out)["requests"][0]["id"], 2);
}

TEST_F(hmrctl, ABadFieldExitsOneAndNamesIt) {
  const Result r = run({"submit", "--pickup", "Nowhere", "--dropoff", "ICU", "--type", "T1", "--demand-kg", "5",
                     "--deadline", "400", "--constraint", "hard"});
  EXPECT_EQ(r.exit_code, 1) << show(r);
  EXPECT_NE(r.err.find("400 invalid request"), std::string::npos) << show(r);
  EXPECT_NE(r.err.find("  pickup: 'Nowhere' is not a location of the map"), std::string::npos) << show(r);
  // Fields left out are the server's to name, all at once.
  const Result bare = run({"submit", "--pickup", "Pharmacy"});
  EXPECT_EQ(bare.exit_code, 1) << show(bare);
  for (const char* field : {"dropoff", "type", "demand_kg", "deadline", "constraint"})
    EXPECT_NE(bare.err.find(std::string("  ") + field + ": is required"), std::string::npos) << field << "\n" << show(bare);
  EXPECT_EQ(json::parse(run({"list", "--json"}).out)["total"], 0) << "a refused request is not stored";
  const Result status = run({"list", "--status", "done"});
  EXPECT_EQ(status.exit_code, 1) << show(status);
  EXPECT_NE(status.err.find("status: 'done' is not one of"), std::string::npos) << show(status);
  const Result missing = run({"show", "42"});
  EXPECT_EQ(missing.exit_code, 1) << show(missing);
  EXPECT_NE(missing.err.find("404 no request 42"), std::string::npos) << show(missing);
}

TEST_F(hmrctl, ARefusedTokenExitsFour) {
  const Result wrong = run({"list", "--token", "hmr_1_0000000000000000000000000000000000000000000000000000000000000000"});
  EXPECT_EQ(wrong.exit_code, 4) << show(wrong);
  EXPECT_NE(wrong.err.find("401 authentication required"), std::string::npos) << show(wrong);
  const Result none = run({"list"}, {"HMR_TOKEN="});
  EXPECT_EQ(none.exit_code, 4) << show(none);

  const Result viewer_submit = run({"submit", "--pickup", "Pharmacy", "--dropoff", "ICU", "--type", "T1", "--demand-kg", "5",
                                 "--deadline", "400", "--constraint", "hard", "--token-file", viewer_token_.string()});
  EXPECT_EQ(viewer_submit.exit_code, 4) << show(viewer_submit);
  EXPECT_NE(viewer_submit.err.find("403 forbidden: a viewer token may not POST /api/v1/requests"), std::string::npos)
      << show(viewer_submit);
  // The viewer may read: the 4 was its role, not its token.
  const Result viewer_list = run({"list", "--token-file", viewer_token_.string()});
  EXPECT_EQ(viewer_list.exit_code, 0) << show(viewer_list);
  EXPECT_EQ(json::parse(run({"list", "--json"}).out)["total"], 0) << "the viewer's submit stored nothing";

  // $HMR_TOKEN, when no option names one.
  std::ifstream in(operator_token_);
  std::string token;
  std::getline(in, token);
  const Result by_env = run({"list"}, {"HMR_TOKEN=" + token});
  EXPECT_EQ(by_env.exit_code, 0) << show(by_env);
}

TEST_F(hmrctl, AnIdempotencyKeySentAgainGivesTheSameRequest) {
  const std::vector<std::string> args = {"submit", "--pickup", "Pharmacy", "--dropoff", "ICU", "--type", "T1",
                                         "--demand-kg", "5", "--deadline", "400", "--constraint", "soft",
                                         "--idempotency-key", "ward3-0001", "--json"};
  const Result first = run(args), second = run(args);
  ASSERT_EQ(first.exit_code, 0) << show(first);
  ASSERT_EQ(second.exit_code, 0) << show(second);
  EXPECT_EQ(json::parse(first.out)["id"], json::parse(second.out)["id"]);
  std::vector<std::string> table_args(args.begin(), args.end() - 1);
  const Result third = run(table_args);
  EXPECT_NE(third.out.find("request 1 was already submitted under Idempotency-Key ward3-0001"), std::string::npos)
      << show(third);
  EXPECT_EQ(json::parse(run({"list", "--json"}).out)["total"], 1);
}

TEST_F(hmrctl, SubmitsABodyFromAFile) {
  const fs::path body = dir_ / "request.json";
  std::ofstream(body) << R"({"pickup": "Pharmacy", "dropoff": "ICU", "type": "T1", "demand_kg": 5,
                            "earliest_time": 10, "deadline": 600, "constraint": "soft"})";
  const Result r = run({"submit", "--body", body.string()});
  ASSERT_EQ(r.exit_code, 0) << show(r);
  const json stored = json::parse(run({"show", "1", "--json"}).out);
  EXPECT_EQ(stored["earliest_time"], 10.0);
  EXPECT_EQ(stored["constraint"], "soft");
}

TEST_F(hmrctl, WatchUntilResolvedExitsWhenAnotherCallCancelsTheRequest) {
  const long id = submit();
  ASSERT_GT(id, 0);
  const std::string ids = std::to_string(id);
  hmr::test::ChildProcess watch({HMRCTL_EXE, "watch", "--until-resolved", ids, "--timeout", "60", "--interval", "0.1",
                                 "--server", url(), "--token-file", operator_token_.string()},
                                dir_ / "watch.out", {"HMR_SERVER=", "HMR_TOKEN="}, dir_ / "watch.err");
  // Not a terminal: a line per refresh, naming the watched request's status.
  ASSERT_TRUE(hmr::test::eventually(
      [&] { return watch.log().find("watched: " + ids + " pending\n") != std::string::npos || !watch.running(); },
      seconds(20)));
  ASSERT_TRUE(watch.running()) << "watch ended with its request pending\n" << watch.log() << watch.error_log();
  EXPECT_NE(watch.log().find("requests 1: pending 1  in_progress 0  completed 0  rejected 0  cancelled 0"),
            std::string::npos)
      << watch.log();
  ASSERT_EQ(run({"cancel", ids}).exit_code, 0);
  EXPECT_EQ(watch.wait(seconds(20)), 1) << "a cancelled request is a failure to a script\n" << watch.log() << watch.error_log();
  EXPECT_NE(watch.log().find("watched: " + ids + " cancelled\n"), std::string::npos) << watch.log();

  // Pending for good: --timeout ends it with 5.
  const long other = submit();
  ASSERT_GT(other, 0);
  const Result timed_out = run({"watch", "--until-resolved", std::to_string(other), "--timeout", "0.5", "--interval", "0.1"});
  EXPECT_EQ(timed_out.exit_code, 5) << show(timed_out);
  EXPECT_NE(timed_out.err.find("--timeout 0.5 s passed with requests unresolved: " + std::to_string(other) + " pending"),
            std::string::npos)
      << show(timed_out);
  // An id the server does not have is the server's refusal.
  EXPECT_EQ(run({"watch", "--until-resolved", ids + ",99", "--timeout", "5"}).exit_code, 1);
}

// A server restarting while watch waits: watch says so and keeps trying, and sees the outcome
// once the server is back.
TEST_F(hmrctl, WatchRidesOutAServerRestart) {
  const long id = submit();
  ASSERT_GT(id, 0);
  const std::string ids = std::to_string(id);
  hmr::test::ChildProcess watch({HMRCTL_EXE, "watch", "--until-resolved", ids, "--timeout", "60", "--interval", "0.1",
                                 "--server", url(), "--token-file", operator_token_.string()},
                                dir_ / "watch.out", {"HMR_SERVER=", "HMR_TOKEN="}, dir_ / "watch.err");
  ASSERT_TRUE(hmr::test::eventually([&] { return watch.log().find("watched: " + ids + " pending") != std::string::npos; },
                                    seconds(20)));
  server_->signal(SIGTERM);
  ASSERT_EQ(server_->wait(seconds(20)), 0) << server_->log();
  ASSERT_TRUE(hmr::test::eventually(
      [&] { return watch.error_log().find("no connection") != std::string::npos || !watch.running(); }, seconds(20)));
  ASSERT_TRUE(watch.running()) << "watch gave up while the server was away\n" << watch.log() << watch.error_log();
  EXPECT_NE(watch.error_log().find("(still trying)"), std::string::npos) << watch.error_log();
  start_server("server-restarted.log");
  ASSERT_EQ(run({"cancel", ids}).exit_code, 0);
  EXPECT_EQ(watch.wait(seconds(20)), 1) << watch.log() << watch.error_log();
  EXPECT_NE(watch.log().find("watched: " + ids + " cancelled\n"), std::string::npos) << watch.log();
}

TEST_F(hmrctl, HealthAndRobotsOfAStandaloneServer) {
  const Result health = run({"health"});
  ASSERT_EQ(health.exit_code, 0) << show(health);
  EXPECT_NE(health.out.find("server       " + url() + ": ok\n"), std::string::npos) << health.out;
  EXPECT_NE(health.out.find("requests     0: pending 0  in_progress 0"), std::string::npos) << health.out;
  const Result robots = run({"robots"});
  ASSERT_EQ(robots.exit_code, 0) << show(robots);
  EXPECT_NE(robots.out.find("no robot has reported"), std::string::npos) << robots.out;
  EXPECT_EQ(json::parse(run({"robots", "--json"}).out), json::object());
}

// Nothing listens on this slot's second port.
TEST(hmrctl_alone, NoServerListeningExitsThree) {
  const fs::path dir = hmr::test::test_dir("hmrctl-no-server");
  const std::string url = "http://127.0.0.1:" + std::to_string(hmr::test::test_slot().port(1));
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"health"}, {"list"}, {"submit", "--pickup", "Pharmacy"}, {"watch", "--until-resolved", "1", "--timeout", "5"}}) {
    std::vector<std::string> with_server = args;
    with_server.insert(with_server.end(), {"--server", url});
    const Result r = run_hmrctl(dir, with_server);
    EXPECT_EQ(r.exit_code, 3) << args[0] << "\n" << show(r);
    EXPECT_NE(r.err.find("no connection (is request_server running there?)"), std::string::npos) << show(r);
  }
}

TEST(hmrctl_alone, BadCommandLinesExitTwo) {
  const fs::path dir = hmr::test::test_dir("hmrctl-bad-usage");
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {},
           {"launch"},
           {"list", "--colour"},
           {"list", "--limit", "ten"},
           {"show"},
           {"show", "abc"},
           {"cancel", "1", "2"},
           {"submit", "--deadline", "10", "--deadline-in", "5"},
           {"submit", "--body", "x.json", "--pickup", "ICU"},
           {"submit", "--constraint", "firm"},
           {"submit", "--body", (dir / "missing.json").string()},
           {"list", "--server", "ftp://example.org"},
           {"list", "--token", "x", "--token-file", "y"},
           {"watch", "--timeout", "5"},
           {"watch", "--until-resolved", "1,x"},
       }) {
    const Result r = run_hmrctl(dir, args);
    EXPECT_EQ(r.exit_code, 2) << (args.empty() ? "(no arguments)" : args[0]) << "\n" << show(r);
    EXPECT_NE(r.err.find("hmrctl"), std::string::npos) << show(r);
  }
}

TEST(hmrctl_alone, HelpListsTheCommandsAndTheExitCodes) {
  const fs::path dir = hmr::test::test_dir("hmrctl-help");
  const Result overview = run_hmrctl(dir, {"--help"});
  EXPECT_EQ(overview.exit_code, 0);
  for (const char* word : {"submit", "list", "show ID", "cancel ID", "robots", "watch", "health", "--server URL",
                           "$HMR_SERVER", "$HMR_TOKEN", "--json", "Exit codes:"})
    EXPECT_NE(overview.out.find(word), std::string::npos) << word;
  for (int code = 0; code <= 5; ++code)
    EXPECT_NE(overview.out.find("\n  " + std::to_string(code) + "  "), std::string::npos) << code;
  const Result submit_help = run_hmrctl(dir, {"submit", "--help"});
  EXPECT_EQ(submit_help.exit_code, 0);
  for (const char* option : {"--pickup", "--dropoff", "--type", "--demand-kg", "--deadline ", "--deadline-in",
                             "--earliest-time", "--constraint hard|soft", "--body", "--idempotency-key", "--token-file"})
    EXPECT_NE(submit_help.out.find(option), std::string::npos) << option;
}

// HTTPS with the bench CA of deploy/tls: trusted with --ca-cert, refused (3) without it.
TEST(hmrctl_alone, TrustsAnHttpsServerThroughItsCa) {
  const fs::path dir = hmr::test::test_dir("hmrctl-https");
  hmr::test::ChildProcess make({MAKE_BENCH_CERTS, "--out", (dir / "tls").string(), "--dns", "localhost", "--ip", "127.0.0.1"},
                               dir / "make-certs.log");
  ASSERT_EQ(make.wait(seconds(60)), 0) << make.log();
  const int port = hmr::test::test_slot().port(2);
  hmr::test::ChildProcess server({REQUEST_SERVER_EXE, "--standalone", "--port", std::to_string(port), "--db",
                                  (dir / "q.db").string(), "--tokens", (dir / "tokens.db").string(), "--tls-cert",
                                  (dir / "tls" / "server.crt").string(), "--tls-key", (dir / "tls" / "server.key").string()},
                                 dir / "server.log");
  const std::string url = "https://127.0.0.1:" + std::to_string(port);
  const std::string ca = (dir / "tls" / "ca.crt").string();
  ASSERT_TRUE(hmr::test::eventually([&] { return run_hmrctl(dir, {"health", "--server", url, "--ca-cert", ca}).exit_code == 0; },
                                    seconds(20), std::chrono::milliseconds(100)))
      << server.log();
  const Result untrusted = run_hmrctl(dir, {"health", "--server", url});
  EXPECT_EQ(untrusted.exit_code, 3) << show(untrusted);
  EXPECT_NE(untrusted.err.find("did not verify"), std::string::npos) << show(untrusted);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(seconds(20)), 0) << server.log();
}

}  // namespace
