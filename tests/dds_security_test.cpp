// DDS Security with the credentials deploy/dds-security/make-fleet-credentials.sh makes, over
// real Cyclone DDS with its security plugins, each identity a process of its own
// (dds_security_probe): authenticated participants talk; a participant without credentials can
// neither read the fleet's data nor have what it writes taken; permissions decide who may write
// what.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "hmr/dds/entities.hpp"
#include "hmr/dds/topics.hpp"
#include "hmr/fleet.hpp"
#include "process_harness.hpp"
#include "test_slot.hpp"

namespace hmr {
namespace {

using namespace std::chrono_literals;

// Every probe talks only within this machine: loopback, no multicast.
constexpr const char* kLoopbackOnly =
    "<General><Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>";

// Credentials of a fleet of one robot per class, made once by the deploy script.
const std::filesystem::path& credentials() {
  static const std::filesystem::path dir = [] {
    const auto d = std::filesystem::temp_directory_path() / ("hmr-dds-security-" + std::to_string(::getpid()));
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    Fleet fleet = Fleet::load(std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json");
    for (auto& c : fleet.classes) c.robot_count = 1;
    std::ofstream(d / "fleet.json") << fleet.to_json().dump(2) << "\n";
    test::ChildProcess make({MAKE_FLEET_CREDENTIALS, "--fleet", (d / "fleet.json").string(), "--out",
                             (d / "creds").string(), "--extra", "monitor"},
                            d / "make.log");
    EXPECT_EQ(make.wait(std::chrono::seconds(120)), 0) << make.log();
    return d / "creds";
  }();
  return dir;
}

// A probe process as NAME ("" for one without credentials), with the credentials in `dir`
// (default: the fleet's), its output in the credentials' folder.
std::unique_ptr<test::ChildProcess> probe(const std::string& name, std::vector<std::string> args,
                                          const std::filesystem::path& dir = credentials()) {
  static int count = 0;
  args.insert(args.begin(), {DDS_SECURITY_PROBE, std::to_string(test::test_slot().domain()),
                             name.empty() ? "-" : dir.string(), name.empty() ? "stranger" : name});
  const auto log = credentials().parent_path() / ("probe-" + std::to_string(count++) + "-" + (name.empty() ? "stranger" : name) + ".log");
  return std::make_unique<test::ChildProcess>(args, log,
                                              std::vector<std::string>{"CYCLONEDDS_URI=" + std::string(kLoopbackOnly)});
}

// Authenticated participants talk; one without credentials neither reads what they write nor
// has what it writes taken (its award is written first: were it taken, it would come first).
// Two without credentials may talk with each other, never with the fleet.
TEST(DdsSecurity, AuthenticatedParticipantsTalkAndOneWithoutCredentialsIsLeftOut) {
  auto server = probe("request_server", {"read-awards", "40"});
  auto eavesdropper = probe("", {"read-awards", "40"});
  ASSERT_TRUE(test::eventually([&] { return server->log().find("reading") != std::string::npos &&
                                            eavesdropper->log().find("reading") != std::string::npos; },
                               30s, 20ms)) << server->log() << eavesdropper->log();
  auto forger = probe("", {"write-award", "99", "5"});
  EXPECT_EQ(forger->wait(30s), 0) << forger->log();
  // Strangers may talk with each other (the forger's award reaches the eavesdropper), never with the fleet.
  auto robot = probe("R1_0", {"write-award", "1", "30"});
  EXPECT_EQ(robot->wait(60s), 0) << robot->log();
  EXPECT_NE(robot->log().find("matched 1"), std::string::npos) << "only the server, not the stranger: " << robot->log();
  ASSERT_TRUE(test::eventually([&] { return server->log().find("award 1\n") != std::string::npos; }, 30s, 20ms))
      << server->log();
  EXPECT_EQ(server->log().find("award 99"), std::string::npos) << "the stranger's award was taken";
  EXPECT_EQ(eavesdropper->log().find("award 1\n"), std::string::npos) << "the stranger read a secured award";
}

// Who may write what (the permissions the script signs): a robot the auction's messages and
// motion commands for its own body only; the server requests and cancellations; the world the
// clock and the bodies; a monitor nothing.
TEST(DdsSecurity, EachParticipantMayWriteOnlyWhatItsRoleWrites) {
  const auto check = [&](const std::string& name, const std::vector<std::string>& allowed,
                         const std::vector<std::string>& denied) {
    std::vector<std::string> args = {"writers"};
    args.insert(args.end(), allowed.begin(), allowed.end());
    args.insert(args.end(), denied.begin(), denied.end());
    auto p = probe(name, args);
    ASSERT_EQ(p->wait(60s), 0) << p->log();
    const std::string out = p->log();
    for (const auto& t : allowed) EXPECT_NE(out.find(t + " allowed"), std::string::npos) << name << ": " << out;
    for (const auto& t : denied) EXPECT_NE(out.find(t + " denied"), std::string::npos) << name << ": " << out;
  };
  check("R0_0", {"hmr/awards", "hmr/task_events", "hmr/bids@auctioneers/CL1/G0", "hmr/motion_commands@robot/R0_0"},
        {"hmr/motion_commands@robot/R1_0", "hmr/requests", "hmr/clock", "hmr/world_robots@robot/R0_0"});
  check("request_server", {"hmr/requests", "hmr/cancels"}, {"hmr/awards", "hmr/task_events", "hmr/clock"});
  check("sim_world", {"hmr/clock", "hmr/world_robots@robot/R0_0"},
        {"hmr/task_events", "hmr/awards", "hmr/motion_commands@robot/R0_0"});
  check("monitor", {}, {"hmr/awards", "hmr/requests", "hmr/clock"});
}

// One participant's six files flat in one folder, as systemd's LoadCredential= hands them over
// (deploy/systemd): they are its credentials, and its permissions hold as from the fleet's folder.
TEST(DdsSecurity, AParticipantsFilesFlatInOneFolderAreItsCredentials) {
  const auto flat = credentials().parent_path() / "flat-R0_0";
  std::filesystem::create_directories(flat);
  for (const char* shared : {"identity_ca.pem", "permissions_ca.pem", "governance.p7s"})
    std::filesystem::copy_file(credentials() / shared, flat / shared, std::filesystem::copy_options::overwrite_existing);
  for (const char* own : {"cert.pem", "key.pem", "permissions.p7s"})
    std::filesystem::copy_file(credentials() / "R0_0" / own, flat / own, std::filesystem::copy_options::overwrite_existing);
  const dds::SecurityFiles files = dds::SecurityFiles::of(flat, "R0_0");
  EXPECT_EQ(files.private_key, flat / "key.pem");
  EXPECT_EQ(files.governance, flat / "governance.p7s");
  auto p = probe("R0_0", {"writers", "hmr/awards", "hmr/requests"}, flat);
  ASSERT_EQ(p->wait(60s), 0) << p->log();
  EXPECT_NE(p->log().find("hmr/awards allowed"), std::string::npos) << p->log();
  EXPECT_NE(p->log().find("hmr/requests denied"), std::string::npos) << p->log();
}

// Made again on the same folder, the credentials keep every identity there and make those
// missing: a key is rotated by removing its participant's folder (docs/security.md).
TEST(DdsSecurity, CredentialsMadeAgainKeepTheIdentitiesThereAndMakeTheMissingOnes) {
  const auto read = [](const std::filesystem::path& f) {
    std::ifstream in(f);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string kept = read(credentials() / "R0_0" / "cert.pem");
  const std::string rotated = read(credentials() / "R1_0" / "cert.pem");
  std::filesystem::remove_all(credentials() / "R1_0");
  test::ChildProcess again({MAKE_FLEET_CREDENTIALS, "--fleet", (credentials().parent_path() / "fleet.json").string(), "--out",
                            credentials().string(), "--extra", "monitor"},
                           credentials().parent_path() / "make-again.log");
  ASSERT_EQ(again.wait(120s), 0) << again.log();
  EXPECT_EQ(read(credentials() / "R0_0" / "cert.pem"), kept);
  const std::string remade = read(credentials() / "R1_0" / "cert.pem");
  EXPECT_FALSE(remade.empty());
  EXPECT_NE(remade, rotated);
  auto p = probe("R1_0", {"writers", "hmr/awards"});
  ASSERT_EQ(p->wait(60s), 0) << p->log();
  EXPECT_NE(p->log().find("hmr/awards allowed"), std::string::npos) << p->log();
}

}  // namespace
}  // namespace hmr
