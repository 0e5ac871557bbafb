#include "hmr/server/http_server.hpp"

#include <httplib.h>
#include <openssl/err.h>
#include <openssl/ssl.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <utility>
#include <vector>

#include "connection_pool.hpp"
#include "event_stream.hpp"
#include "openapi.hpp"
#include "hmr/validation.hpp"

namespace hmr::server {

using nlohmann::json;

namespace {

// Who is calling: the token's credential, or none when the server runs without authentication
// (--no-auth, loopback only), where every caller may do everything.
struct Caller {
  std::optional<Credential> credential;
  // A device sees only the requests submitted under its name; others see every request.
  std::optional<std::string> scope() const {
    if (credential && credential->role == Role::device) return credential->name;
    return std::nullopt;
  }
  std::optional<std::string> name() const {
    if (credential) return credential->name;
    return std::nullopt;
  }
  // Whether this caller may see or cancel a request submitted under `submitter`.
  bool owns(const StoredRequest& r) const { return !scope() || r.submitted_by == scope(); }
};

using Handler = std::function<void(const Caller&, const httplib::Request&, httplib::Response&)>;

void reply(httplib::Response& res, int status, const json& body) {
  res.status = status;
  // Replace, not throw: an error message may quote a client's bytes that are not UTF-8.
  res.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace), "application/json");
}

json field_errors(const std::vector<FieldError>& errors) {
  json fields = json::array();
  for (const auto& e : errors) fields.push_back({{"field", e.field}, {"reason", e.reason}});
  return fields;
}

void bad_request(httplib::Response& res, const std::string& error, const std::vector<FieldError>& errors) {
  reply(res, 400, {{"error", error}, {"fields", field_errors(errors)}});
}

const char* status_text(int status) {
  switch (status) {
    case 400: return "bad request";
    case 401: return "authentication required";
    case 403: return "forbidden";
    case 404: return "not found";
    case 405: return "method not allowed";
    case 408: return "request timeout";
    case 413: return "request body too large";
    case 414: return "request URI too long";
    case 415: return "unsupported media type";
    case 416: return "range not satisfiable";
    case 422: return "unprocessable content";
    case 503: return "server busy";
    case 500: return "internal error";
    default: return status >= 500 ? "server error" : "error";
  }
}

// Whole-string decimal integer; no sign tricks, no trailing bytes.
std::optional<std::int64_t> parse_integer(const std::string& text) {
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc{} || end != text.data() + text.size()) return std::nullopt;
  return value;
}

// Query parameters: only the listed ones, each at most once, integers within bounds.
class Query {
 public:
  Query(const httplib::Request& req, std::initializer_list<const char*> known) : req_(req) {
    std::set<std::string> seen;
    for (const auto& [key, value] : req.params) {
      if (!seen.insert(key).second) continue;
      bool ok = false;
      for (const char* k : known) ok = ok || key == k;
      if (!ok)
        errors.push_back({key, "is not a parameter of this endpoint"});
      else if (req.get_param_value_count(key.c_str()) > 1)
        errors.push_back({key, "is given more than once"});
    }
  }
  std::optional<std::string> text(const char* key) const {
    if (!req_.has_param(key)) return std::nullopt;
    return req_.get_param_value(key);
  }
  std::int64_t integer(const char* key, std::int64_t fallback, std::int64_t low, std::int64_t high) {
    const auto value = text(key);
    if (!value) return fallback;
    const auto n = parse_integer(*value);
    if (!n || *n < low || *n > high) {
      errors.push_back({key, "must be a whole number from " + std::to_string(low) + " to " + std::to_string(high)});
      return fallback;
    }
    return *n;
  }
  std::vector<FieldError> errors;

 private:
  const httplib::Request& req_;
};

std::string media_type(const std::string& content_type) {
  std::string m = content_type.substr(0, content_type.find(';'));
  while (!m.empty() && std::isspace(static_cast<unsigned char>(m.back()))) m.pop_back();
  std::size_t first = 0;
  while (first < m.size() && std::isspace(static_cast<unsigned char>(m[first]))) ++first;
  m.erase(0, first);
  for (char& c : m) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return m;
}

// Endpoints without parameters refuse any, as bodies refuse unknown fields: a typo must not
// be silently ignored. Answers 400 itself and returns false.
bool no_query(const httplib::Request& req, httplib::Response& res) {
  Query q(req, {});
  if (q.errors.empty()) return true;
  bad_request(res, "invalid query", q.errors);
  return false;
}

// The id of /api/v1/requests/{id}; answers 400 itself when it is not an integer.
std::optional<RequestId> path_id(const httplib::Request& req, httplib::Response& res) {
  const std::string text = req.matches.size() > 1 ? std::string(req.matches[1]) : std::string();
  const auto id = parse_integer(text);
  if (!id) {
    bad_request(res, "invalid request id", {{"id", "'" + text + "' is not an integer"}});
    return std::nullopt;
  }
  if (!no_query(req, res)) return std::nullopt;
  return id;
}

void not_found(httplib::Response& res, RequestId id) {
  reply(res, 404, {{"error", "no request " + std::to_string(id)}, {"id", id}});
}

void not_yours(httplib::Response& res, const Caller& caller, RequestId id) {
  reply(res, 403, {{"error", "forbidden"},
                   {"id", id},
                   {"role", to_string(caller.credential->role)},
                   {"reason", "request " + std::to_string(id) + " was not submitted by '" + caller.credential->name +
                                  "': a device token reads and cancels only its own requests"}});
}

// 503 with Retry-After: the client is told when to come back, and nothing was done.
void retry_later(httplib::Response& res, const char* error, const std::string& reason) {
  constexpr int kRetryAfterS = 1;
  res.set_header("Retry-After", std::to_string(kRetryAfterS));
  reply(res, 503, {{"error", error}, {"reason", reason}, {"retry_after_s", kRetryAfterS}});
}
void busy(httplib::Response& res, const std::string& reason) { retry_later(res, "server busy", reason); }

json map_json(const Map& map) {
  json locations = json::array();
  for (const NamedLocation& l : map.locations())
    locations.push_back({{"name", l.name},
                         {"kind", l.kind == LocationKind::dock ? "dock" : "service"},
                         {"x", l.position.x()},
                         {"y", l.position.y()}});
  const OccupancyGrid& g = map.grid();
  return {{"name", map.name()},
          {"resolution_m", g.resolution()},
          {"origin", {g.origin().x(), g.origin().y()}},
          {"width_m", g.width() * g.resolution()},
          {"height_m", g.height() * g.resolution()},
          {"locations", locations}};
}

// The walls, as the dashboard draws them: rows of '#' (wall) and '.' (floor), the top (northern)
// row first, as in a .map file.
json map_grid_json(const Map& map) {
  const OccupancyGrid& g = map.grid();
  json rows = json::array();
  for (int row = g.height() - 1; row >= 0; --row) {
    std::string line(static_cast<std::size_t>(g.width()), '#');
    for (int col = 0; col < g.width(); ++col)
      if (g.free(GridCell{col, row})) line[static_cast<std::size_t>(col)] = '.';
    rows.push_back(std::move(line));
  }
  return {{"resolution_m", g.resolution()},
          {"origin", {g.origin().x(), g.origin().y()}},
          {"width", g.width()},
          {"height", g.height()},
          {"rows", rows}};
}

// ---------------------------------------------------------------------------------------------
// Handlers, one per path and method (docs/http_api.md). Each answers bad input itself with a 4xx.

using ServiceHandler = void (*)(RequestService&, const Caller&, const httplib::Request&, httplib::Response&);

void get_health(RequestService& svc, const Caller&, const httplib::Request& req, httplib::Response& res) {
  if (!no_query(req, res)) return;
  const StatusCounts counts = svc.counts();
  json requests = {{"total", counts.total()}};
  for (const RequestStatus s : kStatuses) requests[to_string(s)] = counts.of(s);
  const RequestService::FleetView fleet = svc.fleet_view();
  reply(res, 200,
        {{"status", "ok"},
         {"requests", requests},
         {"robots_reporting", svc.robots_reporting()},
         {"robots_alive", fleet.alive},
         {"robots_seeing_all", fleet.seeing_all},
         {"trace_records", svc.last_seq()},
         {"time_s", millis_to_seconds(svc.now())},
         {"real_time_factor", svc.real_time_factor()}});
}

void list_requests(RequestService& svc, const Caller& caller, const httplib::Request& req, httplib::Response& res) {
  Query q(req, {"status", "limit", "offset"});
  std::optional<RequestStatus> status;
  if (const auto text = q.text("status")) {
    status = parse_status(*text);
    if (!status)
      q.errors.push_back({"status", "'" + *text + "' is not one of pending, in_progress, completed, "
                                                  "rejected, cancelled"});
  }
  const auto limit = q.integer("limit", 100, 1, 1000);
  const auto offset = q.integer("offset", 0, 0, std::numeric_limits<std::int64_t>::max());
  if (!q.errors.empty()) return bad_request(res, "invalid query", q.errors);
  json list = json::array();
  for (const auto& r : svc.list(status, static_cast<std::size_t>(limit), static_cast<std::size_t>(offset), caller.scope()))
    list.push_back(to_json(r));
  const StatusCounts counts = svc.counts(caller.scope());
  reply(res, 200,
        {{"requests", list},
         {"total", status ? counts.of(*status) : counts.total()},
         {"limit", limit},
         {"offset", offset}});
}

void submit_request(RequestService& svc, const Caller& caller, const httplib::Request& req, httplib::Response& res) {
  const std::string content_type = req.get_header_value("Content-Type");
  if (media_type(content_type) != "application/json")
    return reply(res, 415,
                 {{"error", "unsupported media type"},
                  {"expected", "application/json"},
                  {"got", content_type.empty() ? json(nullptr) : json(content_type)}});
  json body;
  try {
    body = json::parse(req.body);
  } catch (const json::parse_error& e) {
    std::string what = e.what();  // "[json.exception.parse_error.101] parse error at ..."
    if (const auto cut = what.find("] "); cut != std::string::npos) what.erase(0, cut + 2);
    return bad_request(res, "invalid JSON", {{"(body)", "is not valid JSON: " + what}});
  }
  // A client retrying after a timeout sends the same key: the request it may already have made
  // comes back instead of a second one.
  std::optional<std::string> key;
  if (req.has_header("Idempotency-Key")) {
    key = req.get_header_value("Idempotency-Key");
    const bool visible = std::all_of(key->begin(), key->end(), [](char c) { return c > ' ' && c < 127; });
    if (key->empty() || key->size() > 255 || !visible)
      return bad_request(res, "invalid header", {{"Idempotency-Key", "must be 1 to 255 visible ASCII characters"}});
  }
  RequestService::Submission submission;
  try {
    submission = svc.submit(body, key, caller.name());
  } catch (const ValidationError& e) {
    return bad_request(res, "invalid request", e.errors());
  } catch (const IdempotencyConflict& e) {
    return reply(res, 422, {{"error", "idempotency key reused"},
                            {"request", e.request},
                            {"fields", field_errors({{"Idempotency-Key", e.what()}})}});
  }
  const StoredRequest& stored = submission.request;
  const std::string link = request_link(stored.request.id);
  res.set_header("Location", link);
  if (submission.replayed) res.set_header("Idempotent-Replayed", "true");
  reply(res, 201,
        {{"id", stored.request.id},
         {"status", to_string(stored.state.status)},
         {"arrival_time", millis_to_seconds(stored.request.arrival)},
         {"link", link}});
}

void get_request(RequestService& svc, const Caller& caller, const httplib::Request& req, httplib::Response& res) {
  const auto id = path_id(req, res);
  if (!id) return;
  const auto r = svc.find(*id);
  if (!r) return not_found(res, *id);
  if (!caller.owns(*r)) return not_yours(res, caller, *id);
  reply(res, 200, to_json(*r));
}

void cancel_request(RequestService& svc, const Caller& caller, const httplib::Request& req, httplib::Response& res) {
  const auto id = path_id(req, res);
  if (!id) return;
  if (caller.scope()) {  // a request's submitter never changes: checked before, it holds at the cancel
    const auto r = svc.find(*id);
    if (!r) return not_found(res, *id);
    if (!caller.owns(*r)) return not_yours(res, caller, *id);
  }
  const auto result = svc.cancel(*id);
  switch (result.outcome) {
    case RequestService::CancelResult::Outcome::unknown_request: return not_found(res, *id);
    case RequestService::CancelResult::Outcome::cancelled: return reply(res, 200, to_json(*result.request));
    case RequestService::CancelResult::Outcome::refused:
      return reply(res, 409,
                   {{"error", "request " + std::to_string(*id) + " cannot be cancelled: " + result.refusal},
                    {"id", *id},
                    {"status", to_string(result.request->state.status)},
                    {"reason", result.refusal}});
  }
}

void list_robots(RequestService& svc, const Caller&, const httplib::Request& req, httplib::Response& res) {
  if (!no_query(req, res)) return;
  reply(res, 200, svc.robots());
}

void get_trace(RequestService& svc, const Caller&, const httplib::Request& req, httplib::Response& res) {
  Query q(req, {"since", "limit"});
  const auto since = q.integer("since", 0, 0, std::numeric_limits<std::int64_t>::max());
  const auto limit = q.integer("limit", 10000, 1, 100000);
  if (!q.errors.empty()) return bad_request(res, "invalid query", q.errors);
  std::string lines;
  for (const TraceEntry& e : svc.trace(since, static_cast<std::size_t>(limit)))
    lines += to_json(e).dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
  res.status = 200;
  res.set_content(lines, "application/x-ndjson");
}

// ---------------------------------------------------------------------------------------------
// Routing

using Log = std::function<void(const std::string&)>;

// Which callers a method of a path admits (docs/security.md, "Roles").
enum class Access {
  open,        // anyone, without a token (/healthz: load balancers and systemd watchdogs ask it)
  any_role,    // any valid token; a device sees only its own requests
  submitters,  // device and operator
  all_readers  // operator and viewer: spans every device's requests
};

bool admits(Access access, Role role) {
  switch (access) {
    case Access::open:
    case Access::any_role: return true;
    case Access::submitters: return role == Role::device || role == Role::operator_role;
    case Access::all_readers: return role == Role::operator_role || role == Role::viewer;
  }
  return false;
}

struct Method {
  std::string name;
  Access access;
  Handler handler;
};

// A path and the handler of each method it answers.
struct Route {
  std::string name;     // as documented and counted in /metrics: /api/v1/requests/{id}
  std::string pattern;  // the regular expression cpp-httplib matches
  std::vector<Method> methods;
};

// Set by a route's dispatcher on the thread serving the request, read by the logger that
// cpp-httplib calls after every response on that same thread: what no route answered (a static
// file, an unknown path, a 503 past the connection bound) is counted there instead.
thread_local bool t_counted_by_route = false;

// "Bearer <token>" (the scheme in any case, RFC 6750); empty when the header is not that.
std::string bearer_token(const std::string& authorization) {
  constexpr std::size_t scheme = 7;  // "Bearer "
  if (authorization.size() <= scheme || authorization[scheme - 1] != ' ') return {};
  std::string word = authorization.substr(0, scheme - 1);
  for (char& c : word) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (word != "bearer") return {};
  std::size_t first = scheme;
  while (first < authorization.size() && authorization[first] == ' ') ++first;
  std::size_t last = authorization.size();
  while (last > first && authorization[last - 1] == ' ') --last;
  return authorization.substr(first, last - first);
}

// The caller of `req` under `access`, or std::nullopt with the 401 or 403 answered.
std::optional<Caller> authorise(const TokenStore* tokens, Access access, const httplib::Request& req,
                                httplib::Response& res) {
  if (!tokens || access == Access::open) return Caller{};
  const auto unauthenticated = [&](const char* error_code, const std::string& reason) {
    std::string challenge = "Bearer realm=\"hmr-fleet\"";
    if (error_code) challenge += std::string(", error=\"") + error_code + "\"";
    res.set_header("WWW-Authenticate", challenge);
    reply(res, 401,
          {{"error", "authentication required"}, {"fields", field_errors({{"Authorization", reason}})}});
    return std::nullopt;
  };
  if (!req.has_header("Authorization"))
    return unauthenticated(nullptr, "is missing: send 'Authorization: Bearer <token>' (docs/security.md)");
  const std::string token = bearer_token(req.get_header_value("Authorization"));
  if (token.empty()) return unauthenticated("invalid_request", "must be 'Bearer <token>'");
  std::optional<Credential> credential = tokens->authenticate(token);
  if (!credential) return unauthenticated("invalid_token", "is not a valid token: unknown, revoked or malformed");
  if (!admits(access, credential->role)) {
    const std::string role = to_string(credential->role);
    reply(res, 403, {{"error", "forbidden"},
                     {"role", role},
                     {"reason", "a " + role + " token may not " + req.method + " " + req.path}});
    return std::nullopt;
  }
  return Caller{std::move(credential)};
}

void install_error_handlers(httplib::Server& http, std::size_t max_body_bytes, const Log& log) {
  // Any status >= 400 without a body (the library's own 400, 404, 413, ...) gets a JSON one.
  http.set_error_handler(httplib::Server::HandlerWithResponse(
      [max_body_bytes](const httplib::Request& req, httplib::Response& res) {
        if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
        json body = {{"error", status_text(res.status)}};
        if (res.status == 404) body["path"] = req.path;
        if (res.status == 413) body["limit_bytes"] = max_body_bytes;
        reply(res, res.status, body);
        return httplib::Server::HandlerResponse::Handled;
      }));
  http.set_exception_handler([log](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) {
    std::string what = "unknown exception";
    try {
      if (ep) std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    log("internal error on " + req.method + " " + req.path + ": " + what);
    reply(res, 500, {{"error", "internal error"}});
  });
}

// One dispatcher per path for every method, so a known path with the wrong method is a 405
// with Allow (cpp-httplib alone would say 404), after the body has been read: the kept-alive
// connection stays in step.
// Requests being handled at once: one more than `max` is refused (503) rather than queued on the
// store's lock; /healthz is always answered, so a load balancer sees the server alive.
class InFlight {
 public:
  InFlight(std::atomic<std::size_t>& count, std::size_t max) : count_(count), admitted_(++count_ <= max) {}
  ~InFlight() { --count_; }
  InFlight(const InFlight&) = delete;
  InFlight& operator=(const InFlight&) = delete;
  bool admitted() const { return admitted_; }

 private:
  std::atomic<std::size_t>& count_;
  bool admitted_;
};

struct Limits {
  const TokenStore* tokens;
  std::atomic<std::size_t>* in_flight;
  std::size_t max_in_flight;
  HttpMetrics* metrics;
};

void install_route(httplib::Server& http, const Route& route, const Limits& limits, const Log& log) {
  std::string allow;
  for (const auto& m : route.methods) allow += (allow.empty() ? "" : ", ") + m.name;
  allow += ", OPTIONS";
  const httplib::Server::Handler dispatch = [name = route.name, methods = route.methods, allow, limits, log](
                                                const httplib::Request& req, httplib::Response& res) {
    struct Count {  // whichever way the dispatcher returns
      const std::string& route;
      const httplib::Request& req;
      httplib::Response& res;
      HttpMetrics& metrics;
      ~Count() {
        metrics.count(route, req.method, res.status);
        t_counted_by_route = true;
      }
    } count{name, req, res, *limits.metrics};
    try {
      const std::string method = req.method == "HEAD" ? "GET" : req.method;
      for (const auto& m : methods) {
        if (m.name != method) continue;
        const InFlight slot(*limits.in_flight, limits.max_in_flight);
        if (!slot.admitted() && m.access != Access::open)
          return busy(res, "more than " + std::to_string(limits.max_in_flight) + " requests in flight");
        const std::optional<Caller> caller = authorise(limits.tokens, m.access, req, res);
        if (caller) m.handler(*caller, req, res);
        return;
      }
      res.set_header("Allow", allow);
      if (req.method == "OPTIONS") {
        res.status = 204;
        return;
      }
      reply(res, 405, {{"error", "method not allowed"}, {"method", req.method}, {"allowed", allow}});
    } catch (const StoreError& e) {
      // The disk is full, failing or locked: nothing was committed (a transaction rolls back
      // whole), so the client may send it again; the 201 comes only after a commit.
      log("request queue unavailable on " + req.method + " " + req.path + ": " + e.what());
      retry_later(res, "request queue unavailable",
                  "the request queue cannot be read or written now; nothing was changed");
    } catch (const std::exception& e) {
      // Bad input never gets here (handlers answer 4xx); this is a real fault.
      log("internal error on " + req.method + " " + req.path + ": " + e.what());
      reply(res, 500, {{"error", "internal error"}});
    }
  };
  http.Get(route.pattern, dispatch);
  http.Post(route.pattern, dispatch);
  http.Put(route.pattern, dispatch);
  http.Patch(route.pattern, dispatch);
  http.Delete(route.pattern, dispatch);
  http.Options(route.pattern, dispatch);
}

// OpenSSL's reason for the last failure, e.g. "PEM routines::no start line".
std::string openssl_error() {
  const unsigned long code = ERR_get_error();
  ERR_clear_error();
  if (!code) return "unknown OpenSSL error";
  char text[256];
  ERR_error_string_n(code, text, sizeof text);
  return text;
}

// A plain server, or an HTTPS one whose context is set up here, explicitly: TLS 1.2 or later, no
// compression or renegotiation, the chain and key loaded and checked to match.
std::unique_ptr<httplib::Server> make_server(const HttpOptions& o) {
  if (o.tls_cert.empty() && o.tls_key.empty()) return std::make_unique<httplib::Server>();
  if (o.tls_cert.empty() || o.tls_key.empty()) throw HttpError("HTTPS needs both a certificate and its key");
  std::string error;
  auto server = std::make_unique<httplib::SSLServer>([&](SSL_CTX& ctx) {
    SSL_CTX_set_min_proto_version(&ctx, TLS1_2_VERSION);
    SSL_CTX_set_options(&ctx, SSL_OP_NO_COMPRESSION | SSL_OP_NO_RENEGOTIATION);
    if (SSL_CTX_use_certificate_chain_file(&ctx, o.tls_cert.c_str()) != 1)
      error = "cannot load the TLS certificate " + o.tls_cert + ": " + openssl_error();
    else if (SSL_CTX_use_PrivateKey_file(&ctx, o.tls_key.c_str(), SSL_FILETYPE_PEM) != 1)
      error = "cannot load the TLS key " + o.tls_key + ": " + openssl_error();
    else if (SSL_CTX_check_private_key(&ctx) != 1)
      error = "the TLS key " + o.tls_key + " is not the key of the certificate " + o.tls_cert;
    return error.empty();
  });
  if (!server->is_valid()) throw HttpError(error.empty() ? "cannot set up TLS: " + openssl_error() : error);
  return server;
}

}  // namespace

HttpServer::HttpServer(RequestService& service, HttpOptions options)
    : service_(service), options_(std::move(options)), http_(make_server(options_)) {
  // A client hanging up mid-response must cost an error return, not the process: this
  // cpp-httplib build sends without MSG_NOSIGNAL.
  std::signal(SIGPIPE, SIG_IGN);

  // A thread per connection up to the bound; past it, a few threads answer 503 and close.
  constexpr std::size_t kOverflowThreads = 4;
  const std::size_t max_connections = options_.max_connections;
  http_->new_task_queue = [max_connections] { return new ConnectionPool(max_connections, kOverflowThreads); };
  http_->set_pre_routing_handler([max_connections](const httplib::Request&, httplib::Response& res) {
    if (!ConnectionPool::overloaded()) return httplib::Server::HandlerResponse::Unhandled;
    res.set_header("Connection", "close");  // its body, if any, is not read: the connection must end
    busy(res, "more than " + std::to_string(max_connections) + " connections open");
    return httplib::Server::HandlerResponse::Handled;
  });
  // Small JSON answers on kept-alive connections: without TCP_NODELAY, Nagle's algorithm and
  // delayed ACKs hold a response back by up to 40 ms.
  http_->set_tcp_nodelay(true);
  http_->set_keep_alive_max_count(options_.keep_alive_max_count);
  http_->set_keep_alive_timeout(options_.keep_alive_timeout.count());
  http_->set_read_timeout(options_.read_timeout.count());
  http_->set_write_timeout(options_.read_timeout.count());
  http_->set_payload_max_length(options_.max_body_bytes);
  // SO_REUSEADDR only: a restarted server rebinds past TIME_WAIT, but a second server on the
  // same port fails instead of sharing it (the library's default also sets SO_REUSEPORT).
  http_->set_socket_options([this](int sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    listen_fd_ = sock;
  });
  install_routes();
}

HttpServer::~HttpServer() { stop(); }

void HttpServer::install_routes() {
  const Log log = [this](const std::string& message) {
    if (options_.log) options_.log(message);
  };
  install_error_handlers(*http_, options_.max_body_bytes, log);

  RequestService& svc = service_;
  const auto with_service = [&svc](ServiceHandler handler) -> Handler {
    return [&svc, handler](const Caller& caller, const httplib::Request& req, httplib::Response& res) {
      handler(svc, caller, req, res);
    };
  };
  // The map never changes while the server runs: serialised once.
  const auto map_body = std::make_shared<const std::string>(map_json(service_.map()).dump());
  const Handler get_map = [map_body](const Caller&, const httplib::Request& req, httplib::Response& res) {
    if (!no_query(req, res)) return;
    res.status = 200;
    res.set_content(*map_body, "application/json");
  };

  const auto grid_body = std::make_shared<const std::string>(map_grid_json(service_.map()).dump());
  const Handler get_map_grid = [grid_body](const Caller&, const httplib::Request& req, httplib::Response& res) {
    if (!no_query(req, res)) return;
    res.status = 200;
    res.set_content(*grid_body, "application/json");
  };
  const auto fleet_body = std::make_shared<const std::string>(service_.fleet().to_json().dump());
  const Handler get_fleet = [fleet_body](const Caller&, const httplib::Request& req, httplib::Response& res) {
    if (!no_query(req, res)) return;
    res.status = 200;
    res.set_content(*fleet_body, "application/json");
  };
  // Who the token is: the dashboard shows what the role may do (cancel, submit) and nothing else.
  const Handler get_session = [tokens = options_.tokens](const Caller& caller, const httplib::Request& req,
                                                         httplib::Response& res) {
    if (!no_query(req, res)) return;
    if (!tokens) return reply(res, 200, {{"name", nullptr}, {"role", "operator"}, {"authentication", false}});
    reply(res, 200, {{"name", caller.credential->name}, {"role", to_string(caller.credential->role)}, {"authentication", true}});
  };
  const Handler get_metrics = [this](const Caller&, const httplib::Request& req, httplib::Response& res) {
    if (!no_query(req, res)) return;
    res.status = 200;
    res.set_content(render_metrics(service_, http_metrics_, {event_streams_.load(), in_flight_.load()}),
                    "text/plain; version=0.0.4; charset=utf-8");
  };
  const Handler get_events = [this](const Caller& caller, const httplib::Request& req, httplib::Response& res) {
    stream_events(caller.scope(), req, res);
  };

  const Handler get_openapi = [](const Caller&, const httplib::Request& req, httplib::Response& res) {
    if (!no_query(req, res)) return;
    res.status = 200;
    res.set_content(kOpenApiDocument, "application/json");
  };

  // docs/http_api.md, in its order; who may call each: docs/security.md.
  const std::vector<Route> routes = {
      {"/healthz", "/healthz", {{"GET", Access::open, with_service(get_health)}}},
      {"/api/v1/requests", "/api/v1/requests",
       {{"GET", Access::any_role, with_service(list_requests)}, {"POST", Access::submitters, with_service(submit_request)}}},
      {"/api/v1/requests/{id}", R"(/api/v1/requests/([^/]*))",
       {{"GET", Access::any_role, with_service(get_request)}, {"DELETE", Access::submitters, with_service(cancel_request)}}},
      {"/api/v1/robots", "/api/v1/robots", {{"GET", Access::any_role, with_service(list_robots)}}},
      {"/api/v1/fleet", "/api/v1/fleet", {{"GET", Access::any_role, get_fleet}}},
      {"/api/v1/session", "/api/v1/session", {{"GET", Access::any_role, get_session}}},
      {"/api/v1/map", "/api/v1/map", {{"GET", Access::any_role, get_map}}},
      {"/api/v1/map/grid", "/api/v1/map/grid", {{"GET", Access::any_role, get_map_grid}}},
      {"/api/v1/trace", "/api/v1/trace", {{"GET", Access::all_readers, with_service(get_trace)}}},
      {"/api/v1/events", "/api/v1/events", {{"GET", Access::any_role, get_events}}},
      {"/metrics", "/metrics", {{"GET", Access::all_readers, get_metrics}}},
      {"/api/v1/openapi.json", "/api/v1/openapi.json", {{"GET", Access::open, get_openapi}}},
  };
  const Limits limits{options_.tokens, &in_flight_, options_.max_in_flight, &http_metrics_};
  for (const Route& route : routes) install_route(*http_, route, limits, log);

  http_->set_logger([this](const httplib::Request& req, const httplib::Response& res) {
    if (std::exchange(t_counted_by_route, false)) return;
    http_metrics_.count(res.status < 400 ? "(static)" : "(none)", req.method, res.status);
  });

  if (!options_.web_root.empty()) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(options_.web_root / "index.html", ec))
      throw HttpError("no dashboard in " + options_.web_root.string() + ": index.html is missing");
    http_->set_mount_point("/", options_.web_root.string());
    // Everything the page loads comes from this server (no outside resource); revalidated on
    // each load, so an updated dashboard shows at once.
    http_->set_file_request_handler([](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-cache");
      res.set_header("X-Content-Type-Options", "nosniff");
      res.set_header("Content-Security-Policy",
                     "default-src 'self'; img-src 'self' data:; frame-ancestors 'none'; base-uri 'none'");
    });
  }
}

void HttpServer::stream_events(const std::optional<std::string>& scope, const httplib::Request& req,
                               httplib::Response& res) {
  Query q(req, {"since", "interval_ms"});
  auto since = q.integer("since", -1, 0, std::numeric_limits<std::int64_t>::max());
  const auto interval_ms = q.integer("interval_ms", options_.event_interval.count(), 100, 10000);
  // A reconnecting EventSource sends the id of the last event it saw; it wins over the URL's since.
  if (req.has_header("Last-Event-ID")) {
    const std::string text = req.get_header_value("Last-Event-ID");
    const auto id = parse_integer(text);
    if (!id || *id < 0)
      q.errors.push_back({"Last-Event-ID", "must be the id of an event of this stream (a trace seq), not '" + text + "'"});
    else
      since = *id;
  }
  if (!q.errors.empty()) return bad_request(res, "invalid query", q.errors);
  // A place among the open streams, held by the provider for as long as cpp-httplib keeps it
  // (its copies share it), given back whichever way the stream ends.
  struct Slot {
    std::atomic<std::size_t>& open;
    bool admitted;
    Slot(std::atomic<std::size_t>& o, std::size_t max) : open(o), admitted(++open <= max) {}
    ~Slot() { --open; }
  };
  auto slot = std::make_shared<Slot>(event_streams_, options_.max_event_streams);
  if (!slot->admitted)
    return busy(res, "more than " + std::to_string(options_.max_event_streams) + " event streams open");

  // Without a starting point, from now on: the client has just read the state it shows.
  auto stream = std::make_shared<EventStream>(service_, since >= 0 ? since : service_.last_seq(), scope);
  res.status = 200;
  res.set_header("Cache-Control", "no-cache");
  res.set_header("X-Accel-Buffering", "no");  // a reverse proxy must pass events on as they come
  const auto tick = std::chrono::milliseconds(interval_ms);
  res.set_chunked_content_provider(
      "text/event-stream",
      [this, slot, stream, tick, opened = false, quiet_ticks = 0](std::size_t,
                                                                                       httplib::DataSink& sink) mutable {
        if (!opened) {
          opened = true;
          const std::string opening = stream->opening();
          return sink.write(opening.data(), opening.size());
        }
        // The tick (at most one update an interval), slept in slices so that a server stopping
        // ends the stream within 100 ms, whatever the interval.
        if (!stream->backlogged()) {
          const auto end = std::chrono::steady_clock::now() + tick;
          for (auto now = std::chrono::steady_clock::now(); now < end && !stopping_.load();
               now = std::chrono::steady_clock::now())
            std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(end - now, std::chrono::milliseconds(100)));
        }
        if (stopping_.load()) {
          sink.done();
          return true;
        }
        std::string chunk = stream->next();
        if (chunk.empty()) {
          // A comment after ten quiet ticks keeps proxies from closing an idle stream, and its
          // write failing is how a client that has gone is told from one that is quiet (its
          // place among the streams is then free again).
          if (++quiet_ticks < 10) return true;
          chunk = ": keep-alive\n\n";
        }
        quiet_ticks = 0;
        return sink.write(chunk.data(), chunk.size());
      });
}

int HttpServer::start() {
  if (thread_.joinable()) return port_;
  errno = 0;
  if (options_.port == 0) {
    port_ = http_->bind_to_any_port(options_.bind);
  } else {
    port_ = http_->bind_to_port(options_.bind, options_.port) ? options_.port : -1;
  }
  if (port_ < 0) {
    const int err = errno;
    throw HttpError("cannot listen on " + options_.bind + ":" + std::to_string(options_.port) +
                    (err ? std::string(": ") + std::strerror(err) : std::string(": not an address of this machine")));
  }
  // The library listens with a backlog of 5: a burst of devices connecting at once would see
  // dropped SYNs and one-second retransmits. Listening again only raises the backlog.
  if (listen_fd_ >= 0) ::listen(listen_fd_, SOMAXCONN);
  thread_ = std::thread([this] { http_->listen_after_bind(); });
  return port_;
}

bool HttpServer::accepting() const { return http_->is_running(); }

bool HttpServer::wait_until_ready(std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!http_->is_running()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

void HttpServer::stop() {
  if (!thread_.joinable()) return;
  stopping_ = true;  // before the pool joins the threads serving event streams
  // stop() before the accept loop started would be lost and the loop would never end.
  wait_until_ready(std::chrono::seconds(10));
  http_->stop();
  thread_.join();
}

}  // namespace hmr::server
