#include "connection_pool.hpp"

#include <utility>

namespace hmr::server {

namespace {
thread_local bool serving_overflow = false;
}

bool ConnectionPool::overloaded() { return serving_overflow; }

ConnectionPool::ConnectionPool(std::size_t max_connections, std::size_t overflow_threads)
    : max_connections_(max_connections), overflow_threads_(overflow_threads) {
  for (std::size_t i = 0; i < overflow_threads; ++i) threads_.emplace_back([this] { serve(true); });
}

void ConnectionPool::enqueue(std::function<void()> connection) {
  {
    const std::lock_guard lock(mutex_);
    if (open_ < max_connections_) {
      ++open_;
      admitted_.push_back(std::move(connection));
      // More connections waiting than threads waiting for them: one more thread. Threads are
      // kept once made (idle ones sleep), at most max_connections of them.
      if (admitted_.size() > idle_ && threads_.size() - overflow_threads_ < max_connections_)
        threads_.emplace_back([this] { serve(false); });
    } else {
      overflow_.push_back(std::move(connection));
    }
  }
  work_.notify_all();
}

void ConnectionPool::serve(bool overflow) {
  serving_overflow = overflow;
  std::deque<std::function<void()>>& queue = overflow ? overflow_ : admitted_;
  while (true) {
    std::function<void()> connection;
    {
      std::unique_lock lock(mutex_);
      if (!overflow) ++idle_;
      work_.wait(lock, [&] { return stopping_ || !queue.empty(); });
      if (!overflow) --idle_;
      if (queue.empty()) return;  // stopping, and nothing left to serve
      connection = std::move(queue.front());
      queue.pop_front();
    }
    connection();
    if (!overflow) {
      const std::lock_guard lock(mutex_);
      --open_;
    }
  }
}

void ConnectionPool::shutdown() {
  std::vector<std::thread> threads;
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
    threads.swap(threads_);
  }
  work_.notify_all();
  for (std::thread& t : threads) t.join();
}

}  // namespace hmr::server
