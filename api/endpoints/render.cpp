// chaindyn/api/endpoints/render.cpp — POST /render: one picture of a robot at q.
#include "api/endpoints/families.hpp"
#include "api/endpoints/picture.hpp"
#include "api/openapi.hpp"
#include "api/query.hpp"
#include "render/mesh_cache.hpp"
#include "render/scene.hpp"

namespace chaindyn::api::endpoints {

namespace {

using namespace openapi;

void Render(Call& call) {
  const Limits& limits = call.service.limits();
  ObjectReader top(call.Body(), "");
  const Query qr = ReadQuery(call, top, false);
  CheckVisuals(limits, *qr.robot->robot, "/robot");
  VectorXd q;
  ReadVector(top.Require("q"), "/q", "q", qr.model->dof(), q);
  render::RenderOptions o;
  o.width = static_cast<int>(top.Integer("width", 1, 1 << 20, 640));
  o.height = static_cast<int>(top.Integer("height", 1, 1 << 20, 480));
  CheckImageSize(limits, o.width, o.height, "");
  if (const Value* c = top.Get("camera")) o.camera = ReadCamera(*c, "/camera");
  o.grid = top.Bool("grid", true);
  o.triads = top.Bool("triads", false);
  top.Finish();
  const render::RobotMeshes meshes = render::LoadRobotMeshes(*qr.robot->robot, render::DefaultMeshCache(), false);
  Data& data = ThreadData(*qr.robot);
  const render::Scene scene = render::BuildScene(*qr.robot->robot, data, q, &meshes.local_bounds);
  std::string png = render::AcquireRenderer()->RenderPng(scene, meshes, o);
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
          {"responses", {{"200", MediaOk("PNG image", "image/png")}}}};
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
