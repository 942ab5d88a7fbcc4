#include "render/scene.hpp"

#include "core/checks.hpp"
#include "core/floating_base.hpp"
#include "core/forward_kinematics.hpp"

namespace chaindyn::render {

AlignedBox3d PrimitiveBounds(Shape shape, const Vector3d& scale) {
  const Vector3d s = scale.cwiseAbs();
  switch (shape) {
    case Shape::kBox:  // [-1/2, 1/2]^3 scaled by the size
      return AlignedBox3d(-0.5 * s, 0.5 * s);
    case Shape::kCylinder:  // radius 1, length 1 along z, centred
      return AlignedBox3d(Vector3d(-s.x(), -s.y(), -0.5 * s.z()), Vector3d(s.x(), s.y(), 0.5 * s.z()));
    case Shape::kSphere:
      return AlignedBox3d(-s, s);
    case Shape::kMesh:
      break;
  }
  return AlignedBox3d();  // empty
}

AlignedBox3d TransformBox(const SE3& T, const AlignedBox3d& local) {
  AlignedBox3d out;
  if (local.isEmpty()) return out;
  for (int c = 0; c < 8; ++c) out.extend(T.transformPoint(local.corner(static_cast<AlignedBox3d::CornerType>(c))));
  return out;
}

Scene BuildScene(const urdf::Robot& robot, VecIn q, const std::vector<AlignedBox3d>* mesh_bounds) {
  Data data(robot.model);
  return BuildScene(robot, data, q, mesh_bounds);
}

Scene BuildScene(const urdf::Robot& robot, Data& data, VecIn q, const std::vector<AlignedBox3d>* mesh_bounds) {
  const Model& model = robot.model;
  // A floating robot is drawn at its root pose: q of nq entries (core/floating_base.hpp), or the
  // n joints with the root at the identity.
  if (model.floating && q.size() == model.dof()) {
    VectorXd full = NeutralConfiguration(model);
    full.tail(model.dof()) = q;
    return BuildScene(robot, data, full, mesh_bounds);
  }
  if (model.floating) CheckConfiguration(model, q, "q");
  else CheckJointVector("q", q, model.dof());
  if (mesh_bounds && mesh_bounds->size() != robot.visuals.size())
    throw InvalidArgument("mesh_bounds", "mesh_bounds has " + std::to_string(mesh_bounds->size()) +
                                             " boxes, the robot has " + std::to_string(robot.visuals.size()) +
                                             " visuals");
  // T_{0,f}(q) for every frame (oMf), T_{0,i}(q) for every body (oMi)
  FramesForwardKinematics(model, data, q);

  Scene scene;
  scene.drawables.reserve(robot.visuals.size());
  scene.hull.reserve(8 * robot.visuals.size() + model.dof() + 2);
  for (size_t v = 0; v < robot.visuals.size(); ++v) {
    const urdf::Visual& vis = robot.visuals[v];
    CheckFrameIndex("visual frame", model, vis.frame);
    Drawable d;
    d.visual = static_cast<int>(v);
    d.body = model.frames[vis.frame].body;
    // T_{0,geom} = T_{0,f} T_{f,visual}
    d.pose = data.oMf[vis.frame] * vis.origin;
    d.color = vis.color;
    d.has_color = vis.has_color;
    switch (vis.type) {
      case urdf::GeometryType::kMesh:
        d.shape = Shape::kMesh;
        d.scale = vis.scale;
        d.mesh_path = vis.mesh_path;
        if (mesh_bounds) d.local_bounds = (*mesh_bounds)[v];
        break;
      case urdf::GeometryType::kBox:
        d.shape = Shape::kBox;
        d.scale = vis.size;
        break;
      case urdf::GeometryType::kCylinder:
        d.shape = Shape::kCylinder;
        d.scale = Vector3d(vis.size.x(), vis.size.x(), vis.size.y());
        break;
      case urdf::GeometryType::kSphere:
        d.shape = Shape::kSphere;
        d.scale = Vector3d::Constant(vis.size.x());
        break;
    }
    if (d.shape != Shape::kMesh) d.local_bounds = PrimitiveBounds(d.shape, d.scale);
    scene.bounds.extend(TransformBox(d.pose, d.local_bounds));
    if (!d.local_bounds.isEmpty())
      for (int c = 0; c < 8; ++c)
        scene.hull.push_back(d.pose.transformPoint(d.local_bounds.corner(static_cast<AlignedBox3d::CornerType>(c))));
    scene.drawables.push_back(std::move(d));
  }
  // The skeleton belongs to the robot too: base origin and every body origin.
  scene.base = model.floating ? data.oMb : SE3::Identity();
  scene.tip = model.tip_frame >= 0 ? data.oMf[model.tip_frame] : SE3::Identity();
  scene.hull.push_back(scene.base.p);
  for (int i = 0; i < model.dof(); ++i) scene.hull.push_back(data.oMi[i].p);
  scene.hull.push_back(scene.tip.p);
  for (size_t k = scene.hull.size() - model.dof() - 2; k < scene.hull.size(); ++k) scene.bounds.extend(scene.hull[k]);
  return scene;
}

}  // namespace chaindyn::render
