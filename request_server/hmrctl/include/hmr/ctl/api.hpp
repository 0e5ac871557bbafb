// hmrctl's side of the request server's HTTP API (docs/http_api.md): one call per endpoint it
// uses, each returning the answer's JSON on success and throwing a Failure otherwise, which
// carries the exit code the command ends with and the message for stderr.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace httplib {
class Client;
}

namespace hmr::ctl {

// hmrctl's exit codes (hmrctl --help, docs/operations.md).
enum ExitCode : int {
  kSuccess = 0,
  kRefused = 1,      // the server answered 4xx for the request (or a watched request failed)
  kBadUsage = 2,     // bad command line: hmr::CommandLine's own code
  kUnreachable = 3,  // no connection, no answer in time, TLS failure, or a 5xx
  kDenied = 4,       // 401 or 403: the token is missing, unknown, revoked, or its role may not
  kTimedOut = 5,     // watch --until-resolved: --timeout passed first
};

class Failure : public std::runtime_error {
 public:
  Failure(ExitCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

// The exit code for an answer's HTTP status: 0 for 2xx.
ExitCode exit_code_for_status(int status);

// What to print for an error answer: "METHOD PATH: STATUS error", the reason when it adds to
// the error, then a line "  field: reason" for each of `fields`; `body` need not be JSON.
std::string describe_error_answer(const std::string& method, const std::string& path, int status,
                                  const std::string& body);

struct ServerOptions {
  std::string url;      // http:// or https://host[:port]
  std::string token;    // bearer token, empty for none
  std::string ca_cert;  // PEM file of the CA an https server's certificate is checked against
};

class Api {
 public:
  // Throws Failure(kBadUsage) for a URL that is not http(s)://host[:port].
  explicit Api(const ServerOptions& options);
  ~Api();
  Api(const Api&) = delete;
  Api& operator=(const Api&) = delete;

  const std::string& url() const { return url_; }
  nlohmann::json get(const std::string& path);
  // POSTs `body` under `idempotency_key`; a POST whose answer was lost or that got a 503 is sent
  // again under the same key, so the server hands back the request it already took, if it did.
  // `replayed` tells whether the server answered with a request it had before.
  nlohmann::json post_request(const nlohmann::json& body, const std::string& idempotency_key, bool& replayed);
  nlohmann::json del(const std::string& path);

 private:
  std::string url_;
  std::unique_ptr<httplib::Client> http_;
};

// A key of 1 to 255 visible ASCII characters, unique enough for one operator's submissions.
std::string new_idempotency_key();

}  // namespace hmr::ctl
