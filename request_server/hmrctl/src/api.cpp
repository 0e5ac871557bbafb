#include "hmr/ctl/api.hpp"

#include <chrono>
#include <cstdio>
#include <random>
#include <thread>

#include <httplib.h>

namespace hmr::ctl {

using nlohmann::json;

ExitCode exit_code_for_status(int status) {
  if (status >= 200 && status < 300) return kSuccess;
  if (status == 401 || status == 403) return kDenied;
  if (status >= 400 && status < 500) return kRefused;
  return kUnreachable;  // 5xx, or anything a request server never answers
}

std::string describe_error_answer(const std::string& method, const std::string& path, int status,
                                  const std::string& body) {
  std::string text = method + " " + path + ": " + std::to_string(status);
  const json answer = json::parse(body, nullptr, false);
  if (!answer.is_object() || !answer.contains("error")) return text + (body.empty() ? "" : " " + body);
  const std::string error = answer["error"].is_string() ? answer["error"].get<std::string>() : answer["error"].dump();
  text += " " + error;
  // A 403's reason says what the role may not do; a 409's is already inside its error.
  if (const auto reason = answer.find("reason"); reason != answer.end() && reason->is_string() &&
                                                 error.find(reason->get<std::string>()) == std::string::npos)
    text += ": " + reason->get<std::string>();
  if (const auto fields = answer.find("fields"); fields != answer.end() && fields->is_array())
    for (const json& f : *fields)
      text += "\n  " + f.value("field", std::string("?")) + ": " + f.value("reason", std::string("?"));
  if (status == 401)
    text += "\n  (give a token with --token-file FILE, $HMR_TOKEN or --token; `request_server token add` issues one)";
  return text;
}

namespace {

// What a failed exchange means to someone at the keyboard.
std::string describe_transport_error(httplib::Error error) {
  switch (error) {
    case httplib::Error::Connection: return "no connection (is request_server running there?)";
    case httplib::Error::ConnectionTimeout: return "the connection timed out";
    case httplib::Error::Read: return "no answer (the connection closed or the read timed out)";
    case httplib::Error::Write: return "the request could not be sent";
    case httplib::Error::SSLConnection: return "the TLS handshake failed (an https:// server?)";
    case httplib::Error::SSLLoadingCerts: return "cannot load the CA certificates (--ca-cert)";
    case httplib::Error::SSLServerVerification:
      return "its TLS certificate did not verify (--ca-cert names the CA that signed it)";
    default: return httplib::to_string(error);
  }
}

json parse_answer(const std::string& method, const std::string& path, const httplib::Result& res) {
  if (const ExitCode code = exit_code_for_status(res->status); code != kSuccess)
    throw Failure(code, describe_error_answer(method, path, res->status, res->body));
  json body = json::parse(res->body, nullptr, false);
  if (body.is_discarded())
    throw Failure(kUnreachable, method + " " + path + ": " + std::to_string(res->status) + " with a body that is not JSON");
  return body;
}

}  // namespace

Api::Api(const ServerOptions& options) : url_(options.url) {
  const bool https = url_.rfind("https://", 0) == 0;
  if (!https && url_.rfind("http://", 0) != 0)
    throw Failure(kBadUsage, "--server " + url_ + " is not an http:// or https:// URL");
  http_ = std::make_unique<httplib::Client>(url_);
  if (!http_->is_valid()) throw Failure(kBadUsage, "--server " + url_ + " is not an http:// or https:// URL");
  if (!options.ca_cert.empty()) http_->set_ca_cert_path(options.ca_cert.c_str());
  http_->enable_server_certificate_verification(true);
  if (!options.token.empty()) http_->set_bearer_token_auth(options.token.c_str());
  http_->set_tcp_nodelay(true);  // docs/http_api.md, "Concurrency": else 40 ms per request
  http_->set_keep_alive(true);   // watch asks every second
  http_->set_connection_timeout(5);
  http_->set_read_timeout(10);
}

Api::~Api() = default;

json Api::get(const std::string& path) {
  const auto res = http_->Get(path.c_str());
  if (!res) throw Failure(kUnreachable, "GET " + url_ + path + ": " + describe_transport_error(res.error()));
  return parse_answer("GET", path, res);
}

json Api::del(const std::string& path) {
  const auto res = http_->Delete(path.c_str());
  if (!res) throw Failure(kUnreachable, "DELETE " + url_ + path + ": " + describe_transport_error(res.error()));
  return parse_answer("DELETE", path, res);
}

json Api::post_request(const json& body, const std::string& idempotency_key, bool& replayed) {
  const std::string path = "/api/v1/requests";
  const std::string text = body.dump();
  constexpr int kAttempts = 3;
  for (int attempt = 1;; ++attempt) {
    const auto res = http_->Post(path.c_str(), {{"Idempotency-Key", idempotency_key}}, text, "application/json");
    // Refused connections sent nothing: only an answer lost on the way, or a 503, is worth another try.
    const bool lost = !res && (res.error() == httplib::Error::Read || res.error() == httplib::Error::Write);
    if (attempt < kAttempts && (lost || (res && res->status == 503))) {
      std::fprintf(stderr, "hmrctl: POST %s %s; sending it again under Idempotency-Key %s\n", path.c_str(),
                   res ? "answered 503" : describe_transport_error(res.error()).c_str(), idempotency_key.c_str());
      std::this_thread::sleep_for(std::chrono::milliseconds(500 * attempt));
      continue;
    }
    if (!res) throw Failure(kUnreachable, "POST " + url_ + path + ": " + describe_transport_error(res.error()));
    replayed = res->get_header_value("Idempotent-Replayed") == "true";
    return parse_answer("POST", path, res);
  }
}

std::string new_idempotency_key() {
  std::random_device entropy;
  std::uniform_int_distribution<unsigned> hex_digit(0, 15);
  std::string key = "hmrctl-";
  for (int i = 0; i < 24; ++i) key += "0123456789abcdef"[hex_digit(entropy)];
  return key;
}

}  // namespace hmr::ctl
