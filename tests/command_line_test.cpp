#include "hmr/process/command_line.hpp"

#include <gtest/gtest.h>

#include <optional>
#include <vector>

namespace hmr {
namespace {

// argv as the C runtime gives it, built from words.
struct Args {
  explicit Args(std::vector<std::string> words) : words_(std::move(words)) {
    for (auto& w : words_) pointers_.push_back(w.data());
  }
  int argc() const { return static_cast<int>(pointers_.size()); }
  char** argv() { return pointers_.data(); }

 private:
  std::vector<std::string> words_;
  std::vector<char*> pointers_;
};

struct Parsed {
  std::string name = "default", file;
  double ratio = 0.5;
  std::uint64_t count = 3;
  std::string mode = "fast";
  bool verbose = false;
};

CommandLine make(Parsed& p) {
  CommandLine cli("tool", "Does things.");
  cli.option("name", "NAME", "A name", p.name);
  cli.option("ratio", "X", "A ratio", p.ratio);
  cli.option("count", "N", "A count", p.count);
  cli.choice("mode", {"fast", "slow"}, "A mode", p.mode);
  cli.flag("verbose", "Talk more", p.verbose);
  cli.positional("FILE", "A file", p.file, false);
  return cli;
}

TEST(CommandLine, ParsesEveryKindAndKeepsDefaults) {
  Parsed p;
  Args args({"tool", "--name", "x", "--ratio=0.25", "--mode", "slow", "--verbose", "in.json"});
  make(p).parse_or_exit(args.argc(), args.argv());
  EXPECT_EQ(p.name, "x");
  EXPECT_DOUBLE_EQ(p.ratio, 0.25);
  EXPECT_EQ(p.count, 3u);
  EXPECT_EQ(p.mode, "slow");
  EXPECT_TRUE(p.verbose);
  EXPECT_EQ(p.file, "in.json");
}

TEST(CommandLine, UsageShowsDefaults) {
  Parsed p;
  const std::string usage = make(p).usage();
  EXPECT_NE(usage.find("--count N"), std::string::npos);
  EXPECT_NE(usage.find("(default: 3)"), std::string::npos);
  EXPECT_NE(usage.find("fast|slow"), std::string::npos);
}

// An optional number stays empty unless given, shows no default, and is checked as a number.
TEST(CommandLine, AnOptionalNumberIsSetOnlyWhenGiven) {
  std::optional<double> deadline, earliest;
  CommandLine cli("tool", "Does things.");
  cli.option("deadline", "S", "A deadline", deadline);
  cli.option("earliest", "S", "An earliest time", earliest);
  Args args({"tool", "--deadline", "-2.5"});
  cli.parse_or_exit(args.argc(), args.argv());
  EXPECT_EQ(deadline, -2.5);
  EXPECT_FALSE(earliest);
  EXPECT_NE(cli.usage().find("--earliest S\n      An earliest time\n"), std::string::npos) << cli.usage();
  Args bad({"tool", "--earliest", "soon"});
  EXPECT_EXIT(cli.parse_or_exit(bad.argc(), bad.argv()), ::testing::ExitedWithCode(2), "--earliest: 'soon' is not a number");
}

TEST(CommandLineDeathTest, MisuseExitsWithTwoAndSaysWhy) {
  auto run = [](std::vector<std::string> words) {
    Parsed p;
    Args args(std::move(words));
    make(p).parse_or_exit(args.argc(), args.argv());
  };
  EXPECT_EXIT(run({"tool", "--bogus"}), ::testing::ExitedWithCode(2), "unknown option --bogus");
  EXPECT_EXIT(run({"tool", "--count", "-1"}), ::testing::ExitedWithCode(2), "not a whole number");
  EXPECT_EXIT(run({"tool", "--ratio", "abc"}), ::testing::ExitedWithCode(2), "not a number");
  EXPECT_EXIT(run({"tool", "--mode", "medium"}), ::testing::ExitedWithCode(2), "not one of fast\\|slow");
  EXPECT_EXIT(run({"tool", "--name"}), ::testing::ExitedWithCode(2), "needs a value");
  EXPECT_EXIT(run({"tool", "a", "b"}), ::testing::ExitedWithCode(2), "unexpected argument 'b'");
  EXPECT_EXIT(run({"tool", "--help"}), ::testing::ExitedWithCode(0), "");
}

TEST(CommandLineDeathTest, AMisuseFoundAfterParsingIsSaidTheSameWay) {
  Parsed p;
  const CommandLine cli = make(p);
  EXPECT_EXIT(cli.usage_error("--count must be even"), ::testing::ExitedWithCode(2),
              "^tool: --count must be even\nTry 'tool --help'.\n$");
}

}  // namespace
}  // namespace hmr
