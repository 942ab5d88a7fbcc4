// chaindyn/api/endpoints/openapi.cpp — the OpenAPI 3.1 document, assembled from the route table.
//
// Paths come from Routes(), each operation from its route's fragment (Route::operation),
// components from the families' schemas: a route cannot be served without being documented.
// What every route shares is added here: summary, operationId, path parameters, and the
// problem responses (400/413/415 for a body, 404 for a path parameter or a body, 500).
#include "api/endpoints/openapi.hpp"

#include <algorithm>

#include "api/route.hpp"

namespace chaindyn::api {

namespace openapi {

json Ref(const std::string& name) { return {{"$ref", "#/components/schemas/" + name}}; }
json Vec(const std::string& what) {
  return {{"type", "array"}, {"items", {{"type", "number"}}}, {"description", what}};
}
json Vec6(const std::string& what) {
  return {{"type", "array"}, {"items", {{"type", "number"}}}, {"minItems", 6}, {"maxItems", 6},
          {"description", what}};
}
json Rows(const std::string& what) { return {{"type", "array"}, {"items", Vec("row")}, {"description", what}}; }
json Obj(json props, std::vector<std::string> required) {
  json o = {{"type", "object"}, {"properties", props}, {"additionalProperties", false}};
  if (!required.empty()) o["required"] = required;
  return o;
}

json QueryBody(json common, json state, std::vector<std::string> required_state) {
  json single = common;
  for (auto it = state.begin(); it != state.end(); ++it) single[it.key()] = it.value();
  json batch = common;
  batch["states"] = {{"type", "array"}, {"items", Obj(state, required_state)},
                     {"description", "a batch: answered as {\"results\": [...]} in the same order"}};
  std::vector<std::string> req_single = required_state;
  req_single.push_back("robot");
  return {{"oneOf", {Obj(single, req_single), Obj(batch, {"robot", "states"})}}};
}

json QueryAnswer(json result) {
  return {{"oneOf", {result, Obj({{"results", {{"type", "array"}, {"items", result}}}}, {"results"})}}};
}

json Content(const json& schema, bool binary_formats) {
  json c = {{"application/json", {{"schema", schema}}}};
  if (binary_formats) {
    c["application/cbor"] = {{"schema", schema}};
    c["application/msgpack"] = {{"schema", schema}};
  }
  return c;
}

json ProblemResponse(const std::string& d, const std::vector<std::string>& types, bool retry_after) {
  json urns = json::array();
  for (const auto& t : types) urns.push_back("urn:chaindyn:problem:" + t);
  const json schema = {{"allOf", {Ref("Problem"), {{"properties", {{"type", {{"enum", urns}}}}}}}}};
  json r = {{"description", d},
            {"x-problem-types", types},
            {"content", {{"application/problem+json", {{"schema", schema}}}}}};
  if (retry_after)
    r["headers"]["Retry-After"] = {{"description", "seconds until a retry may succeed"},
                                   {"schema", {{"type", "string"}}}};
  return r;
}

json JsonRequestBody(const json& schema) { return {{"required", true}, {"content", Content(schema)}}; }
json JsonOk(const json& schema) { return {{"description", "OK"}, {"content", Content(schema)}}; }
json MediaOk(const std::string& description, const std::string& media_type) {
  return {{"description", description}, {"content", {{media_type, json::object()}}}};
}

json RobotField() {
  return {{"oneOf", {{{"type", "string"}, {"description", "a robot name (GET /robots)"}},
                     Obj({{"urdf", {{"type", "string"}, {"description", "URDF XML text"}}}}, {"urdf"})}}};
}
json LoadFields() {
  return {{"robot", RobotField()},
          {"gravity", Vec("g in the base frame (m/s^2), 3 entries; default the robot's, [0, 0, -9.81]")},
          {"f_tip", Vec6("wrench the end-effector applies to the environment, in the tip frame: "
                         "(m, f), moment first (N m, N); default 0")},
          {"tip_frame", {{"type", "string"}, {"description", "frame {n+1} of f_tip; default the robot's tip"}}}};
}
json JointVector(const std::string& what) { return Vec(what + ", n entries"); }
json FrameField() { return {{"type", "string"}, {"description", "frame name; default the tip frame"}}; }

}  // namespace openapi

namespace {

using openapi::json;
using openapi::ProblemResponse;

// One operation: the route's fragment plus what every route shares.
json Operation(const Route& r, const Limits& l) {
  std::string method = r.method;
  for (auto& c : method) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const std::string path = r.path;
  json fragment = r.operation ? r.operation(l) : json::object();
  json op = {{"summary", r.summary}, {"operationId", method + path}};
  json params = json::array();
  for (const char* p : {"name", "id", "k"})
    if (path.find(std::string("{") + p + "}") != std::string::npos)
      params.push_back({{"name", p}, {"in", "path"}, {"required", true}, {"schema", {{"type", "string"}}}});
  if (fragment.contains("parameters"))
    for (const json& p : fragment["parameters"]) params.push_back(p);
  if (!params.empty()) op["parameters"] = params;
  if (fragment.contains("requestBody")) op["requestBody"] = fragment["requestBody"];
  json responses = fragment.value("responses", json::object());
  // The errors every route shares; a route's own fragment may list more types for a status.
  auto add = [&](int status, const std::string& description, std::vector<std::string> types, bool retry = false) {
    const std::string key = std::to_string(status);
    if (responses.contains(key)) {
      json& have = responses[key];
      for (const json& t : have.value("x-problem-types", json::array())) types.push_back(t.get<std::string>());
      std::sort(types.begin(), types.end());
      types.erase(std::unique(types.begin(), types.end()), types.end());
      retry = retry || (have.contains("headers") && have["headers"].contains("Retry-After"));
      responses[key] = ProblemResponse(have.value("description", description), types, retry);
    } else {
      responses[key] = ProblemResponse(description, types, retry);
    }
  };
  const bool body = method == "post";
  add(400, "invalid request; `pointer` names the field (query parameter: the empty pointer)",
      body ? std::vector<std::string>{"invalid-request", "limit-exceeded", "http-400"}
           : std::vector<std::string>{"invalid-request", "http-400"});
  if (path != "/healthz") {
    add(401, "this server needs an API key (--api-key): 'Authorization: Bearer KEY' or 'X-API-Key: KEY'",
        {"unauthorized"});
    responses["401"]["headers"]["WWW-Authenticate"] = {{"description", "Bearer"}, {"schema", {{"type", "string"}}}};
  }
  if (body) {
    add(408, "the body arrived too slowly (--body-timeout, --min-body-rate)", {"http-408"});
    add(411, "a Transfer-Encoding body: send Content-Length", {"length-required"});
    add(413, "body larger than " + std::to_string(l.max_body_bytes) + " bytes (--max-body-bytes), or the answer "
             "larger than --max-response-bytes",
        {"http-413", "response-too-large"});
    add(415, "unsupported Content-Type or Content-Encoding", {"unsupported-media-type"});
    add(422, "the numbers overflowed a double", {"numerical-error"});
  }
  if (path.find('{') != std::string::npos || body) add(404, "unknown robot, simulation or frame", {"not-found"});
  add(414, "the request line is too long", {"http-414"});
  add(416, "a Range header that cannot be served: ranges are honoured only on a stored result and a frame (at most "
           "4, non-overlapping); a Range the HTTP library cannot parse is answered before the route",
      {"range-not-satisfiable", "http-416"});
  add(431, "the request headers are too large", {"http-431"});
  add(500, "unexpected error (never a crash)", {"internal"});
  add(503, "the compute deadline (--compute-timeout) passed, or memory ran out", {"timeout", "out-of-memory"});
  op["responses"] = responses;
  return op;
}

json ProblemSchema() {
  using openapi::Obj;
  return Obj({{"type", {{"type", "string"}}}, {"title", {{"type", "string"}}}, {"status", {{"type", "integer"}}},
              {"detail", {{"type", "string"}}},
              {"pointer", {{"type", "string"}, {"description", "JSON pointer (RFC 6901) to the failing field"}}},
              {"instance", {{"type", "string"}}},
              {"limit", Obj({{"name", {{"type", "string"}}}, {"value", {{"type", "number"}}}})},
              {"client", {{"type", "string"}, {"description", "over a per-client share: whose (key:NAME | addr:ADDRESS)"}}},
              {"used", {{"type", "integer"}, {"description", "what the client holds"}}},
              {"asked", {{"type", "integer"}, {"description", "what this request asked for"}}},
              {"cap", {{"type", "integer"}, {"description", "the client's share"}}}},
             {"type", "title", "status", "detail"});
}

}  // namespace

std::string OpenApiJson(const Options& options) {
  const Limits& l = options.limits;
  json paths = json::object();
  for (const Route& r : Routes()) {
    std::string method = r.method;
    for (auto& c : method) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    paths[r.path][method] = Operation(r, l);
  }
  json schemas = {{"Problem", ProblemSchema()}};
  for (const EndpointFamily& f : Families())
    if (f.schemas) f.schemas(schemas, l);
  json doc = {{"openapi", "3.1.0"},
              {"info", {{"title", "chaindyn"},
                        {"version", "0.1.0"},
                        {"description", "Robot dynamics (Modern Robotics, Lynch & Park) as a service. SI units, radians. "
                                        "Twists V = (omega, v) and wrenches F = (m, f) are ANGULAR FIRST. gravity is in the "
                                        "base frame; f_tip is the wrench the end-effector applies to the environment, in "
                                        "the tip frame. Errors are RFC 9457 problem documents with a JSON pointer."}}},
              {"paths", paths},
              // Answers no operation gives: an unknown path (404), a method the path lacks (405,
              // with Allow), or a request the HTTP layer refuses before routing.
              {"x-unrouted-statuses", {400, 401, 404, 405, 408, 411, 413, 414, 415, 431}},
              {"components", {{"schemas", schemas}}}};
  return doc.dump();
}

}  // namespace chaindyn::api
