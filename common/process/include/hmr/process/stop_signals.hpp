// Clean shutdown on SIGINT/SIGTERM for the fleet's processes. The signals are blocked in every
// thread and taken by one thread that waits for them, because what a process does to stop
// (trigger a DDS guard condition, stop an HTTP server) takes locks and is not async-signal-safe.
#pragma once

#include <functional>

namespace hmr {

// Call first in main, before any thread starts, so that every thread inherits the mask.
void block_stop_signals();
// From then on: waits on a detached thread of its own for SIGINT or SIGTERM, then calls
// `on_stop` with the signal's name ("SIGINT" or "SIGTERM") once, on that thread.
void on_stop_signal(std::function<void(const char* signal)> on_stop);

}  // namespace hmr
