// chaindyn/api/endpoints/simulations.cpp — the simulations family: POST /simulate and the
// stored results under /simulations/{id} (the result, its frames, its plot and its viewer page),
// their route table, OpenAPI operations and component schemas. The handlers are in simulate.cpp,
// results.cpp, frames.cpp and plot.cpp (api/endpoints/simulations.hpp).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "api/endpoints/families.hpp"
#include "api/endpoints/openapi.hpp"
#include "api/endpoints/simulations.hpp"

namespace chaindyn::api::endpoints {

namespace {

using namespace openapi;
using namespace simulation;

json Str(const std::string& what = {}) {
  json s = {{"type", "string"}};
  if (!what.empty()) s["description"] = what;
  return s;
}
json Num(const std::string& what = {}) {
  json s = {{"type", "number"}};
  if (!what.empty()) s["description"] = what;
  return s;
}
json Int(const std::string& what = {}) {
  json s = {{"type", "integer"}};
  if (!what.empty()) s["description"] = what;
  return s;
}
json Header(const std::string& what) { return {{"description", what}, {"schema", {{"type", "string"}}}}; }

json SimulateOperation(const Limits& l) {
  json sim = LoadFields();
  sim["q0"] = JointVector("joint positions (rad | m)");
  sim["qd0"] = Vec("initial joint velocities; default 0");
  sim["dt"] = {{"type", "number"}, {"exclusiveMinimum", 0}, {"description", "time step (s)"}};
  sim["steps"] = {{"type", "integer"},
                  {"minimum", 0},
                  {"description", "steps (or give duration); steps * dof <= " + std::to_string(l.max_steps_dof)}};
  sim["duration"] = {{"type", "number"}, {"minimum", 0}, {"description", "seconds (or give steps)"}};
  sim["integrator"] = {{"enum", {"euler", "semi_implicit_euler", "rk4"}}, {"default", "euler"}};
  sim["dynamics"] = {{"enum", {"aba", "newton_euler"}},
                     {"default", "aba"},
                     {"description", "how qdd is computed at each step: the articulated body algorithm or the "
                                     "book's n + 1 inverse-dynamics calls and a Cholesky solve"}};
  sim["joint_limits"] = {{"enum", {"enforce", "ignore"}},
                         {"default", "enforce"},
                         {"description", "enforce: URDF position limits are hard stops, torques saturate at effort"}};
  sim["restitution"] = {{"type", "number"},
                        {"minimum", 0},
                        {"maximum", 1},
                        {"default", 0},
                        {"description", "coefficient of restitution of the joint stops (0: inelastic)"}};
  sim["record_every"] = {{"type", "integer"}, {"minimum", 1}, {"default", 1}};
  sim["joint_friction"] = {{"type", "boolean"}, {"default", true}};
  sim["torques"] = Ref("Torques");
  sim["render"] = Ref("RenderRequest");
  sim["async"] = {{"type", "boolean"},
                  {"default", false},
                  {"description", "run as a job: 202 with Location /simulations/{id}, follow it with GET"}};
  const json location = {{"Location", Header("/simulations/{id}: the result's (or the job's) URL")}};
  json ok = JsonOk(Ref("Simulation"));
  ok["headers"] = location;
  return {{"requestBody", JsonRequestBody(Obj(sim, {"robot", "q0", "dt"}))},
          {"responses",
           {{"200", ok},
            {"202", {{"description", "queued as a job"},
                     {"headers", location},
                     {"content", {{"application/json", {{"schema", Ref("SimulationJobQueued")}}}}}}},
            {"422", ProblemResponse("the robot cannot be simulated (a massless moving body) or a number overflowed",
                                    {"singular-mass-matrix", "numerical-error", "inconsistent-limits"})},
            {"429", ProblemResponse("async: the job queue is full (--max-queued-jobs); Retry-After", {"too-many-jobs"},
                                    true)},
            {"503", ProblemResponse("the compute deadline passed, memory ran out, or the result store failed",
                                    {"timeout", "out-of-memory", "storage"})},
            {"507", ProblemResponse("the result store (--max-result-bytes) or the client's share "
                                    "(--max-client-result-bytes) is full; Retry-After",
                                    {"storage-full", "client-storage-full", "storage"}, true)}}}};
}

json QueryParameter(const char* name, const char* description, json schema) {
  return {{"name", name}, {"in", "query"}, {"required", false}, {"description", description}, {"schema", schema}};
}

json ExpiredResponses(json responses) {
  responses["410"] = ProblemResponse("the result expired (--result-ttl), or the robot it ran on cannot be loaded any more",
                                     {"expired", "robot-gone"});
  responses["503"] = ProblemResponse("the compute deadline passed, memory ran out, a renderer failed, or the store failed",
                                     {"timeout", "out-of-memory", "renderer-unavailable", "storage"}, true);
  return responses;
}

json ListOperation(const Limits&) {
  return {{"parameters",
           {QueryParameter("limit", "page size", {{"type", "integer"}, {"minimum", 1}, {"maximum", 1000}, {"default", 100}}),
            QueryParameter("after", "id of the last entry of the previous page", {{"type", "string"}})}},
          {"responses", {{"200", JsonOk(Ref("SimulationList"))}}}};
}

json GetOperation(const Limits&) {
  json ok = JsonOk({{"oneOf", {Ref("Simulation"), Ref("SimulationFields"), Ref("SimulationJob")}}});
  ok["description"] = "the result (status done), the arrays ?fields= names, or a job that is not done";
  return {{"parameters",
           {QueryParameter("fields",
                           "comma-separated arrays to return only (t, q, qd, qdd, tau, energy; q_ref, qd_ref, error of "
                           "controller runs)",
                           {{"type", "string"}})}},
          {"responses",
           ExpiredResponses({{"200", ok},
                             {"413", ProblemResponse("the answer would exceed --max-response-bytes",
                                                     {"response-too-large"})}})}};
}

const std::vector<Route>& SimulationRoutes() {
  static const std::vector<Route> routes = {
      {"POST", "/simulate", Simulate, "integrate the forward dynamics in time",
       "curl BASE/simulate -H 'Content-Type: application/json' -d "
       "'{\"robot\":\"ur5\",\"q0\":[0,0,0,0,0,0],\"qd0\":[0,0,0,0,0,0],\"dt\":0.001,\"duration\":1,"
       "\"integrator\":\"rk4\",\"render\":{\"fps\":30}}'",
       SimulateOperation},
      {"GET", "/simulations", ListSimulations, "stored results and jobs, newest first",
       "curl 'BASE/simulations?limit=20'", ListOperation},
      {"GET", "/simulations/{id}", GetSimulation, "a stored simulation result, or the state of its job",
       "curl 'BASE/simulations/ID?fields=t,q'", GetOperation},
      {"DELETE", "/simulations/{id}", DeleteSimulation, "cancel a simulation job or delete a result",
       "curl -X DELETE BASE/simulations/ID",
       [](const Limits&) -> json {
         return {{"responses", {{"204", {{"description", "deleted"}}},
                                {"503", ProblemResponse("the result store failed", {"storage"})}}}};
       }},
      {"GET", "/simulations/{id}/frames/{k}.png", GetFrame, "frame k of a simulation (PNG)",
       "curl BASE/simulations/ID/frames/0.png -o frame0.png",
       [](const Limits&) -> json {
         return {{"responses", ExpiredResponses({{"200", MediaOk("PNG image", "image/png")},
                                                 {"422", ProblemResponse("the picture is too large to draw",
                                                                         {"too-many-triangles", "mesh-conversion-failed"})}})}};
       }},
      {"GET", "/simulations/{id}/plot.svg", GetPlot, "joint angles, torques and energy against time",
       "curl BASE/simulations/ID/plot.svg -o plot.svg",
       [](const Limits&) -> json { return {{"responses", ExpiredResponses({{"200", MediaOk("SVG", "image/svg+xml")}})}}; }},
      {"GET", "/simulations/{id}/view", GetView, "an HTML page playing the frames beside the plot",
       "open BASE/simulations/ID/view in a browser",
       [](const Limits&) -> json { return {{"responses", ExpiredResponses({{"200", MediaOk("HTML", "text/html")}})}}; }},
  };
  return routes;
}

json TorquesSchema() {
  const json tau = JointVector("joint torques/forces (N m | N)");
  const json table = Obj({{"t", Vec("times (s), increasing")}, {"tau", Rows("torques at those times")}}, {"t", "tau"});
  const json model = Obj({{"robot", RobotField()},
                          {"gravity", Vec("the controller's g in the base frame, 3 entries; default the simulation's")}});
  json model_described = model;
  model_described["description"] =
      "the controller's own model (the book's Mtildelist, Gtildelist, gtilde); default the simulated robot";
  const json controller = Obj({{"kind", {{"enum", {"computed_torque", "pd", "pid"}}, {"default", "computed_torque"}}},
                               {"goal", JointVector("joint positions (rad | m)")},
                               {"duration", {{"type", "number"}, {"default", 1}}},
                               {"kp", {{"type", "number"}}},
                               {"ki", {{"type", "number"}, {"default", 0}}},
                               {"kd", {{"type", "number"}}},
                               {"gravity_compensation", {{"type", "boolean"}, {"default", true}}},
                               {"model", model_described},
                               {"reference",
                                {{"type", "object"},
                                 {"description",
                                  "instead of goal and duration: a /trajectory or /time-optimal answer to track (its t, q "
                                  "and qd; qd estimated from q when absent), joined by cubic Hermite interpolation"}}}});
  return {{"oneOf", {Obj({{"constant", tau}}, {"constant"}), Obj({{"table", table}}, {"table"}),
                     Obj({{"controller", controller}}, {"controller"})}}};
}

json Warning() {
  return Obj({{"kind", Str("robot, energy_drift, limits_capped, q0_outside_limits, diverged, singular_mass_matrix, "
                           "non_finite_torque")},
              {"detail", Str("what happened, in words")}},
             {"kind", "detail"});
}

json Reason() {
  return {{"enum", {nullptr, "diverged", "singular_mass_matrix", "non_finite_torque", "cancelled"}},
          {"description", "null: the run went to the end; else how it stopped"}};
}

json Event() {
  return Obj({{"step", Int("0-based step")},
              {"t", Num("s")},
              {"joint", Str("the joint's name")},
              {"kind", {{"enum", {"position_limit", "effort_limit", "velocity_limit"}}}}},
             {"step", "t", "joint", "kind"});
}

json EnergyBalanceSchema() {
  json p;
  for (const char* k : {"start", "end", "work_applied", "work_tip", "loss_friction", "loss_impacts", "mismatch", "scale"})
    p[k] = Num("J");
  std::vector<std::string> req;
  for (auto it = p.begin(); it != p.end(); ++it) req.push_back(it.key());
  json o = Obj(p, req);
  o["description"] = "end - start = work_applied - work_tip - loss_friction - loss_impacts + mismatch";
  return o;
}

// The arrays of a result (and of ?fields=): the controller's are null for a run without one.
json Arrays() {
  const json ctrl = {{"type", {"array", "null"}}, {"items", Vec("row")}};
  return {{"t", Vec("s")},
          {"q", Rows("q[k]: state after k * record_every steps; q[0] = q0")},
          {"qd", Rows("joint velocities")},
          {"qdd", Rows("joint accelerations")},
          {"tau", Rows("applied torques (after effort saturation)")},
          {"energy", Vec("kinetic + potential, J")},
          {"q_ref", ctrl},
          {"qd_ref", ctrl},
          {"error", ctrl}};
}

json DateTime() { return {{"type", "string"}, {"format", "date-time"}}; }
json Expires() {
  return {{"type", {"string", "null"}},
          {"format", "date-time"},
          {"description", "fetchable until then (410 after); null: kept forever (--result-ttl 0)"}};
}

json SimulationSchema() {
  json p = Arrays();
  p["q_ref"] = Rows("controller runs: the reference at each record");
  p["qd_ref"] = Rows("controller runs");
  p["error"] = Rows("controller runs: q_ref - q");
  p["id"] = Str();
  p["url"] = Str();
  p["status"] = {{"enum", {"done", "failed"}}, {"description", "failed: the run stopped early (ok false)"}};
  p["robot"] = Str();
  p["joints"] = {{"type", "array"}, {"items", {{"type", "string"}}}};
  p["integrator"] = {{"enum", {"euler", "semi_implicit_euler", "rk4"}}};
  p["dynamics"] = {{"enum", {"aba", "newton_euler"}}};
  p["joint_limits"] = {{"enum", {"enforce", "ignore"}}};
  p["restitution"] = Num();
  p["dt"] = Num("s");
  p["steps"] = Int();
  p["record_every"] = Int();
  p["created_at"] = DateTime();
  p["expires_at"] = Expires();
  p["ok"] = {{"type", "boolean"}, {"description", "false: the run stopped early at failed_step"}};
  p["failed_step"] = Int("0-based step the run stopped at (ok false)");
  p["message"] = Str("why the run stopped (ok false)");
  p["reason"] = Reason();
  p["failed_quantity"] = Str("diverged: what blew up (the fastest joint at the last evaluated state, q and qd)");
  p["advice"] = Str("diverged: what would help this run (a smaller dt, a higher-order integrator, joint stops)");
  p["events_total"] = Int("limit events of the run, listed or not");
  p["warnings"] = {{"type", "array"}, {"items", Warning()}};
  p["events"] = {{"type", "array"}, {"items", Event()}, {"description", "limit events, at most 1000"}};
  p["energy_balance"] = EnergyBalanceSchema();
  p["plot_url"] = Str();
  p["view_url"] = Str();
  p["frames"] = {{"type", "array"}, {"items", {{"type", "string"}}}, {"description", "frame URLs (render requested)"}};
  p["render"] = Obj({{"fps", Num()}, {"width", Int()}, {"height", Int()}}, {"fps", "width", "height"});
  return Obj(p, {"id", "url", "status", "robot", "joints", "integrator", "dynamics", "joint_limits", "restitution",
                 "dt", "steps", "record_every", "created_at", "expires_at", "ok", "reason", "warnings", "events",
                 "events_total",
                 "energy_balance", "t", "q", "qd", "qdd", "tau", "energy", "plot_url", "view_url", "frames"});
}

void SimulationSchemas(json& schemas, const Limits&) {
  schemas["Torques"] = TorquesSchema();
  schemas["RenderRequest"] = Obj({{"fps", {{"type", "number"}, {"default", 30}}},
                                  {"width", {{"type", "integer"}, {"default", 640}}},
                                  {"height", {{"type", "integer"}, {"default", 480}}},
                                  {"camera", Ref("Camera")}});
  schemas["Simulation"] = SimulationSchema();
  json fields = Arrays();
  fields["id"] = Str();
  fields["url"] = Str();
  fields["status"] = {{"enum", {"done", "failed"}}};
  fields["ok"] = {{"type", "boolean"}};
  fields["reason"] = Reason();
  fields["failed_step"] = Int();
  fields["message"] = Str();
  fields["failed_quantity"] = Str();
  fields["advice"] = Str();
  fields["warnings"] = {{"type", "array"}, {"items", Warning()}};
  fields["events_total"] = Int();
  fields["events"] = {{"type", "array"}, {"items", Event()}};
  schemas["SimulationFields"] = Obj(fields, {"id", "url", "status", "ok", "reason", "warnings", "events_total"});
  schemas["SimulationFields"]["description"] =
      "?fields=: id, url, status, ok, reason, warnings, events_total, and the arrays (or events) named";
  auto job = [](json status) {
    return Obj({{"id", Str()},
                {"url", Str()},
                {"robot", Str()},
                {"status", status},
                {"progress", {{"type", "number"}, {"minimum", 0}, {"maximum", 1}}},
                {"steps", Int()},
                {"created_at", DateTime()},
                {"expires_at", Expires()},
                {"reason", Str("failed / cancelled: why")}},
               {"id", "url", "robot", "status", "progress", "steps", "created_at", "expires_at"});
  };
  schemas["SimulationJob"] = job({{"enum", {"queued", "running", "failed", "cancelled"}}});
  schemas["SimulationJob"]["description"] = "a job that is not done (a done job's GET is its Simulation)";
  schemas["SimulationJobQueued"] =
      Obj({{"id", Str()}, {"url", Str()}, {"status", {{"const", "queued"}}}}, {"id", "url", "status"});
  schemas["SimulationList"] =
      Obj({{"simulations", {{"type", "array"}, {"items", job({{"enum", {"queued", "running", "done", "failed", "cancelled"}}})}}},
           {"next", {{"type", {"string", "null"}}, {"description", "URL of the next page"}}}},
          {"simulations", "next"});
}

}  // namespace

const EndpointFamily kSimulations = {"simulations", SimulationRoutes, SimulationSchemas};

}  // namespace chaindyn::api::endpoints
