// chaindyn/api/http/service.cpp — dispatcher, content negotiation, error mapping,
// access log and metrics.
#include "api/http/service.hpp"

#include <fcntl.h>
#include <strings.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <nlohmann/json.hpp>
#include <thread>

#include "api/http/api_keys.hpp"
#include "api/http/gate.hpp"
#include "api/http/http.hpp"
#include "api/storage/store.hpp"
#include "api/wire/gzip.hpp"
#include "api/wire/problem.hpp"
#include "api/wire/request.hpp"
#include "core/urdf/robot.hpp"
#include "meshconv/client.hpp"
#include "render/render_process.hpp"
#include "render/renderer.hpp"

namespace chaindyn::api {

namespace {

std::vector<std::string> RouteLabels() {
  std::vector<std::string> l;
  for (const Route& r : Routes()) l.push_back(std::string(r.method) + " " + r.path);
  return l;
}

// Matches `path` against a template; fills params. Segments: literal, "{x}", or "{x}.ext".
bool MatchTemplate(std::string_view tmpl, std::string_view path, std::vector<std::string>& params) {
  params.clear();
  std::size_t ti = 0, pi = 0;
  while (true) {
    const bool tend = ti >= tmpl.size(), pend = pi >= path.size();
    if (tend || pend) return tend && pend;
    if (tmpl[ti] != '/' || path[pi] != '/') return false;
    ++ti;
    ++pi;
    const std::size_t te = std::min(tmpl.find('/', ti), tmpl.size());
    const std::size_t pe = std::min(path.find('/', pi), path.size());
    const std::string_view ts = tmpl.substr(ti, te - ti), ps = path.substr(pi, pe - pi);
    const auto open = ts.find('{');
    if (open == std::string_view::npos) {
      if (ts != ps) return false;
    } else {
      const auto close = ts.find('}');
      const std::string_view prefix = ts.substr(0, open), suffix = ts.substr(close + 1);
      if (ps.size() <= prefix.size() + suffix.size() || ps.substr(0, prefix.size()) != prefix ||
          ps.substr(ps.size() - suffix.size()) != suffix)
        return false;
      params.emplace_back(ps.substr(prefix.size(), ps.size() - prefix.size() - suffix.size()));
    }
    ti = te;
    pi = pe;
  }
}

thread_local int t_route = -1;
thread_local bool t_streamed_problem = false;  // the answer's problem body is a content provider
thread_local bool t_gzip_body = false;         // the request said Content-Encoding: gzip
thread_local std::chrono::steady_clock::time_point t_start;
// The compute deadline of the request this thread answers (max: none, e.g. a job's thread).
thread_local std::chrono::steady_clock::time_point t_deadline = std::chrono::steady_clock::time_point::max();
thread_local double t_timeout_s = 0;

// 503 "timeout": the request's work ran past --compute-timeout.
ApiError ComputeTimeout(double timeout_s) {
  char text[160];
  std::snprintf(text, sizeof text, "the computation ran longer than the limit (--compute-timeout %g s)", timeout_s);
  return ApiError(503, "timeout", "computation timed out", text);
}

// Quality-ordered media types from an Accept header: the first one we can write wins.
Format Negotiate(const std::string& accept, bool& acceptable) {
  acceptable = true;
  if (accept.empty()) return Format::kJson;
  Format best = Format::kJson;
  double best_q = -1;
  bool any = false;
  std::size_t start = 0;
  while (start < accept.size()) {
    std::size_t end = accept.find(',', start);
    if (end == std::string::npos) end = accept.size();
    std::string item = accept.substr(start, end - start);
    start = end + 1;
    double q = 1;
    const auto qpos = item.find(";q=");
    if (qpos != std::string::npos) q = std::atof(item.c_str() + qpos + 3);
    const auto semi = item.find(';');
    std::string mt = item.substr(0, semi);
    while (!mt.empty() && mt.front() == ' ') mt.erase(mt.begin());
    while (!mt.empty() && mt.back() == ' ') mt.pop_back();
    Format f;
    if (mt == "*/*" || mt == "application/*") f = Format::kJson;
    else if (!FormatFromMediaType(mt, f)) continue;
    if (q <= 0) continue;
    any = true;
    if (q > best_q) {
      best_q = q;
      best = f;
    }
  }
  if (!any) acceptable = false;
  return best;
}

std::string StatusTitle(int status) {
  switch (status) {
    case 400: return "bad request";
    case 404: return "not found";
    case 405: return "method not allowed";
    case 408: return "request timeout";
    case 413: return "payload too large";
    case 414: return "URI too long";
    case 415: return "unsupported media type";
    case 416: return "range not satisfiable";
    case 431: return "request header fields too large";
    default: return status >= 500 ? "internal error" : "error";
  }
}

// Byte ranges (Range: bytes=...) are served only where a client may want part of an answer: a
// stored result and a frame, when the answer is a body in memory (a streamed answer's provider
// reads on, not at an offset). At most kMaxRanges ranges, non-overlapping and within the answer,
// so a ranged answer is never larger than the whole one (httplib 0.11 would send one part per
// range, overlapping or not: 2,600 ranges of "0-" multiply an answer 2,600 times).
constexpr std::size_t kMaxRanges = 4;

bool RangeRoute(const Route& r) {
  const std::string_view path = r.path;
  return std::string_view(r.method) == "GET" &&
         (path == "/simulations/{id}" || path == "/simulations/{id}/frames/{k}.png");
}

// httplib's reading of one range against an answer of `size` bytes: [first, last], or false if it
// lies outside (first at or past the end, an empty suffix, last before first).
bool ResolveRange(const httplib::Range& r, std::size_t size, std::size_t& first, std::size_t& last) {
  if (size == 0) return false;
  if (r.first < 0) {  // "-n": the last n bytes
    if (r.second <= 0) return false;
    first = size - std::min<std::size_t>(size, static_cast<std::size_t>(r.second));
    last = size - 1;
    return true;
  }
  first = static_cast<std::size_t>(r.first);
  last = r.second < 0 ? size - 1 : std::min<std::size_t>(size - 1, static_cast<std::size_t>(r.second));
  return first < size && first <= last;
}

// After the route's handler: the request's ranges kept (206), dropped (the whole answer, as a
// server without range support answers; RFC 9110 14.2), or refused (416, a problem document).
void ScreenRanges(const httplib::Request& req, httplib::Response& res, const Route* route) {
  auto& ranges = const_cast<httplib::Request&>(req).ranges;  // httplib's own object; applied after this
  if (ranges.empty()) return;
  if (!route || !RangeRoute(*route) || res.status != 200 || res.body.empty()) {
    ranges.clear();
    return;
  }
  const std::size_t size = res.body.size();
  std::vector<std::pair<std::size_t, std::size_t>> spans;
  bool fits = ranges.size() <= kMaxRanges;
  for (const httplib::Range& r : ranges) {
    std::size_t first = 0, last = 0;
    if (!ResolveRange(r, size, first, last)) fits = false;
    spans.emplace_back(first, last);
  }
  std::sort(spans.begin(), spans.end());
  for (std::size_t i = 1; i < spans.size(); ++i)
    if (spans[i].first <= spans[i - 1].second) fits = false;
  if (fits) {
    res.status = 206;
    return;
  }
  ranges.clear();
  res.body.clear();
  res.headers.erase("Content-Type");
  res.headers.erase("Content-Encoding");
  res.set_header("Content-Range", "bytes */" + std::to_string(size));
  SetProblem(res,
             ApiError(416, "range-not-satisfiable", "range not satisfiable",
                      "Range " + req.get_header_value("Range") + ": at most " + std::to_string(kMaxRanges) +
                          " non-overlapping ranges within the answer's " + std::to_string(size) + " bytes"),
             req.path);
}

}  // namespace

std::string ProblemJson(const ApiError& e, std::string_view instance) {
  Writer w(Format::kJson);
  w.BeginObject();
  w.Member("type", "urn:chaindyn:problem:" + e.type());
  w.Member("title", e.title());
  w.MemberInt("status", e.status());
  w.Member("detail", e.detail());
  if (!e.pointer().empty() || e.status() == 400) w.Member("pointer", e.pointer());
  if (!e.limit_name.empty()) {
    w.Key("limit");
    w.BeginObject();
    w.Member("name", e.limit_name);
    w.Member("value", e.limit_value);
    w.End();
  }
  if (!e.share.client.empty()) {
    w.Member("client", e.share.client);
    w.MemberInt("used", static_cast<std::int64_t>(e.share.used));
    w.MemberInt("asked", static_cast<std::int64_t>(e.share.asked));
    w.MemberInt("cap", static_cast<std::int64_t>(e.share.cap));
  }
  if (!instance.empty()) w.Member("instance", instance);
  w.End();
  return w.Take();
}

void SetProblem(httplib::Response& res, const ApiError& e, std::string_view instance) {
  res.status = e.status();
  if (e.retry_after_s > 0) res.set_header("Retry-After", std::to_string(e.retry_after_s));
  res.set_content(ProblemJson(e, instance), "application/problem+json");
}

// ---------------------------------------------------------------------------- Call ----
const Value& Call::Body() {
  if (doc_) return doc_->root();
  Format in = Format::kJson;
  const std::string ct = req.get_header_value("Content-Type");
  if (!ct.empty() && !FormatFromMediaType(ct, in))
    throw ApiError(415, "unsupported-media-type", "unsupported media type",
                   "Content-Type " + ct + " is not accepted: use application/json, application/cbor or "
                   "application/msgpack");
  const std::string_view body = RawBody();
  if (body.empty()) throw Invalid("", "the request body is empty: a JSON object is expected");
  const std::size_t budget = service.limits().max_decoded_bytes;
  try {
    doc_.emplace(Document::Parse(body, in, service.limits().max_json_depth, budget));
  } catch (const DecodeTooLarge&) {
    ApiError err(413, "http-413", "payload too large",
                 "the request body (" + std::to_string(body.size()) + " bytes" + (t_gzip_body ? " inflated" : "") +
                     ") needs more than --max-decoded-bytes " + std::to_string(budget) + " of memory decoded");
    err.limit_name = "max-decoded-bytes";
    err.limit_value = static_cast<double>(budget);
    throw err;
  } catch (const DecodeError& e) {
    // "#": the decoder gave the pointer up (too deep, or a huge key): the document as a whole.
    throw Invalid(e.pointer() == "#" ? std::string() : e.pointer(), e.what());
  }
  return doc_->root();
}

std::string_view Call::RawBody() {
  if (!t_gzip_body) return req.body;
  if (inflated_) return *inflated_;
  const std::size_t max_body = service.limits().max_body_bytes;
  try {
    inflated_.emplace(Gunzip(req.body, max_body));
  } catch (const GzipError& e) {
    if (!e.too_large()) throw Invalid("", std::string("the request body (Content-Encoding: gzip): ") + e.what());
    ApiError err(413, "http-413", "payload too large",
                 std::string("the request body (Content-Encoding: gzip) is larger than the limit (--max-body-bytes ") +
                     std::to_string(max_body) + ") once inflated: " + e.what());
    err.limit_name = "max-body-bytes";
    err.limit_value = static_cast<double>(max_body);
    throw err;
  }
  return *inflated_;
}

void Call::Reply(Writer& w, int status) {
  res.status = status;
  const char* ct = w.content_type();
  res.body = w.Take();
  res.set_header("Content-Type", ct);
}

void Call::ReplyText(std::string body, const char* content_type, int status) {
  res.status = status;
  res.body = std::move(body);
  res.set_header("Content-Type", content_type);
}

void Call::CheckDeadline() const {
  if (std::chrono::steady_clock::now() > deadline) throw ComputeTimeout(service.limits().compute_timeout_s);
}

void CheckThreadDeadline() {
  if (std::chrono::steady_clock::now() > t_deadline) throw ComputeTimeout(t_timeout_s);
}

// A double takes at most 25 bytes in JSON ("-2.2250738585072014e-308,") and 9 in CBOR or
// MessagePack, so the estimate is an upper bound (typical JSON numbers are ~19 bytes).
void Call::CheckResponseSize(double numbers, const std::string& pointer, const std::string& what,
                             double other_bytes) const {
  const double per_number = out == Format::kJson ? 25 : 9;
  const double estimate = numbers * per_number + other_bytes;
  const std::uint64_t cap = service.limits().max_response_bytes;
  if (estimate > static_cast<double>(cap))
    throw ResponseTooLarge(pointer, what, static_cast<std::uint64_t>(std::min(estimate, 1.8e19)), cap);
}

// ------------------------------------------------------------------------- Service ----
Service::Service(Options options)
    : options_(std::move(options)), robots_(options_), metrics_(RouteLabels()) {
  StoreOptions store;
  store.ttl_s = options_.limits.result_ttl_s;
  store.max_bytes = options_.limits.max_result_bytes;
  store.max_client_bytes = options_.limits.max_client_result_bytes;
  store.memory_cache = options_.limits.result_cache;
  store.max_jobs = options_.limits.max_jobs;
  store.max_queued_jobs = options_.limits.max_queued_jobs;
  store.max_client_queued_jobs = options_.limits.max_client_queued_jobs;
  store.job_lease_s = options_.limits.job_lease_s;
  store_ = std::make_unique<ResultStore>(options_.data_dir, std::move(store));
  proxies_ = TrustedProxies::Parse(options_.trusted_proxies);  // throws naming the bad entry
  meshconv::SetConverterBounds(options_.limits.max_converters, options_.limits.max_converter_memory);
  if (!options_.api_key.empty()) keys_.push_back({options_.api_key, "api-key"});
  if (!options_.api_keys_file.empty())
    for (ApiKey& k : ReadApiKeys(options_.api_keys_file)) {
      if (k.key == options_.api_key) continue;  // the same key twice: --api-key's name stands
      keys_.push_back(std::move(k));
    }
  if (options_.access_log == "off") {
    log_enabled_ = false;
  } else if (options_.access_log != "-" && !options_.access_log.empty()) {
    log_fd_ = ::open(options_.access_log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (log_fd_ < 0) throw std::runtime_error("cannot open access log " + options_.access_log);
  }
}

Service::~Service() {
  background_.reset();  // joins the speculative draws, which use the store, robots and metrics
  store_.reset();  // joins the simulation jobs, which use the robots and the metrics
  if (log_fd_ > 2) ::close(log_fd_);
}

BackgroundPool& Service::background() {
  std::call_once(background_once_, [this] {
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    background_ = std::make_unique<BackgroundPool>(cores, 64);
  });
  return *background_;
}

std::vector<std::string> Service::Start() {
  if (!options_.data_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(options_.data_dir / "robots", ec);
    std::filesystem::create_directories(options_.data_dir / "simulations", ec);
  }
  store_->Start();
  if (options_.renderers > 0) render::SetSharedRendererCount(options_.renderers);
  return robots_.LoadBundled();
}

RobotPtr Service::ResolveRobot(const Value* robot, const std::string& pointer) {
  if (!robot) throw Invalid(pointer, "missing field \"robot\": a robot name or {\"urdf\": \"<robot ...>\"}");
  if (robot->is_string()) {
    const std::string name(robot->str());
    RobotPtr r = robots_.Find(name);
    if (!r) throw NotFound("no robot called \"" + name + "\" (GET /robots lists them)", pointer);
    return r;
  }
  if (robot->is_object()) {
    ObjectReader o(*robot, pointer);
    const Value& u = o.Require("urdf");
    o.Finish();
    if (!u.is_string()) throw Invalid(pointer + "/urdf", "urdf must be a string of URDF XML");
    if (u.size > options_.limits.max_urdf_bytes)
      throw LimitExceeded(pointer + "/urdf", "the URDF has " + std::to_string(u.size) + " bytes", "max-urdf-bytes",
                          static_cast<double>(options_.limits.max_urdf_bytes));
    try {
      return robots_.Inline(std::string(u.str()));
    } catch (const urdf::UrdfError& e) {
      throw Invalid(pointer + "/urdf", std::string("invalid URDF: ") + e.what());
    }
  }
  throw Invalid(pointer, "robot must be a name (string) or an object {\"urdf\": ...}, not a " +
                             std::string(KindName(robot->kind)));
}

namespace {
// The whole value of header `name` (httplib's get_header_value() returns a C string, which
// stops at a NUL: "secret\0xyz" would read as "secret"); 400 if it is given twice or holds a
// control byte. nullopt if absent.
std::optional<std::string> CredentialHeader(const httplib::Request& req, const char* name) {
  const auto [first, last] = req.headers.equal_range(name);
  if (first == last) return std::nullopt;
  if (std::next(first) != last) throw Invalid("", std::string("the ") + name + " header is given more than once");
  const std::string& v = first->second;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const auto b = static_cast<unsigned char>(v[i]);
    if (b < 0x20 || b == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", b);
      throw Invalid("", std::string("the ") + name + " header holds the control byte " + hex + " at offset " +
                            std::to_string(i) + ": a key is printable ASCII");
    }
  }
  return v;
}

ApiError Unauthorized(httplib::Response& res, const std::string& detail) {
  res.set_header("WWW-Authenticate", "Bearer realm=\"chaindyn\"");
  return ApiError(401, "unauthorized", "unauthorized", detail);
}
}  // namespace

// The client's address: the peer's, or behind a trusted proxy the rightmost X-Forwarded-For
// address that is not a proxy (api/http/trusted_proxies.hpp). Every X-Forwarded-For header counts,
// in the order received (a proxy may add its own header instead of extending one).
std::string Service::ClientAddress(const httplib::Request& req) const {
  if (proxies_.empty()) return req.remote_addr;
  std::string forwarded;
  const std::size_t count = req.get_header_value_count("X-Forwarded-For");
  for (std::size_t i = 0; i < count; ++i)
    forwarded += (i ? "," : "") + req.get_header_value("X-Forwarded-For", i);
  return proxies_.ClientOf(req.remote_addr, forwarded);
}

// API keys (--api-key, --api-keys): every route but the health probe needs one; compared in
// constant time (api/http/api_keys.hpp). The client is the key's name, or without keys the address.
// Every credential presented must be valid: X-API-Key and Authorization: Bearer both given
// must name the same key (a client sending a wrong one beside a right one is misconfigured,
// and which one a proxy or a library adds is not ours to guess). Other schemes are no credential.
std::string Service::Authenticate(const httplib::Request& req, httplib::Response& res) {
  if (keys_.empty() || req.path == "/healthz") return "addr:" + ClientAddress(req);
  const std::optional<std::string> header = CredentialHeader(req, "X-API-Key");
  std::optional<std::string> bearer;
  if (const std::optional<std::string> auth = CredentialHeader(req, "Authorization"))
    // The auth scheme is case-insensitive (RFC 9110 11.1): "Bearer", "bearer", "BEARER".
    if (auth->size() > 7 && (*auth)[6] == ' ' && strncasecmp(auth->c_str(), "bearer", 6) == 0) bearer = auth->substr(7);
  if (!header && !bearer)
    throw Unauthorized(res, "this server needs an API key: 'Authorization: Bearer KEY' or 'X-API-Key: KEY'");
  const std::optional<std::string> by_header = header ? MatchApiKey(keys_, *header) : std::nullopt;
  const std::optional<std::string> by_bearer = bearer ? MatchApiKey(keys_, *bearer) : std::nullopt;
  if (header && !by_header)
    throw Unauthorized(res, std::string("the API key is not valid (X-API-Key") +
                                (bearer ? "; every key a request presents must be valid)" : ")"));
  if (bearer && !by_bearer)
    throw Unauthorized(res, std::string("the API key is not valid (Authorization: Bearer") +
                                (header ? "; every key a request presents must be valid)" : ")"));
  if (header && bearer && *header != *bearer)
    throw Unauthorized(res, "X-API-Key and Authorization: Bearer present two different keys: send one");
  return "key:" + (by_header ? *by_header : *by_bearer);
}

bool Service::MaySee(const std::string& client, const std::string& owner) const {
  if (keys_.empty() || client == owner) return true;
  return !options_.admin_key_name.empty() && client == "key:" + options_.admin_key_name;
}

void Service::Dispatch(const httplib::Request& req, httplib::Response& res) {
  const auto& routes = Routes();
  Call call(req, res, *this);
  std::string allow;
  const Route* route = nullptr;
  const std::string method = req.method == "HEAD" ? "GET" : req.method;
  std::vector<std::string> params;
  for (std::size_t i = 0; i < routes.size(); ++i) {
    if (!MatchTemplate(routes[i].path, req.path, params)) continue;
    if (method == routes[i].method) {
      route = &routes[i];
      t_route = static_cast<int>(i);
      call.params = params;
      break;
    }
    allow += (allow.empty() ? "" : ", ") + std::string(routes[i].method);
  }
  try {
    // CORS only when configured: the origin header on every answer, preflights answered here.
    if (!options_.cors_origin.empty()) {
      res.set_header("Access-Control-Allow-Origin", options_.cors_origin);
      res.set_header("Vary", "Origin");
      if (req.method == "OPTIONS" && req.has_header("Access-Control-Request-Method")) {
        res.set_header("Access-Control-Allow-Methods", allow.empty() ? "GET, POST, DELETE" : allow);  // the path's methods
        res.set_header("Access-Control-Allow-Headers", "Content-Type, Accept, Authorization, X-API-Key");
        res.set_header("Access-Control-Max-Age", "600");
        res.status = 204;
        return;
      }
    }
    call.client = Authenticate(req, res);
    if (!route) {
      if (!allow.empty()) {
        res.set_header("Allow", allow);
        throw ApiError(405, "method-not-allowed", "method not allowed",
                       req.method + " is not allowed on " + req.path + " (allowed: " + allow + ")");
      }
      throw NotFound("no route " + req.method + " " + req.path + " (GET / lists the endpoints)");
    }
    bool acceptable = true;
    call.out = Negotiate(req.get_header_value("Accept"), acceptable);
    call.deadline = std::chrono::steady_clock::now() +
                    std::chrono::microseconds(static_cast<long long>(options_.limits.compute_timeout_s * 1e6));
    t_deadline = call.deadline;
    t_timeout_s = options_.limits.compute_timeout_s;
    struct Reset {
      ~Reset() { t_deadline = std::chrono::steady_clock::time_point::max(); }
    } reset_deadline;
    route->handler(call);
    ScreenRanges(req, res, route);
  } catch (const ApiError& e) {
    SetProblem(res, e, req.path);
  } catch (const chaindyn::InvalidArgument& e) {
    SetProblem(res, Invalid("/" + PointerToken(e.argument()), e.what()), req.path);
  } catch (const chaindyn::NumericalError& e) {
    SetProblem(res, ApiError(422, "numerical-error", "numerical error", e.what()), req.path);
  } catch (const render::RenderTimeout&) {
    SetProblem(res, ComputeTimeout(options_.limits.compute_timeout_s), req.path);
  } catch (const render::TooManyTriangles& e) {
    SetProblem(res, TooManyTriangles(e.triangles(), e.limit()), req.path);
  } catch (const render::RenderProcessError& e) {
    // The renderer process failed twice under this picture (render/render_process.hpp); the
    // next picture starts a new one.
    ApiError problem(503, "renderer-unavailable", "renderer unavailable", e.what());
    problem.retry_after_s = 1;
    SetProblem(res, problem, req.path);
  } catch (const std::bad_alloc&) {
    SetProblem(res, ApiError(503, "out-of-memory", "out of memory", "the server ran out of memory for this request"),
               req.path);
  } catch (const std::exception& e) {
    SetProblem(res, ApiError(500, "internal", "internal error", e.what()), req.path);
  } catch (...) {
    SetProblem(res, ApiError(500, "internal", "internal error", "unknown exception"), req.path);
  }
}

std::string LogField(std::string_view text) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto b = static_cast<unsigned char>(ch);
    if (b > 0x20 && b < 0x7f && b != '\\') {
      out += ch;
    } else {
      out += "\\x";
      out += kHex[b >> 4];
      out += kHex[b & 15];
    }
  }
  if (out.empty()) out = "-";
  return out;
}

void Service::Log(const httplib::Request& req, const httplib::Response& res) {
  // An answer httplib gave before the screening (414, 416, 400) has neither a route nor the
  // screening's start time: the gate's start of the request stands for it.
  if (!GatedServer::Screened()) t_route = -1;
  const auto start = GatedServer::Screened() ? t_start : GatedServer::RequestStart();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  metrics_.Observe(t_route, res.status, secs);
  t_route = -1;
  if (!log_enabled_) return;
  // One write(2) per line: lines from different threads never interleave.
  char ts[32];
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  std::strftime(ts, sizeof ts, "%Y-%m-%dT%H:%M:%SZ", &tm);
  std::string line;
  line.reserve(128);
  line += ts;
  line += ' ';
  line += LogField(req.remote_addr);
  line += ' ';
  line += LogField(req.method);
  line += ' ';
  line += LogField(req.path);
  line += ' ';
  line += std::to_string(res.status);
  line += ' ';
  // an answer streamed by a content provider (a stored result) has its length there
  line += std::to_string(res.body.empty() ? res.content_length_ : res.body.size());
  line += ' ';
  char ms[32];
  std::snprintf(ms, sizeof ms, "%.3fms", secs * 1e3);
  line += ms;
  line += '\n';
  [[maybe_unused]] auto w = ::write(log_fd_, line.data(), line.size());
}

namespace {
// Answers `e` and closes the connection after it, for a request whose body is left unread: the
// unread bytes must never be taken for the next request on the connection (request smuggling).
// httplib 0.11 decides keep-alive before routing and offers no way to close; it does close when
// a content provider reports failure. So the problem document is sent by a provider that writes
// all of it and then returns false: the client gets the complete answer, then the connection
// closes (tests/api/bad_input_test.cpp, BadInputChunked).
void RefuseAndClose(httplib::Response& res, const ApiError& e, const std::string& path) {
  const auto body = std::make_shared<const std::string>(ProblemJson(e, path));
  res.status = e.status();
  res.set_header("Connection", "close");
  res.set_content_provider(body->size(), "application/problem+json",
                           [body](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                             sink.write(body->data() + offset, length);
                             return false;  // complete; false = close the connection
                           });
  t_streamed_problem = true;
}
}  // namespace

namespace {

// Before the body is read: the request's timing and route state reset, and its framing
// (Transfer-Encoding, Content-Length, Content-Encoding) screened; Handled when it is refused.
httplib::Server::HandlerResponse ScreenRequestHead(const httplib::Request& req, httplib::Response& res,
                                                   std::uint64_t max_body) {
  GatedServer::NoteScreened();
  t_start = std::chrono::steady_clock::now();
  t_route = -1;
  t_streamed_problem = false;
  t_gzip_body = false;
  // httplib 0.11 applies --max-body-bytes to a Content-Length body only: a chunked body is read
  // into memory whatever its size. This runs before the body is read, so a body without a
  // Content-Length is refused here.
  if (req.has_header("Transfer-Encoding")) {
    RefuseAndClose(res, ApiError(411, "length-required", "length required",
                                 "request bodies need a Content-Length header (Transfer-Encoding " +
                                     req.get_header_value("Transfer-Encoding") + " is not accepted)"),
                   req.path);
    return httplib::Server::HandlerResponse::Handled;
  }
  // httplib reads "Content-Length: abc" as 0 (the body is then parsed as the next request) and
  // "-1" or 20 digits as 2^64 - 1 (it waits for the read timeout, then answers 413); two
  // different lengths are the classic smuggling request. All are refused unread.
  if (req.has_header("Content-Length")) {
    const std::string cl = req.get_header_value("Content-Length");
    if (req.get_header_value_count("Content-Length") > 1 || cl.empty() || cl.size() > 19 ||
        cl.find_first_not_of("0123456789") != std::string::npos) {
      RefuseAndClose(res, Invalid("", "Content-Length must be given once, as a number of bytes (got \"" + cl + "\"" +
                                          (req.get_header_value_count("Content-Length") > 1 ? " and more" : "") + ")"),
                     req.path);
      return httplib::Server::HandlerResponse::Handled;
    }
    // httplib reads (and discards) a body over the limit before its 413, so that the client,
    // still sending, gets to see the answer; that holds a worker for as long as the client
    // sends. Beyond twice the limit the request is refused unread and the connection closed
    // (the client may then see a reset instead of the 413: it announced an absurd body).
    if (std::stoull(cl) / 2 > max_body) {
      ApiError e(413, "http-413", "payload too large",
                 "the request body (Content-Length " + cl + ") is larger than the limit (--max-body-bytes " +
                     std::to_string(max_body) + ")");
      e.limit_name = "max-body-bytes";
      e.limit_value = static_cast<double>(max_body);
      RefuseAndClose(res, e, req.path);
      return httplib::Server::HandlerResponse::Handled;
    }
    // httplib appends the body in 4 KB reads: room for all of it up front spares the string's
    // ~20 regrowths (a copy of everything read so far each, into fresh pages). The Request is
    // httplib's own non-const object; the handlers are given it as const.
    if (const std::uint64_t length = std::stoull(cl); length <= max_body)
      const_cast<httplib::Request&>(req).body.reserve(length);
    // httplib reads a body for POST, PUT, PATCH and DELETE only: a GET's is left on the
    // connection, which the gate then closes after the answer (never parsing those bytes); the
    // answer says so.
    if (std::stoull(cl) > 0 && req.method != "POST" && req.method != "PUT" && req.method != "PATCH" &&
        req.method != "DELETE")
      res.set_header("Connection", "close");
  }
  // httplib inflates a Content-Encoding: gzip body itself, without bound (a 200 KB body
  // becomes 200 MB). The header is taken off here, before the body is read, so httplib keeps
  // the body as sent and Call::RawBody() inflates it up to --max-body-bytes.
  if (req.has_header("Content-Encoding")) {
    const std::string ce = req.get_header_value("Content-Encoding");
    const bool gzip = strcasecmp(ce.c_str(), "gzip") == 0 || strcasecmp(ce.c_str(), "x-gzip") == 0;
    if ((!gzip && strcasecmp(ce.c_str(), "identity") != 0) || req.get_header_value_count("Content-Encoding") > 1 ||
        (gzip && req.is_multipart_form_data())) {
      RefuseAndClose(res, ApiError(415, "unsupported-media-type", "unsupported media type",
                                   "Content-Encoding " + ce + " is not accepted: send gzip or identity (gzip is "
                                   "not accepted for multipart bodies)"),
                     req.path);
      return httplib::Server::HandlerResponse::Handled;
    }
    t_gzip_body = gzip;
    const_cast<httplib::Request&>(req).headers.erase("Content-Encoding");
  }
  return httplib::Server::HandlerResponse::Unhandled;
}

}  // namespace

bool Service::CheapInFront(std::string_view content_type, std::string_view body) {
  if (body.empty()) return true;  // the health check
  Format in = Format::kJson;
  if (!content_type.empty() && !FormatFromMediaType(std::string(content_type), in)) return true;  // 415, cheaply
  try {
    const Document doc = Document::Parse(body, in, options_.limits.max_json_depth, 1u << 20);
    const Value* robot = doc.root().is_object() ? doc.root().find("robot") : nullptr;
    if (!robot || !robot->is_string()) return robot == nullptr;  // an inline URDF is parsed by a worker
    const RobotPtr r = robots_.Find(std::string(robot->str()));
    return !r || r->robot->model.dof() <= options_.limits.front_max_dof;
  } catch (const std::exception&) {
    return true;  // the 400 is cheap
  }
}

void Service::Attach(httplib::Server& server) {
  const Limits& l = options_.limits;
  if (auto* gated = dynamic_cast<GatedServer*>(&server))
    gated->set_front_filter([this](std::string_view, std::string_view content_type, std::string_view body) {
      return CheapInFront(content_type, body);
    });
  auto dispatch = [this](const httplib::Request& req, httplib::Response& res) { Dispatch(req, res); };
  // One catch-all per method: the route table does the matching (and 404/405 answers).
  server.Get(".*", dispatch);
  server.Post(".*", dispatch);
  server.Put(".*", dispatch);
  server.Patch(".*", dispatch);
  server.Delete(".*", dispatch);
  server.Options(".*", dispatch);
  server.set_pre_routing_handler([max_body = l.max_body_bytes](const httplib::Request& req, httplib::Response& res) {
    return ScreenRequestHead(req, res, max_body);
  });
  // httplib's own errors (413 body too large, 400 bad request line, ...) get a problem body too.
  const std::string slow_body = "the request body arrived too slowly: it must be complete within --body-timeout " +
                                std::to_string(l.body_timeout_s) + " s plus its bytes / --min-body-rate " +
                                std::to_string(l.min_body_rate) + " bytes/s";
  server.set_error_handler(httplib::Server::HandlerWithResponse([slow_body](const httplib::Request& req,
                                                                            httplib::Response& res) {
    // Error answers are whole: httplib would apply the request's ranges to them (a 404 sent
    // once per range).
    const_cast<httplib::Request&>(req).ranges.clear();
    // An answer before the screening (414, 416, 400 on a malformed head): the gate closes the
    // connection after it (gate.hpp), and the answer says so.
    if (!GatedServer::Screened() && !res.has_header("Connection")) res.set_header("Connection", "close");
    // (t_streamed_problem is this request's only once the screening reset it.)
    if (!res.body.empty() || (GatedServer::Screened() && t_streamed_problem))
      return httplib::Server::HandlerResponse::Unhandled;
    if (GatedServer::BodyTooSlow()) {  // the front cut the body (gate.hpp): the connection closes
      res.status = 408;
      res.set_header("Connection", "close");
      SetProblem(res, ApiError(408, "http-408", StatusTitle(408), slow_body), req.path);
      return httplib::Server::HandlerResponse::Handled;
    }
    std::string detail = StatusTitle(res.status);
    if (res.status == 413) detail = "the request body is larger than the limit (--max-body-bytes)";
    if (res.status == 400 && req.is_multipart_form_data())
      detail = "the multipart body could not be read: malformed, or more than the 1024 parts httplib reads";
    SetProblem(res, ApiError(res.status, "http-" + std::to_string(res.status), StatusTitle(res.status), detail),
               req.path);
    return httplib::Server::HandlerResponse::Handled;
  }));
  server.set_exception_handler([](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) {
    std::string what = "unknown exception";
    try {
      if (ep) std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    SetProblem(res, ApiError(500, "internal", "internal error", what), req.path);
  });
  server.set_logger([this](const httplib::Request& req, const httplib::Response& res) { Log(req, res); });
  server.set_tcp_nodelay(true);
  server.set_keep_alive_max_count(l.keep_alive_max);
  server.set_keep_alive_timeout(l.keep_alive_timeout_s);
  server.set_read_timeout(l.read_timeout_s, 0);
  server.set_write_timeout(l.write_timeout_s, 0);
  server.set_payload_max_length(l.max_body_bytes);
}

}  // namespace chaindyn::api
