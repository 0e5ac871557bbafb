#include "hmr/process/stop_signals.hpp"

#include <pthread.h>
#include <signal.h>

#include <thread>

namespace hmr {

namespace {
sigset_t stop_set() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}
}  // namespace

void block_stop_signals() {
  const sigset_t set = stop_set();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

void on_stop_signal(std::function<void(const char*)> on_stop) {
  std::thread([on_stop = std::move(on_stop)] {
    const sigset_t set = stop_set();
    int signal = 0;
    sigwait(&set, &signal);
    on_stop(signal == SIGTERM ? "SIGTERM" : "SIGINT");
  }).detach();  // lives as long as the process; nothing waits for it
}

}  // namespace hmr
