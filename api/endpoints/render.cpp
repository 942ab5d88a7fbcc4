// chaindyn/api/endpoints/render.cpp — POST /render: one picture of a robot at q.
#include <algorithm>

#include "api/endpoints/families.hpp"
#include "api/endpoints/openapi.hpp"
#include "api/endpoints/picture.hpp"
#include "api/http/http.hpp"
#include "api/wire/query.hpp"
#include "render/mesh_cache.hpp"
#include "render/scene.hpp"

namespace chaindyn::api::endpoints {

namespace {

using namespace openapi;

// The robot's load warnings and the meshes' ({link, kind, detail}, as GET /robots/{name}),
// as one line of JSON for the Chaindyn-Warnings response header (ASCII: non-ASCII escaped).
std::string RenderWarnings(const urdf::Robot& robot, const render::RobotMeshes& meshes) {
  json out = json::array();
  for (const auto& w : robot.load_warnings) out.push_back({{"link", w.link}, {"kind", w.kind}, {"detail", w.detail}});
  for (const auto& w : meshes.warnings) {
    // A visual mesh the converter refused at upload is already a load warning of that kind.
    const bool listed =
        w.failed && std::any_of(robot.load_warnings.begin(), robot.load_warnings.end(), [&](const auto& l) {
          return l.kind == "mesh_failed" && l.link == w.link && l.detail.find(w.uri) != std::string::npos;
        });
    if (!listed)
      out.push_back(
          {{"link", w.link}, {"kind", w.failed ? "mesh_failed" : "mesh_conversion"}, {"detail", w.message()}});
  }
  return out.dump(-1, ' ', true, json::error_handler_t::replace);
}

void Render(Call& call) {
  const Limits& limits = call.service.limits();
  ObjectReader top(call.Body(), "");
  const Query qr = ReadQuery(call, top, false);
  CheckVisuals(limits, *qr.robot->robot, "/robot");
  VectorXd q;
  const JointCoupling& coupling = qr.robot->robot->coupling;
  ReadVector(top.Require("q"), "/q", "q", coupling.dof(), q);
  render::RenderOptions o;
  o.width = static_cast<int>(top.Integer("width", 1, 1 << 20, 640));
  o.height = static_cast<int>(top.Integer("height", 1, 1 << 20, 480));
  CheckImageSize(limits, o.width, o.height, "");
  if (const Value* c = top.Get("camera")) o.camera = ReadCamera(*c, "/camera");
  o.grid = top.Bool("grid", true);
  o.triads = top.Bool("triads", false);
  top.Finish();
  SetPictureBudget(call, o);
  const render::RobotMeshes meshes = render::LoadRobotMeshes(*qr.robot->robot, render::DefaultMeshCache(), false);
  Data& data = ThreadData(*qr.robot);
  // q over the independent joints; the scene poses the full tree at q_full = G q + o.
  VectorXd q_full(coupling.full_dof());
  coupling.ToFull(q, q_full);
  const render::Scene scene = render::BuildScene(*qr.robot->robot, data, q_full, &meshes.local_bounds);
  // Counted before a renderer is borrowed: a refused picture does not wait for one.
  if (const std::size_t n = render::SceneTriangles(scene, meshes); n > o.max_triangles)
    throw TooManyTriangles(n, o.max_triangles);
  std::string png = render::AcquireRenderer()->RenderPng(scene, meshes, o);
  call.res.set_header("Chaindyn-Warnings", RenderWarnings(*qr.robot->robot, meshes));
  call.service.metrics().renders.fetch_add(1, std::memory_order_relaxed);
  call.ReplyText(std::move(png), "image/png");
}

json RenderOperation(const Limits&) {
  const json render = {{"robot", RobotField()},
                       {"q", JointVector("joint positions (rad | m)")},
                       {"width", {{"type", "integer"}, {"default", 640}}},
                       {"height", {{"type", "integer"}, {"default", 480}}},
                       {"camera", Ref("Camera")},
                       {"grid", {{"type", "boolean"}, {"default", true}}},
                       {"triads", {{"type", "boolean"}, {"default", false}}}};
  return {{"requestBody", JsonRequestBody(Obj(render, {"robot", "q"}))},
          {"responses",
           {{"200", {{"description", "PNG image"},
                     {"headers", {{"Chaindyn-Warnings",
                                   {{"description", "the robot's and its meshes' warnings, one line of JSON: "
                                                    "[{\"kind\", \"detail\"}, ...] (e.g. mesh_missing)"},
                                    {"schema", {{"type", "string"}}}}}}},
                     {"content", {{"image/png", json::object()}}}}},
            {"422", ProblemResponse("the picture is too large to draw, or a mesh could not be converted",
                                    {"too-many-triangles", "mesh-conversion-failed", "numerical-error"})},
            {"503", ProblemResponse("the compute deadline passed, memory ran out, or a renderer failed",
                                    {"timeout", "out-of-memory", "renderer-unavailable"}, true)}}}};
}

const std::vector<Route>& RenderRoutes() {
  static const std::vector<Route> routes = {
      {"POST", "/render", Render, "render the robot at q (PNG)",
       "curl BASE/render -H 'Content-Type: application/json' -d '{\"robot\":\"ur5\",\"q\":[0,-1,1,0,1,0]}' -o robot.png",
       RenderOperation},
  };
  return routes;
}

void RenderSchemas(json& schemas, const Limits&) {
  schemas["Camera"] = Obj({{"position", Vec("m")}, {"target", Vec("m")}, {"up", Vec("direction")},
                           {"fov_deg", {{"type", "number"}}}});
}

}  // namespace

const EndpointFamily kRender = {"render", RenderRoutes, RenderSchemas};

}  // namespace chaindyn::api::endpoints
