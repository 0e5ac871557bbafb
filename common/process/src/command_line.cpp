#include "hmr/process/command_line.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

namespace hmr {

CommandLine::CommandLine(std::string program, std::string summary)
    : program_(std::move(program)), summary_(std::move(summary)) {}

void CommandLine::add(Option option) { options_.push_back(std::move(option)); }

void CommandLine::option(std::string name, std::string value_name, std::string help, std::string& target) {
  add({std::move(name), std::move(value_name), std::move(help), target, true, [&target](const std::string& v) {
         target = v;
         return std::string();
       }});
}

namespace {
// A finite number, or the error text.
std::string parse_number(const std::string& v, double& value) {
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), value);
  if (ec != std::errc{} || end != v.data() + v.size() || !std::isfinite(value)) return "'" + v + "' is not a number";
  return {};
}
}  // namespace

void CommandLine::option(std::string name, std::string value_name, std::string help, double& target) {
  std::ostringstream shown;
  shown << target;
  add({std::move(name), std::move(value_name), std::move(help), shown.str(), true,
       [&target](const std::string& v) {
         double value = 0;
         std::string error = parse_number(v, value);
         if (error.empty()) target = value;
         return error;
       }});
}

void CommandLine::option(std::string name, std::string value_name, std::string help, std::optional<double>& target) {
  add({std::move(name), std::move(value_name), std::move(help), "", true, [&target](const std::string& v) {
         double value = 0;
         std::string error = parse_number(v, value);
         if (error.empty()) target = value;
         return error;
       }});
}

namespace {
template <typename Int>
std::function<std::string(const std::string&)> integer_setter(Int& target) {
  return [&target](const std::string& v) {
    Int value = 0;
    const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), value);
    if (ec != std::errc{} || end != v.data() + v.size()) return "'" + v + "' is not a whole number";
    target = value;
    return std::string();
  };
}
}  // namespace

void CommandLine::option(std::string name, std::string value_name, std::string help, std::uint64_t& target) {
  add({std::move(name), std::move(value_name), std::move(help), std::to_string(target), true, integer_setter(target)});
}

void CommandLine::choice(std::string name, std::vector<std::string> choices, std::string help, std::string& target) {
  std::string words;
  for (const auto& c : choices) words += (words.empty() ? "" : "|") + c;
  add({std::move(name), words, std::move(help), target, true, [&target, choices, words](const std::string& v) {
         for (const auto& c : choices)
           if (v == c) {
             target = v;
             return std::string();
           }
         return "'" + v + "' is not one of " + words;
       }});
}

void CommandLine::flag(std::string name, std::string help, bool& target) {
  add({std::move(name), "", std::move(help), "", false, [&target](const std::string&) {
         target = true;
         return std::string();
       }});
}

void CommandLine::positional(std::string value_name, std::string help, std::string& target, bool required) {
  positionals_.push_back({std::move(value_name), std::move(help), &target, required});
}

std::string CommandLine::usage() const {
  std::ostringstream out;
  out << "Usage: " << program_ << " [options]";
  for (const auto& p : positionals_) out << (p.required ? " " : " [") << p.value_name << (p.required ? "" : "]");
  out << "\n" << summary_ << "\n";
  if (!positionals_.empty()) {
    out << "\nArguments:\n";
    for (const auto& p : positionals_) out << "  " << p.value_name << "\n      " << p.help << "\n";
  }
  out << "\nOptions:\n";
  for (const auto& o : options_) {
    out << "  --" << o.name << (o.takes_value ? " " + o.value_name : "") << "\n      " << o.help;
    if (o.takes_value && !o.default_text.empty()) out << " (default: " << o.default_text << ")";
    out << "\n";
  }
  out << "  --help\n      Show this help and exit.\n";
  return out.str();
}

void CommandLine::usage_error(const std::string& problem) const {
  std::cerr << program_ << ": " << problem << "\nTry '" << program_ << " --help'.\n";
  std::exit(2);
}

void CommandLine::parse_or_exit(int argc, char** argv) const {
  std::size_t next_positional = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::cout << usage();
      std::exit(0);
    }
    if (arg.rfind("--", 0) == 0) {
      std::string name = arg.substr(2), value;
      bool inline_value = false;
      if (const auto eq = name.find('='); eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        inline_value = true;
      }
      const Option* match = nullptr;
      for (const auto& o : options_)
        if (o.name == name) match = &o;
      if (!match) usage_error("unknown option --" + name);
      if (match->takes_value && !inline_value) {
        if (i + 1 >= argc) usage_error("--" + name + " needs a value (" + match->value_name + ")");
        value = argv[++i];
      } else if (!match->takes_value && inline_value) {
        usage_error("--" + name + " takes no value");
      }
      if (const std::string error = match->set(value); !error.empty()) usage_error("--" + name + ": " + error);
      continue;
    }
    if (next_positional >= positionals_.size()) usage_error("unexpected argument '" + arg + "'");
    *positionals_[next_positional++].target = arg;
  }
  for (std::size_t p = next_positional; p < positionals_.size(); ++p)
    if (positionals_[p].required) usage_error("missing " + positionals_[p].value_name);
}

}  // namespace hmr
