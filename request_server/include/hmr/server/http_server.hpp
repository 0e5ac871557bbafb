// The versioned HTTP API of docs/http_api.md over cpp-httplib, in front of a RequestService.
//
// Every connection is served by a thread of its own, up to max_connections (an idle one costs a
// sleeping thread, not a place in line); past that bound, and past max_in_flight requests being
// handled at once, the server answers 503 with Retry-After. Idle and half-sent connections end
// at keep_alive_timeout and read_timeout. Defaults and why: docs/http_api.md, "Concurrency".
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "hmr/server/access.hpp"
#include "hmr/server/metrics.hpp"
#include "hmr/server/request_service.hpp"

namespace httplib {
class Server;
struct Request;
struct Response;
}

namespace hmr::server {

struct HttpOptions {
  std::string bind = "127.0.0.1";
  int port = 8080;                              // 0: any free port (read it back with port())
  std::size_t max_connections = 512;            // open connections served; past them 503 and close
  std::size_t max_in_flight = 64;               // requests handled at once; past them 503
  std::size_t keep_alive_max_count = 1000;      // requests per connection before it is closed
  std::chrono::seconds keep_alive_timeout{5};   // idle time before a kept-alive connection is closed
  std::chrono::seconds read_timeout{5};         // a client stalling mid-request
  std::size_t max_body_bytes = 64 * 1024;       // larger bodies get 413
  std::function<void(const std::string&)> log;  // errors (5xx), optional
  // Bearer tokens every endpoint but /healthz asks for (401 without, 403 for a role that may
  // not). nullptr serves everyone as an operator: request_server allows that only on loopback.
  const TokenStore* tokens = nullptr;
  // HTTPS when both are set: the server's certificate chain and its private key, PEM files
  // (deploy/tls/make-bench-certs.sh makes a bench CA and one). TLS 1.2 at least.
  std::string tls_cert, tls_key;
  // The dashboard's static files (request_server/web), served at / without a token: the page
  // asks for one and sends it with its API calls. Empty: no dashboard.
  std::filesystem::path web_root;
  std::size_t max_event_streams = 64;  // open /api/v1/events; past them 503
  std::chrono::milliseconds event_interval{500};  // default tick of an event stream
};

class HttpError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class HttpServer {
 public:
  // Throws HttpError when the TLS certificate or key cannot be loaded or do not match.
  HttpServer(RequestService& service, HttpOptions options);
  ~HttpServer();  // stops and joins
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  bool tls() const { return !options_.tls_cert.empty(); }

  // Binds and listens (connections queue from here on), then accepts on a background thread.
  // Throws HttpError when the address cannot be bound. Returns the port.
  int start();
  // True once the accept loop runs; false if it did not within `timeout`.
  bool wait_until_ready(std::chrono::milliseconds timeout) const;
  // The accept loop still runs (it ends with stop(), or when accepting fails for good).
  bool accepting() const;
  // Stops accepting, lets requests in flight finish, joins. Idempotent.
  void stop();
  int port() const { return port_; }
  // Requests being handled now (for tests and the operator's view).
  std::size_t in_flight() const { return in_flight_.load(); }
  std::size_t event_streams() const { return event_streams_.load(); }

 private:
  void install_routes();
  // GET /api/v1/events: the Server-Sent Events loop of one client, on its connection's thread.
  void stream_events(const std::optional<std::string>& scope, const httplib::Request& req, httplib::Response& res);

  RequestService& service_;
  HttpOptions options_;
  std::atomic<std::size_t> in_flight_{0};
  std::atomic<std::size_t> event_streams_{0};
  std::atomic<bool> stopping_{false};  // event streams end at their next tick
  HttpMetrics http_metrics_;
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
  int port_ = 0;
  int listen_fd_ = -1;
};

}  // namespace hmr::server
