// chaindyn/api/service.hpp — the HTTP service: one route table, one dispatcher, one error path.
//
// Service owns the robots, the result store and the metrics; Attach() installs it on an
// httplib::Server (limits, timeouts, TCP_NODELAY, keep-alive, logger, exception handler).
// Every route is one row of Routes(): the dispatcher, the OpenAPI document and its test all
// read that table. Handlers are thin: read the request (api/request.hpp), call core,
// write the answer (api/writer.hpp).
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "api/limits.hpp"
#include "api/metrics.hpp"
#include "api/robots.hpp"
#include "api/value.hpp"
#include "api/writer.hpp"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace chaindyn::api {

class Service;
class ResultStore;

// One request being answered.
struct Call {
  Call(const httplib::Request& rq, httplib::Response& rs, Service& sv) : req(rq), res(rs), service(sv) {}
  const httplib::Request& req;
  httplib::Response& res;
  Service& service;
  std::vector<std::string> params;  // path parameters, in template order
  Format out = Format::kJson;       // from Accept
  std::chrono::steady_clock::time_point deadline;

  // The decoded body (JSON, CBOR or MessagePack by Content-Type). Throws 400/415.
  const Value& Body();
  // Sends what the writer holds (its content type) with `status`.
  void Reply(Writer& w, int status = 200);
  void ReplyText(std::string body, const char* content_type, int status = 200);
  // A writer in the negotiated format, with room reserved.
  Writer MakeWriter(std::size_t reserve = 512) const { return Writer(out, reserve); }
  // Throws 503 "timeout" once the compute deadline has passed.
  void CheckDeadline() const;

 private:
  std::optional<Document> doc_;
};

using Handler = void (*)(Call&);

struct Route {
  const char* method;   // "GET", "POST", "DELETE"
  const char* path;     // OpenAPI path template, e.g. "/simulations/{id}/frames/{k}.png"
  Handler handler;
  const char* summary;  // one line, also on GET /
};

// Every route of the API (the one place that registers them).
const std::vector<Route>& Routes();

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

  // The robot a query names: "robot": "ur5" or "robot": {"urdf": "<robot ...>"}. Throws 400/404.
  RobotPtr ResolveRobot(const Value* robot, const std::string& pointer);

  void Dispatch(const httplib::Request& req, httplib::Response& res);

 private:
  void Log(const httplib::Request& req, const httplib::Response& res);
  Options options_;
  RobotRegistry robots_;
  std::unique_ptr<ResultStore> store_;
  Metrics metrics_;
  int log_fd_ = 2;
  bool log_enabled_ = true;
};

// The problem document for an ApiError, written into res.
class ApiError;
void SetProblem(httplib::Response& res, const ApiError& e, std::string_view instance = {});

// Route handlers (each in its own handlers_*.cpp).
namespace handlers {
void Index(Call&);
void Healthz(Call&);
void Metrics(Call&);
void OpenApi(Call&);
void ListRobots(Call&);
void GetRobot(Call&);
void GetRobotUrdf(Call&);
void UploadRobot(Call&);
void DeleteRobot(Call&);
void InverseDynamics(Call&);
void MassMatrix(Call&);
void ForwardDynamics(Call&);
void BiasForces(Call&);
void ForwardKinematics(Call&);
void Jacobian(Call&);
void InverseKinematics(Call&);
void Simulate(Call&);
void GetSimulation(Call&);
void GetFrame(Call&);
void GetPlot(Call&);
void GetView(Call&);
void Render(Call&);
}  // namespace handlers

// The OpenAPI 3.1 document (api/openapi.cpp).
std::string OpenApiJson(const Options& options);

}  // namespace chaindyn::api
