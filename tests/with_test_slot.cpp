// Runs a command on a test slot of its own (test_slot.hpp), for tests that CMake starts directly
// with add_test(): in the arguments, {domain} becomes the slot's DDS domain and {port} its first
// HTTP port. The command replaces this process and so keeps the slot's lock for its life.
//   with_test_slot COMMAND [ARGS...]     (COMMAND a path, or a name looked up in PATH)
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "test_slot.hpp"

namespace {

std::string replace_all(std::string text, const std::string& from, const std::string& to) {
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: with_test_slot COMMAND [ARGS...]   ({domain} and {port} in ARGS are replaced)\n");
    return 2;
  }
  try {
    const hmr::test::TestSlot& slot = hmr::test::test_slot();
    std::vector<std::string> args;
    for (int i = 1; i < argc; ++i)
      args.push_back(replace_all(replace_all(argv[i], "{domain}", std::to_string(slot.domain())), "{port}",
                                 std::to_string(slot.port())));
    std::vector<char*> exec_args;
    for (auto& a : args) exec_args.push_back(a.data());
    exec_args.push_back(nullptr);
    execvp(exec_args[0], exec_args.data());
    std::fprintf(stderr, "with_test_slot: cannot run %s: %s\n", args[0].c_str(), std::strerror(errno));
    return 127;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "with_test_slot: %s\n", e.what());
    return 1;
  }
}
