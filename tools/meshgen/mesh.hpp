// tools/meshgen/mesh.hpp — triangle meshes built from simple solids, and the three writers
// (binary STL, Wavefront OBJ, COLLADA 1.4.1). Coordinates in metres, in the link frame.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <string>
#include <vector>

namespace meshgen {

using Vec3 = Eigen::Vector3d;

struct Mesh {
  std::vector<Vec3> v;                  // vertices
  std::vector<std::array<int, 3>> f;    // triangles, counter-clockwise seen from outside

  int triangles() const { return static_cast<int>(f.size()); }

  // Solid frustum (cylinder if r0 == r1) from p0 to p1, closed by discs. `seg` sides.
  void Frustum(const Vec3& p0, const Vec3& p1, double r0, double r1, int seg = 32);
  void Cylinder(const Vec3& p0, const Vec3& p1, double r, int seg = 32) { Frustum(p0, p1, r, r, seg); }
  // A cylinder of length `width` centred at c along `axis` (a joint housing).
  void Housing(const Vec3& c, const Vec3& axis, double r, double width, int seg = 32);
  // Box with half extents h, centred at c, rotated by R.
  void Box(const Vec3& c, const Vec3& h, const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity());
  // UV sphere.
  void Sphere(const Vec3& c, double r, int seg = 24, int rings = 12);
  // A tapered tube from p0 to p1 with rounded (spherical) ends: the typical arm link.
  void Capsule(const Vec3& p0, const Vec3& p1, double r0, double r1, int seg = 32);
};

// Writers: deterministic bytes (same input -> same file on every machine).
std::string ToBinaryStl(const Mesh& m, const std::string& name);
std::string ToObj(const Mesh& m, const std::string& name);
std::string ToCollada(const Mesh& m, const std::string& name);

}  // namespace meshgen
