// chaindyn/contact/geometry.hpp — the shapes a contact simulation sees: a robot's collision
// shapes on its bodies, and its world (a ground plane, fixed obstacles).
//
// Shapes (in their own frame {c}): sphere (radius, centred), box (full edge lengths, centred),
// cylinder (radius, length along z, centred, as URDF), convex (a hull: vertices and
// triangles, outward). A URDF mesh collides as the convex hull of its vertices, read through
// the confined mesh converter (meshconv/client.hpp) like any mesh the server reads, and
// reduced to its hull (qhull).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/se3.hpp"
#include "core/types.hpp"

namespace chaindyn::urdf {
struct Robot;
}

namespace chaindyn::contact {

enum class ShapeType { kSphere, kBox, kCylinder, kConvex };

// A convex hull: vertices in {c} and triangles (3 indices each, counter-clockwise seen from
// outside).
struct Hull {
  std::vector<Vector3d> vertices;
  std::vector<int> triangles;
};

struct Shape {
  ShapeType type = ShapeType::kSphere;
  Vector3d size = Vector3d::Zero();  // sphere: (r, 0, 0); box: (x, y, z); cylinder: (r, length, 0)
  std::shared_ptr<const Hull> hull;  // kConvex
  int body = -1;                     // robot body it rides on (-1: the fixed base, or the world)
  SE3 placement;                     // T_{body,c} (robot) or T_{s,c} (obstacle)
  std::string link;                  // the URDF link it belongs to (robot shapes)
  // a sphere about the origin of {c} that contains the shape (for the broad phase)
  double BoundingRadius() const;
};

// The convex hull of a point cloud (qhull). Throws std::runtime_error for fewer than 4 points
// or a flat cloud (no volume).
Hull ConvexHull(const std::vector<Vector3d>& points);

// The hull of a mesh file's vertices (times `scale`), converted in the confined child process.
// Throws std::runtime_error with the converter's reason.
Hull MeshHull(const std::string& mesh_path, const Vector3d& scale);

struct RobotShapes {
  std::vector<Shape> shapes;
  std::vector<std::string> bare_links;  // links with no collision shape (the no_collision_geometry warning)
  std::vector<std::string> warnings;    // meshes whose hull could not be made (those touch nothing)
};

// The stable kind and the sentence of the warning a contact simulation gives when some links
// have no collision shape (they touch nothing): kind "no_collision_geometry", one per robot,
// naming the links (the first 32, then how many). Empty detail: every link has a shape.
inline constexpr const char* kWarnNoCollisionGeometry = "no_collision_geometry";
std::string NoCollisionGeometryDetail(const RobotShapes& shapes);

// Every <collision> of the robot as a Shape on its body (a link merged through fixed joints:
// T_{body,c} = T_{body,link} T_{link,collision}). Mesh hulls are cached per (file, scale) in the
// process.
RobotShapes ShapesOf(const urdf::Robot& robot);

}  // namespace chaindyn::contact
