// promtool (Debian's prometheus package) accepts a live scrape of /metrics: the exposition is
// valid Prometheus text, with no lint remarks. Starts promtool, so an integration test.
#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "server_metrics_day.hpp"

namespace hmr::server {
namespace {

using test::RecordingLink;
using test::Stack;
using test::TempDir;

TEST(MetricsPromtool, PromtoolAcceptsALiveScrape) {
  TempDir dir;
  RecordingLink link;
  Stack stack(dir / "q.db", link);
  auto client = stack.client();
  test::make_a_day(stack, link, *client);
  const auto r = client->Get("/metrics");
  ASSERT_TRUE(r && r->status == 200);
  const auto file = dir / "scrape.txt";
  std::ofstream(file) << r->body;
  // promtool comes from Debian's prometheus package (deploy/install-deps.sh): missing, it fails
  // here rather than passing unchecked.
  const std::string command = "promtool check metrics < " + file.string() + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string said;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe)) said += buffer;
  const int status = ::pclose(pipe);
  EXPECT_EQ(status, 0) << command << ":\n" << said;
  EXPECT_EQ(said, "") << "promtool has remarks";
}

}  // namespace
}  // namespace hmr::server
