// chaindyn/api/http/service.hpp — the HTTP service: one route table, one dispatcher, one error path.
//
// Service owns the robots, the result store and the metrics; Attach() installs it on an
// httplib::Server (limits, timeouts, TCP_NODELAY, keep-alive, logger, exception handler).
// Every route is one Route of Routes() (api/route.hpp, defined by family in api/endpoints/):
// the dispatcher, the OpenAPI document, the index page and their tests all read that table.
// Handlers are thin: read the request into a typed struct (api/wire/request.hpp), call core,
// write the answer (api/wire/writer.hpp).
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "api/http/api_keys.hpp"
#include "api/http/background.hpp"
#include "api/http/trusted_proxies.hpp"
#include "api/limits.hpp"
#include "api/http/metrics.hpp"
#include "api/storage/robots.hpp"
#include "api/route.hpp"

namespace httplib {
class Server;
}  // namespace httplib

namespace chaindyn::api {

class ResultStore;

class Service {
 public:
  explicit Service(Options options);
  ~Service();

  // Loads the bundled robots (returns load problems, to log) and prepares the data dir.
  std::vector<std::string> Start();
  // Installs routes, limits and handlers on `server` (call once, before listen).
  void Attach(httplib::Server& server);

  const Options& options() const { return options_; }
  const Limits& limits() const { return options_.limits; }
  RobotRegistry& robots() { return robots_; }
  ResultStore& store() { return *store_; }
  Metrics& metrics() { return metrics_; }
  // Threads for speculative work (frames drawn ahead), one per core; made on first use.
  BackgroundPool& background();

  // The robot a query names: "robot": "ur5" or "robot": {"urdf": "<robot ...>"}. Throws 400/404.
  RobotPtr ResolveRobot(const Value* robot, const std::string& pointer);

  void Dispatch(const httplib::Request& req, httplib::Response& res);

  // With API keys, results, jobs and uploaded robots belong to their key's name: true if
  // `client` (Call::client) may see or delete what `owner` holds, i.e. keys are off, it is its
  // own, or `client` is the --admin-key-name key. Others are answered 404, as for an unknown id.
  bool MaySee(const std::string& client, const std::string& owner) const;

 private:
  void Log(const httplib::Request& req, const httplib::Response& res);
  // 401 without a valid key (when keys are in use); returns the request's client (Call::client).
  std::string Authenticate(const httplib::Request& req, httplib::Response& res);
  std::string ClientAddress(const httplib::Request& req) const;
  // GatedServer's front filter: a one-state request on a robot of at most --front-max-dof joints.
  bool CheapInFront(std::string_view content_type, std::string_view body);
  Options options_;
  std::vector<ApiKey> keys_;  // --api-key (named "api-key") and the keys of --api-keys
  TrustedProxies proxies_;    // --trusted-proxies
  RobotRegistry robots_;
  std::unique_ptr<ResultStore> store_;
  Metrics metrics_;
  int log_fd_ = 2;
  bool log_enabled_ = true;
  std::once_flag background_once_;
  std::unique_ptr<BackgroundPool> background_;  // its tasks use the members above: destroyed first
};

// A field of the access log: bytes outside printable ASCII, space and backslash as \xHH, so a
// logged field never ends the line, splits into two fields, or sends a terminal escape;
// empty as "-". One request is one line.
std::string LogField(std::string_view text);

// The problem document for an ApiError, written into res.
class ApiError;
void SetProblem(httplib::Response& res, const ApiError& e, std::string_view instance = {});

}  // namespace chaindyn::api
