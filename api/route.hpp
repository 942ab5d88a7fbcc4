// chaindyn/api/route.hpp — a route: what the dispatcher, /openapi.json and the index page
// know about one endpoint, and the Call a handler answers.
//
// Every route is one Route value in its family's file under api/endpoints/ (meta, robots,
// dynamics, simulations, render). Routes() joins the families in a fixed order; the
// dispatcher matches against it, OpenApiJson() documents it and GET / lists it, so a route
// cannot be served without its summary, schema and example.
#pragma once

#include <chrono>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "api/limits.hpp"
#include "api/wire/value.hpp"
#include "api/wire/writer.hpp"

namespace httplib {
struct Request;
struct Response;
}  // namespace httplib

namespace chaindyn::api {

class Service;

// One request being answered.
struct Call {
  Call(const httplib::Request& rq, httplib::Response& rs, Service& sv) : req(rq), res(rs), service(sv) {}
  const httplib::Request& req;
  httplib::Response& res;
  Service& service;
  std::vector<std::string> params;  // path parameters, in template order
  Format out = Format::kJson;       // from Accept
  // Whom the request's results and uploads are attributed to: "key:NAME" (the API key's name)
  // when keys are in use, else "addr:ADDRESS" (the peer address, as the access log and the
  // per-address caps of api/http/gate.hpp see it).
  std::string client;
  std::chrono::steady_clock::time_point deadline;

  // The decoded body (JSON, CBOR or MessagePack by Content-Type). Throws 400/415.
  const Value& Body();
  // The body's bytes, inflated when the request says Content-Encoding: gzip (at most
  // --max-body-bytes inflated: 413 beyond). Throws 400/413.
  std::string_view RawBody();
  // Sends what the writer holds (its content type) with `status`.
  void Reply(Writer& w, int status = 200);
  void ReplyText(std::string body, const char* content_type, int status = 200);
  // A writer in the negotiated format, with room reserved.
  // A CBOR answer to a request that sent typed arrays (RFC 8746) writes its arrays as them.
  Writer MakeWriter(std::size_t reserve = 512) const {
    Writer w(out, reserve);
    w.set_typed_arrays(doc_ && doc_->typed_arrays());
    return w;
  }
  // Throws 503 "timeout" once the compute deadline has passed.
  void CheckDeadline() const;
  // Throws 413 "response-too-large" (at `pointer`, `what` the answer) if an answer of `numbers`
  // doubles plus `other_bytes` would exceed --max-response-bytes in the negotiated format.
  void CheckResponseSize(double numbers, const std::string& pointer, const std::string& what,
                         double other_bytes = 0) const;

 private:
  std::optional<Document> doc_;
  std::optional<std::string> inflated_;
};

using Handler = void (*)(Call&);
// The route's part of its OpenAPI operation object: "requestBody", extra "parameters" (after
// the path parameters) and its success "responses". OpenApiJson() adds the summary, the
// operationId, the path parameters and the error responses every route shares.
using OperationFn = nlohmann::json (*)(const Limits&);

struct Route {
  const char* method;     // "GET", "POST", "DELETE"
  const char* path;       // OpenAPI path template, e.g. "/simulations/{id}/frames/{k}.png"
  Handler handler;
  const char* summary;    // one line, also on GET /
  const char* example;    // a copy-paste command for GET /; BASE stands for the server's URL
  OperationFn operation;  // the OpenAPI fragment of this route
  // The gate's front thread may answer the route itself (api/http/gate.hpp): its single-state
  // requests are microseconds of work on a robot in memory, never a disk or a renderer. The
  // front answers them only when small (no "states" batch, a body of at most a few KB).
  bool front_may_answer = false;
};

// The value of Route::front_may_answer that says yes, so a row reads as what it means.
inline constexpr bool kFrontMayAnswer = true;

// One family of endpoints (one file under api/endpoints/): its routes, in the order GET /
// lists them, and the OpenAPI component schemas its routes refer to ("#/components/schemas/X").
struct EndpointFamily {
  const char* name;
  const std::vector<Route>& (*routes)();
  void (*schemas)(nlohmann::json& components, const Limits&);
};

// The families, in order (api/endpoints/families.cpp).
const std::vector<EndpointFamily>& Families();
// Every route of the API: the routes of Families(), in order.
const std::vector<Route>& Routes();

// The OpenAPI 3.1 document of Routes() (api/endpoints/openapi.cpp).
std::string OpenApiJson(const Options& options);

}  // namespace chaindyn::api
