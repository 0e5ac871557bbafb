// The command-line parser every hmr executable uses: `--name value` options and flags, a
// generated --help, and a clear message with exit code 2 on misuse.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace hmr {

class CommandLine {
 public:
  CommandLine(std::string program, std::string summary);

  // Each target keeps its current value as the default shown by --help.
  void option(std::string name, std::string value_name, std::string help, std::string& target);
  void option(std::string name, std::string value_name, std::string help, double& target);
  void option(std::string name, std::string value_name, std::string help, std::uint64_t& target);
  // A number with no default: empty unless given (e.g. a field sent only when asked for).
  void option(std::string name, std::string value_name, std::string help, std::optional<double>& target);
  // One of the listed words.
  void choice(std::string name, std::vector<std::string> choices, std::string help, std::string& target);
  void flag(std::string name, std::string help, bool& target);
  // Bare words after the options, e.g. a file; `required` ones must be present.
  void positional(std::string value_name, std::string help, std::string& target, bool required);

  // Prints usage and exits 0 on --help; prints the problem and exits 2 on misuse.
  void parse_or_exit(int argc, char** argv) const;
  std::string usage() const;
  // A misuse the parser cannot see (a number out of range, options that exclude each other),
  // said as the parser says its own: "<program>: <problem>", a pointer to --help, exit 2.
  [[noreturn]] void usage_error(const std::string& problem) const;

 private:
  struct Option {
    std::string name, value_name, help, default_text;
    bool takes_value = true;
    std::function<std::string(const std::string&)> set;  // returns an error, empty when fine
  };
  struct Positional {
    std::string value_name, help;
    std::string* target;
    bool required;
  };
  void add(Option option);

  std::string program_, summary_;
  std::vector<Option> options_;
  std::vector<Positional> positionals_;
};

}  // namespace hmr
