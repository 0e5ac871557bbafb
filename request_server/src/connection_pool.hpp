// cpp-httplib's task queue for the request server: one thread per connection, up to a bound.
//
// cpp-httplib serves a connection on one queue thread for as long as it is kept alive, idle or
// not, so with its fixed pool a few hundred idle connections hold every thread and a valid POST
// waits behind them for their keep-alive timeouts (20 s with 300 idle connections and 64
// threads). Here every accepted connection gets a thread of its own at once, up to
// `max_connections`: an idle one costs a sleeping thread, not a place in line. Past the bound
// a connection is served by one of a few overflow threads that answer its request 503 with
// Retry-After and close it (HttpServer asks overloaded()). Idle and half-sent connections end
// at the keep-alive and read timeouts, which free their threads.
#pragma once

#include <httplib.h>

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace hmr::server {

class ConnectionPool : public httplib::TaskQueue {
 public:
  ConnectionPool(std::size_t max_connections, std::size_t overflow_threads);
  ~ConnectionPool() override { shutdown(); }
  ConnectionPool(const ConnectionPool&) = delete;
  ConnectionPool& operator=(const ConnectionPool&) = delete;

  // Called by the accept loop with one accepted connection's whole service.
  void enqueue(std::function<void()> connection) override;
  // Lets every connection finish, then joins. Idempotent.
  void shutdown() override;

  // True on a thread serving a connection accepted past the bound.
  static bool overloaded();

 private:
  void serve(bool overflow);

  const std::size_t max_connections_, overflow_threads_;
  std::mutex mutex_;
  std::condition_variable work_;
  std::deque<std::function<void()>> admitted_, overflow_;
  std::size_t open_ = 0;  // admitted connections queued or being served
  std::size_t idle_ = 0;  // admitted-path threads waiting for a connection
  std::vector<std::thread> threads_;
  bool stopping_ = false;
};

}  // namespace hmr::server
