// Starting the real executables from tests: each child in its own process group with its output
// in a log file, stopped (SIGTERM, then SIGKILL) when the handle goes, so a failing test leaves
// nothing running. Plus polling with a deadline, which tests use instead of sleeping.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace hmr::test {

#ifdef HMR_BIN_DIR
inline std::filesystem::path bin_dir() { return HMR_BIN_DIR; }
#endif

class ChildProcess {
 public:
  // stdout and stderr go to `log`, or stderr to `error_log` when one is given (a test that
  // tells a program's output from its complaints).
  ChildProcess(std::vector<std::string> argv, std::filesystem::path log, std::vector<std::string> env = {},
               std::filesystem::path error_log = {})
      : log_(std::move(log)), error_log_(std::move(error_log)) {
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork: " + std::string(std::strerror(errno)));
    if (pid_ == 0) {
      setpgid(0, 0);
      const int fd = open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) {
        dup2(fd, STDOUT_FILENO);
        dup2(fd, STDERR_FILENO);
        close(fd);
      }
      if (!error_log_.empty()) {
        const int error_fd = open(error_log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (error_fd >= 0) {
          dup2(error_fd, STDERR_FILENO);
          close(error_fd);
        }
      }
      for (const auto& kv : env) putenv(const_cast<char*>(kv.c_str()));
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
    setpgid(pid_, pid_);
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess() { stop(); }

  pid_t pid() const { return pid_; }
  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      exit_status_ = status;
      pid_ = -1;
      return false;
    }
    return true;
  }
  void signal(int sig) const {
    if (pid_ > 0) kill(pid_, sig);
  }
  // The exit code (-signal if a signal ended it), or nothing if still running after `timeout`.
  std::optional<int> wait(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (running()) {
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return WIFEXITED(exit_status_) ? WEXITSTATUS(exit_status_) : -WTERMSIG(exit_status_);
  }
  // SIGTERM, then SIGKILL if it has not exited within `grace`. Returns the wait status.
  int stop(std::chrono::milliseconds grace = std::chrono::milliseconds(5000)) {
    if (pid_ <= 0) return exit_status_;
    kill(-pid_, SIGTERM);
    const auto deadline = std::chrono::steady_clock::now() + grace;
    while (running() && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (pid_ > 0) {
      kill(-pid_, SIGKILL);
      waitpid(pid_, &exit_status_, 0);
      pid_ = -1;
    }
    return exit_status_;
  }
  void kill_hard() {
    if (pid_ <= 0) return;
    kill(-pid_, SIGKILL);
    waitpid(pid_, &exit_status_, 0);
    pid_ = -1;
  }
  std::string log() const { return read(log_); }
  std::string error_log() const { return read(error_log_); }

 private:
  static std::string read(const std::filesystem::path& file) {
    std::ifstream in(file);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  std::filesystem::path log_, error_log_;
  pid_t pid_ = -1;
  int exit_status_ = 0;
};

// Polls `done` until it holds or `timeout` passes; true if it held.
inline bool eventually(const std::function<bool()>& done, std::chrono::milliseconds timeout,
                       std::chrono::milliseconds every = std::chrono::milliseconds(50)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (done()) return true;
    std::this_thread::sleep_for(every);
  }
  return done();
}

// `request_server token add` on `tokens`, as an operator issues one: the token it printed on
// stdout, or "" (then `log` says why).
inline std::string issue_token(const std::filesystem::path& request_server_exe, const std::filesystem::path& tokens,
                               const std::string& role, const std::string& name, const std::filesystem::path& log) {
  ChildProcess add({request_server_exe.string(), "token", "add", "--tokens", tokens.string(), "--role", role, "--name", name},
                   log);
  if (add.wait(std::chrono::seconds(20)) != 0) return {};
  const std::string out = add.log();  // stderr's note and stdout's token, in either order
  const auto at = out.find("hmr_");
  if (at == std::string::npos) return {};
  return out.substr(at, out.find('\n', at) - at);
}

#ifdef HMR_TEST_RUN_DIR
// A fresh folder for one test's logs and files, under the build tree's testing area.
inline std::filesystem::path test_dir(const std::string& name) {
  const auto dir = std::filesystem::path(HMR_TEST_RUN_DIR) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}
#endif

}  // namespace hmr::test
