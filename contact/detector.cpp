#include "contact/detector.hpp"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include <algorithm>
#include <cmath>

#include "core/forward_kinematics.hpp"

namespace chaindyn::contact {

namespace {

std::shared_ptr<fcl::CollisionGeometryd> FclGeometry(const Shape& s) {
  switch (s.type) {
    case ShapeType::kSphere: return std::make_shared<fcl::Sphered>(s.size[0]);
    case ShapeType::kBox: return std::make_shared<fcl::Boxd>(s.size[0], s.size[1], s.size[2]);
    case ShapeType::kCylinder: return std::make_shared<fcl::Cylinderd>(s.size[0], s.size[1]);
    case ShapeType::kConvex: {
      auto vertices = std::make_shared<std::vector<fcl::Vector3d>>(s.hull->vertices.begin(), s.hull->vertices.end());
      auto faces = std::make_shared<std::vector<int>>();
      const int nt = static_cast<int>(s.hull->triangles.size() / 3);
      faces->reserve(4 * static_cast<std::size_t>(nt));
      for (int t = 0; t < nt; ++t) {
        faces->push_back(3);
        for (int k = 0; k < 3; ++k) faces->push_back(s.hull->triangles[3 * t + k]);
      }
      return std::make_shared<fcl::Convexd>(vertices, nt, faces);
    }
  }
  return nullptr;
}

fcl::Transform3d ToFcl(const SE3& T) {
  fcl::Transform3d X = fcl::Transform3d::Identity();
  X.linear() = T.R;
  X.translation() = T.p;
  return X;
}

// FCL's contacts of o1 (shape a) and o2 (shape b): its normal points from o1 to o2, so `a` is
// pushed along -normal.
void Collide(fcl::CollisionObjectd& o1, fcl::CollisionObjectd& o2, int body_a, int body_b, int other,
             std::vector<ContactPoint>& out) {
  fcl::CollisionRequestd request(4, true);
  fcl::CollisionResultd result;
  fcl::collide(&o1, &o2, request, result);
  for (std::size_t i = 0; i < result.numContacts(); ++i) {
    const fcl::Contactd& c = result.getContact(i);
    const double len = c.normal.norm();
    if (!(len > 0) || !std::isfinite(c.penetration_depth) || !c.pos.allFinite()) continue;
    ContactPoint p;
    p.body = body_a;
    p.other_body = body_b;
    p.other = other;
    p.point = c.pos;
    p.normal = -c.normal / len;
    p.depth = c.penetration_depth;
    out.push_back(p);
  }
}

}  // namespace

struct Detector::Fcl {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> robot, obstacles;
};

void PlaneContacts(const Shape& s, const SE3& T, double h, double margin, std::vector<ContactPoint>& out) {
  const Vector3d n = Vector3d::UnitZ();
  auto add = [&](const Vector3d& p) {
    const double d = p.z() - h;  // signed distance of the point to the plane
    if (d >= margin) return;
    ContactPoint c;
    c.body = s.body;
    c.other_body = -1;
    c.other = kGround;
    c.point = Vector3d(p.x(), p.y(), p.z());
    c.normal = n;
    c.depth = -d;
    out.push_back(c);
  };
  switch (s.type) {
    case ShapeType::kSphere: add(T.p - s.size[0] * n); break;
    case ShapeType::kBox:
      for (int c = 0; c < 8; ++c) {
        const Vector3d local(((c & 1) ? 0.5 : -0.5) * s.size[0], ((c & 2) ? 0.5 : -0.5) * s.size[1],
                             ((c & 4) ? 0.5 : -0.5) * s.size[2]);
        add(T.transformPoint(local));
      }
      break;
    case ShapeType::kCylinder: {
      // per cap: the deepest rim point, w = -(n - (n.a) a) / |.|, and three more 90 degrees apart
      const Vector3d a = T.R.col(2);
      Vector3d w = -(n - n.dot(a) * a);
      if (w.norm() < 1e-9) w = T.R.col(0);  // standing on a cap: any rim direction
      w.normalize();
      const Vector3d w2 = a.cross(w);
      for (double side : {-0.5, 0.5}) {
        const Vector3d c = T.p + side * s.size[1] * a;
        for (const Vector3d& dir : {w, w2, Vector3d(-w), Vector3d(-w2)}) add(c + s.size[0] * dir);
      }
      break;
    }
    case ShapeType::kConvex:
      for (const Vector3d& v : s.hull->vertices) add(T.transformPoint(v));
      break;
  }
}

void ShapePairContacts(const Shape& a, const SE3& Ta, const Shape& b, const SE3& Tb, std::vector<ContactPoint>& out) {
  fcl::CollisionObjectd o1(FclGeometry(a), ToFcl(Ta)), o2(FclGeometry(b), ToFcl(Tb));
  Collide(o1, o2, a.body, b.body, b.body >= 0 ? -1 : 0, out);
}

Detector::Detector(const Model& model, std::vector<Shape> shapes, World world)
    : shapes_(std::move(shapes)), world_(std::move(world)), fcl_(std::make_unique<Fcl>()) {
  for (const Shape& s : shapes_) fcl_->robot.push_back(std::make_unique<fcl::CollisionObjectd>(FclGeometry(s)));
  for (const Shape& s : world_.obstacles)
    fcl_->obstacles.push_back(std::make_unique<fcl::CollisionObjectd>(FclGeometry(s), ToFcl(s.placement)));
  pose_.resize(shapes_.size());
  if (!world_.self) return;
  auto adjacent = [&](int i, int j) {
    if (i == j) return true;
    if (i >= 0 && model.parent[i] == j) return true;
    if (j >= 0 && model.parent[j] == i) return true;
    return false;
  };
  for (int i = 0; i < static_cast<int>(shapes_.size()); ++i)
    for (int j = i + 1; j < static_cast<int>(shapes_.size()); ++j)
      if (!adjacent(shapes_[i].body, shapes_[j].body) && (shapes_[i].body >= 0 || shapes_[j].body >= 0))
        self_pairs_.emplace_back(i, j);
}

Detector::~Detector() = default;

std::vector<std::pair<int, int>> Detector::ExcludePairsTouchingAt(const Model& model, VecIn q) {
  Data data(model);
  ForwardKinematics(model, data, q);
  std::vector<SE3> T(shapes_.size());
  for (std::size_t i = 0; i < shapes_.size(); ++i)
    T[i] = shapes_[i].body >= 0 ? data.oMi[shapes_[i].body] * shapes_[i].placement : shapes_[i].placement;
  std::vector<std::pair<int, int>> bodies;
  std::vector<ContactPoint> c;
  for (const auto& [i, j] : self_pairs_) {
    c.clear();
    ShapePairContacts(shapes_[i], T[i], shapes_[j], T[j], c);
    if (!c.empty())
      bodies.emplace_back(std::min(shapes_[i].body, shapes_[j].body), std::max(shapes_[i].body, shapes_[j].body));
  }
  std::sort(bodies.begin(), bodies.end());
  bodies.erase(std::unique(bodies.begin(), bodies.end()), bodies.end());
  std::vector<std::pair<int, int>> kept;
  for (const auto& [i, j] : self_pairs_) {
    const std::pair<int, int> b(std::min(shapes_[i].body, shapes_[j].body), std::max(shapes_[i].body, shapes_[j].body));
    if (!std::binary_search(bodies.begin(), bodies.end(), b)) kept.emplace_back(i, j);
  }
  self_pairs_.swap(kept);
  return bodies;
}

void Detector::Detect(const Model&, const Data& data, double margin, std::vector<ContactPoint>& contacts) {
  const int m = static_cast<int>(shapes_.size());
  std::vector<double> radius(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) {
    const Shape& s = shapes_[i];
    pose_[i] = s.body >= 0 ? data.oMi[s.body] * s.placement : s.placement;
    fcl_->robot[i]->setTransform(ToFcl(pose_[i]));
    fcl_->robot[i]->computeAABB();
    radius[i] = s.BoundingRadius();
  }
  for (int i = 0; i < m; ++i) {
    const Shape& s = shapes_[i];
    if (s.body < 0) continue;  // the fixed base touches neither the ground nor the obstacles
    if (world_.ground && pose_[i].p.z() - radius[i] < world_.ground_height + margin)
      PlaneContacts(s, pose_[i], world_.ground_height, margin, contacts);
    for (std::size_t k = 0; k < world_.obstacles.size(); ++k) {
      const Shape& o = world_.obstacles[k];
      if ((pose_[i].p - o.placement.p).norm() > radius[i] + o.BoundingRadius()) continue;
      Collide(*fcl_->robot[i], *fcl_->obstacles[k], s.body, -1, static_cast<int>(k), contacts);
    }
  }
  for (const auto& [i, j] : self_pairs_) {
    if ((pose_[i].p - pose_[j].p).norm() > radius[i] + radius[j]) continue;
    // `body` is a moving one; a base shape is the other side
    if (shapes_[i].body >= 0) Collide(*fcl_->robot[i], *fcl_->robot[j], shapes_[i].body, shapes_[j].body, -1, contacts);
    else Collide(*fcl_->robot[j], *fcl_->robot[i], shapes_[j].body, shapes_[i].body, -1, contacts);
  }
}

}  // namespace chaindyn::contact
