// chaindyn/api/endpoints/openapi.cpp — the OpenAPI 3.1 document, assembled from the route table.
//
// Paths come from Routes(), each operation from its route's fragment (Route::operation),
// components from the families' schemas: a route cannot be served without being documented.
// What every route shares is added here: summary, operationId, path parameters, and the
// problem responses (400/413/415 for a body, 404 for a path parameter or a body, 500).
#include "api/endpoints/openapi.hpp"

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

json ProblemResponse(const std::string& d) {
  return {{"description", d}, {"content", {{"application/problem+json", {{"schema", Ref("Problem")}}}}}};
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
  if (method == "post") {
    responses["400"] = ProblemResponse("invalid request; `pointer` names the field");
    responses["413"] = ProblemResponse("body larger than " + std::to_string(l.max_body_bytes) + " bytes");
    responses["415"] = ProblemResponse("unsupported Content-Type");
  }
  if (path.find('{') != std::string::npos || method == "post")
    responses["404"] = ProblemResponse("unknown robot, simulation or frame");
  responses["500"] = ProblemResponse("unexpected error (never a crash)");
  op["responses"] = responses;
  return op;
}

json ProblemSchema() {
  using openapi::Obj;
  return Obj({{"type", {{"type", "string"}}}, {"title", {{"type", "string"}}}, {"status", {{"type", "integer"}}},
              {"detail", {{"type", "string"}}},
              {"pointer", {{"type", "string"}, {"description", "JSON pointer (RFC 6901) to the failing field"}}},
              {"instance", {{"type", "string"}}},
              {"limit", Obj({{"name", {{"type", "string"}}}, {"value", {{"type", "number"}}}})}},
             {"title", "status"});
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
              {"components", {{"schemas", schemas}}}};
  return doc.dump();
}

}  // namespace chaindyn::api
