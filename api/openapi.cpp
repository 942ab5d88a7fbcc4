// chaindyn/api/openapi.cpp — the OpenAPI 3.1 document. Paths come from the route table
// (Routes()), so a route cannot be served without being documented; the request and response
// schemas of each route are listed here by "METHOD path". A test checks both directions.
#include <map>
#include <nlohmann/json.hpp>

#include "api/service.hpp"

namespace chaindyn::api {

namespace {

using nlohmann::json;

json Ref(const std::string& name) { return {{"$ref", "#/components/schemas/" + name}}; }
json Vec(const std::string& what) {
  return {{"type", "array"}, {"items", {{"type", "number"}}}, {"description", what}};
}
json Vec6(const std::string& what) {
  return {{"type", "array"}, {"items", {{"type", "number"}}}, {"minItems", 6}, {"maxItems", 6},
          {"description", what}};
}
json Rows(const std::string& what) { return {{"type", "array"}, {"items", Vec("row")}, {"description", what}}; }
json Obj(json props, std::vector<std::string> required = {}) {
  json o = {{"type", "object"}, {"properties", props}, {"additionalProperties", false}};
  if (!required.empty()) o["required"] = required;
  return o;
}

// A query body: the single-state fields at the top level, or a batch under "states".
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

json Content(const json& schema, bool binary_formats = true) {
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

}  // namespace

std::string OpenApiJson(const Options& options) {
  const Limits& l = options.limits;
  const json robot = {{"oneOf", {{{"type", "string"}, {"description", "a robot name (GET /robots)"}},
                                 Obj({{"urdf", {{"type", "string"}, {"description", "URDF XML text"}}}}, {"urdf"})}}};
  const json loads = {{"robot", robot},
                      {"gravity", Vec("g in the base frame (m/s^2), 3 entries; default the robot's, [0, 0, -9.81]")},
                      {"f_tip", Vec6("wrench the end-effector applies to the environment, in the tip frame: "
                                     "(m, f), moment first (N m, N); default 0")},
                      {"tip_frame", {{"type", "string"}, {"description", "frame {n+1} of f_tip; default the robot's tip"}}}};
  const json q = Vec("joint positions (rad | m), n entries");
  const json qd = Vec("joint velocities (rad/s | m/s), n entries");
  const json qdd = Vec("joint accelerations (rad/s^2 | m/s^2), n entries");
  const json tau = Vec("joint torques/forces (N m | N), n entries");
  const json frame = {{"type", "string"}, {"description", "frame name; default the tip frame"}};

  std::map<std::string, std::pair<json, json>> io;  // "METHOD path" -> (request schema, 200 response schema)
  json id_common = loads;
  id_common["explain"] = {{"type", "boolean"}, {"description", "also return every term of the recursion per link"}};
  io["POST /inverse-dynamics"] = {
      QueryBody(id_common, {{"q", q}, {"qd", qd}, {"qdd", qdd}, {"f_tip", loads["f_tip"]}}, {"q", "qd", "qdd"}),
      QueryAnswer(Obj({{"tau", tau}, {"links", {{"type", "array"}, {"items", Ref("LinkTerms")}}}}, {"tau"}))};
  io["POST /mass-matrix"] = {QueryBody({{"robot", robot}}, {{"q", q}}, {"q"}),
                             QueryAnswer(Obj({{"mass_matrix", Rows("M(q), n x n, row-major")}}, {"mass_matrix"}))};
  io["POST /forward-dynamics"] = {
      QueryBody(loads, {{"q", q}, {"qd", qd}, {"tau", tau}, {"f_tip", loads["f_tip"]}}, {"q", "qd", "tau"}),
      QueryAnswer(Obj({{"qdd", qdd}}, {"qdd"}))};
  io["POST /bias-forces"] = {
      QueryBody(loads, {{"q", q}, {"qd", qd}, {"f_tip", loads["f_tip"]}}, {"q", "qd"}),
      QueryAnswer(Obj({{"c", Vec("c(q, qd): VelQuadraticForces")}, {"g", Vec("g(q): GravityForces")},
                       {"jt_f", Vec("J^T(q) F_tip: EndEffectorForces")}},
                      {"c", "g", "jt_f"}))};
  json fk_common = {{"robot", robot}, {"frame", frame}};
  io["POST /forward-kinematics"] = {
      QueryBody(fk_common, {{"q", q}, {"frame", frame}}, {"q"}),
      QueryAnswer(Obj({{"frame", {{"type", "string"}}}, {"transform", Rows("4 x 4 pose T_{0,frame} in the base frame")}},
                      {"frame", "transform"}))};
  json jac_common = fk_common;
  jac_common["kind"] = {{"enum", {"space", "body"}}, {"default", "space"}};
  io["POST /jacobian"] = {
      QueryBody(jac_common, {{"q", q}, {"frame", frame}}, {"q"}),
      QueryAnswer(Obj({{"frame", {{"type", "string"}}}, {"kind", {{"type", "string"}}},
                       {"jacobian", Rows("6 x n; rows 0-2 angular, 3-5 linear")}},
                      {"jacobian"}))};
  json ik_common = fk_common;
  ik_common["kind"] = {{"enum", {"space", "body"}}, {"default", "body"}};
  ik_common["eomg"] = {{"type", "number"}, {"default", 1e-6}, {"description", "angular tolerance (rad)"}};
  ik_common["ev"] = {{"type", "number"}, {"default", 1e-6}, {"description", "linear tolerance (m)"}};
  ik_common["max_iterations"] = {{"type", "integer"}, {"default", 100}, {"maximum", l.max_ik_iterations}};
  ik_common["damping"] = {{"type", "number"}, {"default", 0}};
  ik_common["clamp_to_limits"] = {{"type", "boolean"}, {"default", false}};
  io["POST /inverse-kinematics"] = {
      QueryBody(ik_common, {{"target", Rows("4 x 4 target pose of the frame")}, {"q0", q}, {"frame", frame}},
                {"target"}),
      QueryAnswer(Obj({{"q", q}, {"success", {{"type", "boolean"}}}, {"iterations", {{"type", "integer"}}},
                       {"error_omega", {{"type", "number"}}}, {"error_v", {{"type", "number"}}},
                       {"frame", {{"type", "string"}}}},
                      {"q", "success"}))};
  json sim = loads;
  sim["q0"] = q;
  sim["qd0"] = Vec("initial joint velocities; default 0");
  sim["dt"] = {{"type", "number"}, {"exclusiveMinimum", 0}, {"description", "time step (s)"}};
  sim["steps"] = {{"type", "integer"}, {"minimum", 0}, {"description", "steps (or give duration); steps * dof <= " + std::to_string(l.max_steps_dof)}};
  sim["duration"] = {{"type", "number"}, {"minimum", 0}, {"description", "seconds (or give steps)"}};
  sim["integrator"] = {{"enum", {"euler", "semi_implicit_euler", "rk4"}}, {"default", "euler"}};
  sim["record_every"] = {{"type", "integer"}, {"minimum", 1}, {"default", 1}};
  sim["joint_friction"] = {{"type", "boolean"}, {"default", true}};
  sim["torques"] = Ref("Torques");
  sim["render"] = Ref("RenderRequest");
  io["POST /simulate"] = {Obj(sim, {"robot", "q0", "dt"}), Ref("Simulation")};
  io["GET /simulations/{id}"] = {nullptr, Ref("Simulation")};
  json render = {{"robot", robot}, {"q", q}, {"width", {{"type", "integer"}, {"default", 640}}},
                 {"height", {{"type", "integer"}, {"default", 480}}}, {"camera", Ref("Camera")},
                 {"grid", {{"type", "boolean"}, {"default", true}}}, {"triads", {{"type", "boolean"}, {"default", false}}}};
  io["POST /render"] = {Obj(render, {"robot", "q"}), nullptr};
  io["GET /robots"] = {nullptr, Obj({{"robots", {{"type", "array"}, {"items", Ref("RobotSummary")}}}})};
  io["GET /robots/{name}"] = {nullptr, Ref("Robot")};
  io["GET /healthz"] = {nullptr, Obj({{"status", {{"type", "string"}}}, {"robots", {{"type", "integer"}}}})};

  json paths = json::object();
  for (const Route& r : Routes()) {
    std::string method = r.method;
    for (auto& c : method) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const std::string key = std::string(r.method) + " " + r.path;
    json op = {{"summary", r.summary}, {"operationId", method + std::string(r.path)}};
    json params = json::array();
    for (const char* p : {"name", "id", "k"})
      if (std::string(r.path).find(std::string("{") + p + "}") != std::string::npos)
        params.push_back({{"name", p}, {"in", "path"}, {"required", true}, {"schema", {{"type", "string"}}}});
    if (key == "POST /robots")
      params.push_back({{"name", "name"}, {"in", "query"}, {"required", true}, {"schema", {{"type", "string"}, {"pattern", "^[A-Za-z0-9_-][A-Za-z0-9_.-]{0,63}$"}}}});
    if (!params.empty()) op["parameters"] = params;
    json responses = json::object();
    auto it = io.find(key);
    if (it != io.end() && !it->second.first.is_null())
      op["requestBody"] = {{"required", true}, {"content", Content(it->second.first)}};
    if (it != io.end() && !it->second.second.is_null())
      responses["200"] = {{"description", "OK"}, {"content", Content(it->second.second)}};
    else if (key == "POST /render" || key == "GET /simulations/{id}/frames/{k}.png")
      responses["200"] = {{"description", "PNG image"}, {"content", {{"image/png", json::object()}}}};
    else if (key == "GET /simulations/{id}/plot.svg")
      responses["200"] = {{"description", "SVG"}, {"content", {{"image/svg+xml", json::object()}}}};
    else if (key == "GET /" || key == "GET /simulations/{id}/view")
      responses["200"] = {{"description", "HTML"}, {"content", {{"text/html", json::object()}}}};
    else if (key == "GET /robots/{name}/urdf")
      responses["200"] = {{"description", "URDF"}, {"content", {{"application/xml", json::object()}}}};
    else if (key == "GET /metrics")
      responses["200"] = {{"description", "Prometheus text format 0.0.4"}, {"content", {{"text/plain", json::object()}}}};
    else if (key == "GET /openapi.json")
      responses["200"] = {{"description", "this document"}, {"content", {{"application/json", json::object()}}}};
    else if (key == "POST /robots") {
      op["requestBody"] = {{"required", true},
                           {"content", {{"application/xml", {{"schema", {{"type", "string"}}}}},
                                        {"multipart/form-data", {{"schema", {{"type", "object"}, {"properties", {{"urdf", {{"type", "string"}}}}}, {"required", {"urdf"}}}}}}}}};
      responses["201"] = {{"description", "stored"}, {"content", Content(Ref("Robot"), false)}};
      responses["409"] = ProblemResponse("the name exists (or is a bundled robot)");
    } else if (key == "DELETE /robots/{name}") {
      responses["204"] = {{"description", "deleted"}};
      responses["409"] = ProblemResponse("bundled robots cannot be deleted");
    } else
      responses["200"] = {{"description", "OK"}};
    if (std::string(r.method) == "POST") {
      responses["400"] = ProblemResponse("invalid request; `pointer` names the field");
      responses["413"] = ProblemResponse("body larger than " + std::to_string(l.max_body_bytes) + " bytes");
      responses["415"] = ProblemResponse("unsupported Content-Type");
    }
    if (std::string(r.path).find('{') != std::string::npos || std::string(r.method) == "POST")
      responses["404"] = ProblemResponse("unknown robot, simulation or frame");
    responses["500"] = ProblemResponse("unexpected error (never a crash)");
    op["responses"] = responses;
    paths[r.path][method] = op;
  }

  json schemas = {
      {"Problem", Obj({{"type", {{"type", "string"}}}, {"title", {{"type", "string"}}}, {"status", {{"type", "integer"}}},
                       {"detail", {{"type", "string"}}},
                       {"pointer", {{"type", "string"}, {"description", "JSON pointer (RFC 6901) to the failing field"}}},
                       {"instance", {{"type", "string"}}},
                       {"limit", Obj({{"name", {{"type", "string"}}}, {"value", {{"type", "number"}}}})}},
                      {"title", "status"})},
      {"LinkTerms", {{"type", "object"}, {"description", "every 6-vector angular part first: twists (omega, v), wrenches (m, f)"}}},
      {"Torques", {{"oneOf", {Obj({{"constant", tau}}, {"constant"}),
                              Obj({{"table", Obj({{"t", Vec("times (s), increasing")}, {"tau", Rows("torques at those times")}}, {"t", "tau"})}}, {"table"}),
                              Obj({{"controller", Obj({{"kind", {{"enum", {"computed_torque", "pd", "pid"}}}},
                                                        {"goal", q},
                                                        {"duration", {{"type", "number"}, {"default", 1}}},
                                                        {"kp", {{"type", "number"}}}, {"ki", {{"type", "number"}}}, {"kd", {{"type", "number"}}},
                                                        {"gravity_compensation", {{"type", "boolean"}}}},
                                                       {"goal"})}},
                                  {"controller"})}}}},
      {"Camera", Obj({{"position", Vec("m")}, {"target", Vec("m")}, {"up", Vec("direction")}, {"fov_deg", {{"type", "number"}}}})},
      {"RenderRequest", Obj({{"fps", {{"type", "number"}, {"default", 30}}}, {"width", {{"type", "integer"}, {"default", 640}}},
                             {"height", {{"type", "integer"}, {"default", 480}}}, {"camera", Ref("Camera")}})},
      {"Simulation", {{"type", "object"},
                      {"properties", {{"id", {{"type", "string"}}},
                                      {"created_at", {{"type", "string"}, {"format", "date-time"}}},
                                      {"expires_at", {{"type", {"string", "null"}}, {"format", "date-time"},
                                                      {"description", "fetchable until then (410 after); null: kept forever (--result-ttl 0)"}}},
                                      {"t", Vec("s")}, {"q", Rows("q[k]: state after k recorded steps; q[0] = q0")},
                                      {"qd", Rows("")}, {"qdd", Rows("")}, {"tau", Rows("")}, {"energy", Vec("J")},
                                      {"ok", {{"type", "boolean"}}}, {"failed_step", {{"type", "integer"}}},
                                      {"frames", {{"type", "array"}, {"items", {{"type", "string"}}}}},
                                      {"warnings", {{"type", "array"}, {"items", {{"type", "string"}}}}}}}}},
      {"RobotSummary", {{"type", "object"}, {"properties", {{"name", {{"type", "string"}}}, {"dof", {{"type", "integer"}}}}}}},
      {"Robot", {{"type", "object"},
                 {"properties", {{"name", {{"type", "string"}}}, {"dof", {{"type", "integer"}}}, {"joints", {{"type", "array"}}},
                                 {"links", {{"type", "array"}}}, {"frames", {{"type", "array"}}}, {"tip_frame", {{"type", "string"}}},
                                 {"mass", {{"type", "number"}}}, {"meshes", {{"type", "array"}}}, {"warnings", {{"type", "array"}}}}}}},
  };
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
