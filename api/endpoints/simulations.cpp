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
  sim["record_every"] = {{"type", "integer"}, {"minimum", 1}, {"default", 1}};
  sim["joint_friction"] = {{"type", "boolean"}, {"default", true}};
  sim["torques"] = Ref("Torques");
  sim["render"] = Ref("RenderRequest");
  sim["async"] = {{"type", "boolean"},
                  {"default", false},
                  {"description", "run as a job: 202 with Location /simulations/{id}, follow it with GET"}};
  return {{"requestBody", JsonRequestBody(Obj(sim, {"robot", "q0", "dt"}))},
          {"responses",
           {{"200", JsonOk(Ref("Simulation"))},
            {"202", {{"description", "queued as a job"},
                     {"content", {{"application/json", {{"schema", Ref("SimulationJob")}}}}}}}}}};
}

json QueryParameter(const char* name, const char* description, json schema) {
  return {{"name", name}, {"in", "query"}, {"required", false}, {"description", description}, {"schema", schema}};
}

json ListOperation(const Limits&) {
  return {{"parameters",
           {QueryParameter("limit", "page size", {{"type", "integer"}, {"minimum", 1}, {"maximum", 1000}, {"default", 100}}),
            QueryParameter("after", "id of the last entry of the previous page", {{"type", "string"}})}},
          {"responses", {{"200", JsonOk(Ref("SimulationList"))}}}};
}

json GetOperation(const Limits&) {
  return {{"parameters",
           {QueryParameter("fields", "comma-separated arrays to return only (t, q, qd, qdd, tau, energy)",
                           {{"type", "string"}})}},
          {"responses", {{"200", JsonOk({{"oneOf", {Ref("Simulation"), Ref("SimulationJob")}}})}}}};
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
       [](const Limits&) -> json { return {{"responses", {{"204", {{"description", "deleted"}}}}}}; }},
      {"GET", "/simulations/{id}/frames/{k}.png", GetFrame, "frame k of a simulation (PNG)",
       "curl BASE/simulations/ID/frames/0.png -o frame0.png",
       [](const Limits&) -> json { return {{"responses", {{"200", MediaOk("PNG image", "image/png")}}}}; }},
      {"GET", "/simulations/{id}/plot.svg", GetPlot, "joint angles, torques and energy against time",
       "curl BASE/simulations/ID/plot.svg -o plot.svg",
       [](const Limits&) -> json { return {{"responses", {{"200", MediaOk("SVG", "image/svg+xml")}}}}; }},
      {"GET", "/simulations/{id}/view", GetView, "an HTML page playing the frames beside the plot",
       "open BASE/simulations/ID/view in a browser",
       [](const Limits&) -> json { return {{"responses", {{"200", MediaOk("HTML", "text/html")}}}}; }},
  };
  return routes;
}

json TorquesSchema() {
  const json tau = JointVector("joint torques/forces (N m | N)");
  const json table = Obj({{"t", Vec("times (s), increasing")}, {"tau", Rows("torques at those times")}}, {"t", "tau"});
  const json controller = Obj({{"kind", {{"enum", {"computed_torque", "pd", "pid"}}}},
                               {"goal", JointVector("joint positions (rad | m)")},
                               {"duration", {{"type", "number"}, {"default", 1}}},
                               {"kp", {{"type", "number"}}},
                               {"ki", {{"type", "number"}}},
                               {"kd", {{"type", "number"}}},
                               {"gravity_compensation", {{"type", "boolean"}}}},
                              {"goal"});
  return {{"oneOf", {Obj({{"constant", tau}}, {"constant"}), Obj({{"table", table}}, {"table"}),
                     Obj({{"controller", controller}}, {"controller"})}}};
}

json SimulationSchema() {
  return {{"type", "object"},
          {"properties",
           {{"id", {{"type", "string"}}},
            {"created_at", {{"type", "string"}, {"format", "date-time"}}},
            {"expires_at",
             {{"type", {"string", "null"}},
              {"format", "date-time"},
              {"description", "fetchable until then (410 after); null: kept forever (--result-ttl 0)"}}},
            {"t", Vec("s")},
            {"q", Rows("q[k]: state after k recorded steps; q[0] = q0")},
            {"qd", Rows("")},
            {"qdd", Rows("")},
            {"tau", Rows("")},
            {"energy", Vec("J")},
            {"ok", {{"type", "boolean"}}},
            {"failed_step", {{"type", "integer"}}},
            {"frames", {{"type", "array"}, {"items", {{"type", "string"}}}}},
            {"warnings", {{"type", "array"}, {"items", {{"type", "string"}}}}}}}};
}

void SimulationSchemas(json& schemas, const Limits&) {
  schemas["Torques"] = TorquesSchema();
  schemas["RenderRequest"] = Obj({{"fps", {{"type", "number"}, {"default", 30}}},
                                  {"width", {{"type", "integer"}, {"default", 640}}},
                                  {"height", {{"type", "integer"}, {"default", 480}}},
                                  {"camera", Ref("Camera")}});
  schemas["Simulation"] = SimulationSchema();
  const json job = Obj({{"id", {{"type", "string"}}},
                        {"url", {{"type", "string"}}},
                        {"robot", {{"type", "string"}}},
                        {"status", {{"enum", {"queued", "running", "done", "failed", "cancelled"}}}},
                        {"progress", {{"type", "number"}, {"minimum", 0}, {"maximum", 1}}},
                        {"steps", {{"type", "integer"}}},
                        {"created_at", {{"type", "string"}, {"format", "date-time"}}},
                        {"expires_at", {{"type", {"string", "null"}}, {"format", "date-time"}}},
                        {"reason", {{"type", "string"}, {"description", "failed / cancelled: why"}}}},
                       {"id", "url", "status"});
  schemas["SimulationJob"] = job;
  schemas["SimulationList"] = Obj({{"simulations", {{"type", "array"}, {"items", job}}},
                                   {"next", {{"type", {"string", "null"}}, {"description", "URL of the next page"}}}},
                                  {"simulations", "next"});
}

}  // namespace

const EndpointFamily kSimulations = {"simulations", SimulationRoutes, SimulationSchemas};

}  // namespace chaindyn::api::endpoints
