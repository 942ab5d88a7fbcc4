// Robots built in code for the renderer tests (no URDF loader needed): ModelBuilder plus a list
// of primitive or mesh visuals, and small mesh files written by the tests themselves.
#pragma once

#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/rigid_body_motions.hpp"
#include "core/urdf/robot.hpp"

namespace chaindyn::render::test {

inline urdf::Visual MakeVisual(const Model& model, const std::string& link, urdf::GeometryType type,
                               const Vector3d& size, const SE3& origin, urdf::Color color, bool has_color = true) {
  urdf::Visual v;
  v.link = link;
  v.frame = model.FindFrame(link);
  v.origin = origin;
  v.type = type;
  v.size = size;
  v.color = color;
  v.has_color = has_color;
  return v;
}

// A 3R arm standing on a grey base plate:
//   joint1 about z at the base (height 0.05), link1 a blue vertical cylinder of length 0.4;
//   joint2 about y at z = 0.45, link2 an orange box 0.5 long along x;
//   joint3 about y at x = 0.5, link3 a green box 0.3 long along x with a red sphere at its end.
// At q = 0 the arm points along +x at z = 0.45.
inline urdf::Robot Arm3() {
  ModelBuilder b("arm3", "base");
  const SpatialInertia I(1.0, Vector3d::Zero(), Matrix3d::Identity() * 0.01);
  auto joint = [](const char* name, int parent, const Vector3d& offset, const Vector3d& axis) {
    JointSpec j;
    j.name = name;
    j.parent = parent;
    j.origin = SE3(Matrix3d::Identity(), offset);
    j.A = JointSpec::RevoluteAxis(axis);
    return j;
  };
  b.AddBody(joint("joint1", -1, Vector3d(0, 0, 0.05), Vector3d::UnitZ()), I, "link1");
  b.AddBody(joint("joint2", 0, Vector3d(0, 0, 0.4), Vector3d::UnitY()), I, "link2");
  b.AddBody(joint("joint3", 1, Vector3d(0.5, 0, 0), Vector3d::UnitY()), I, "link3");
  b.AddFrame("tool", 2, SE3(Matrix3d::Identity(), Vector3d(0.3, 0, 0)));
  b.SetTipFrame("tool");
  urdf::Robot r;
  r.model = b.Build();
  using G = urdf::GeometryType;
  const Matrix3d I3 = Matrix3d::Identity();
  r.visuals.push_back(MakeVisual(r.model, "base", G::kBox, Vector3d(0.3, 0.3, 0.05), SE3(I3, Vector3d(0, 0, 0.025)),
                                 {0.45f, 0.45f, 0.48f, 1}));
  r.visuals.push_back(MakeVisual(r.model, "link1", G::kCylinder, Vector3d(0.06, 0.4, 0), SE3(I3, Vector3d(0, 0, 0.2)),
                                 {0.2f, 0.4f, 0.85f, 1}));
  r.visuals.push_back(MakeVisual(r.model, "link2", G::kBox, Vector3d(0.5, 0.08, 0.08), SE3(I3, Vector3d(0.25, 0, 0)),
                                 {0.95f, 0.55f, 0.1f, 1}));
  r.visuals.push_back(MakeVisual(r.model, "link3", G::kBox, Vector3d(0.3, 0.06, 0.06), SE3(I3, Vector3d(0.15, 0, 0)),
                                 {0.2f, 0.75f, 0.3f, 1}));
  r.visuals.push_back(MakeVisual(r.model, "link3", G::kSphere, Vector3d(0.05, 0, 0), SE3(I3, Vector3d(0.3, 0, 0)),
                                 {0.85f, 0.15f, 0.15f, 1}));
  return r;
}

// A random tree (core test style) with one box visual per body at a random offset.
inline urdf::Robot RandomTreeRobot(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-0.3, 0.3), S(0.02, 0.1);
  ModelBuilder b("tree", "base");
  for (int i = 0; i < n; ++i) {
    JointSpec j;
    j.name = "j" + std::to_string(i);
    j.parent = std::uniform_int_distribution<int>(-1, i - 1)(rng);
    j.origin = SE3(RpyToRotation(U(rng), U(rng), U(rng)), Vector3d(U(rng), U(rng), U(rng)));
    j.type = (i % 3 == 2) ? JointType::kPrismatic : JointType::kRevolute;
    const Vector3d axis = Vector3d(U(rng), U(rng), U(rng)).normalized();
    j.A = j.type == JointType::kPrismatic ? JointSpec::PrismaticAxis(axis) : JointSpec::RevoluteAxis(axis);
    b.AddBody(j, SpatialInertia(1.0, Vector3d::Zero(), Matrix3d::Identity() * 0.01), "b" + std::to_string(i));
  }
  urdf::Robot r;
  r.model = b.Build();
  using G = urdf::GeometryType;
  for (int i = -1; i < n; ++i) {
    const std::string link = i < 0 ? "base" : "b" + std::to_string(i);
    r.visuals.push_back(MakeVisual(r.model, link, G::kBox, Vector3d(S(rng), S(rng), S(rng)),
                                   SE3(RpyToRotation(U(rng), U(rng), U(rng)), Vector3d(U(rng), U(rng), U(rng))),
                                   {0.5f, 0.5f, 0.5f, 1}));
  }
  return r;
}

// Triangles as 9 floats each.
using Triangles = std::vector<std::array<float, 9>>;

// The 12 triangles of the axis-aligned box [lo, hi], wound outwards.
inline Triangles BoxTriangles(const Vector3d& lo, const Vector3d& hi) {
  auto P = [&](int i) {
    return Vector3d(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z()).cast<float>().eval();
  };
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  Triangles t;
  for (const auto& q : quads)
    for (const auto& tri : {std::array<int, 3>{q[0], q[1], q[2]}, std::array<int, 3>{q[0], q[2], q[3]}}) {
      std::array<float, 9> f;
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) f[3 * k + c] = P(tri[k])[c];
      t.push_back(f);
    }
  return t;
}

// Binary STL: 80-byte header, uint32 count, 50 bytes per triangle (normal, 3 vertices, attribute).
inline void WriteBinaryStl(const std::filesystem::path& path, const Triangles& tris,
                           std::uint32_t declared = UINT32_MAX) {
  std::ofstream out(path, std::ios::binary);
  char header[80] = "binary stl written by render_tests";
  out.write(header, 80);
  const std::uint32_t n = declared == UINT32_MAX ? static_cast<std::uint32_t>(tris.size()) : declared;
  out.write(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : tris) {
    const float normal[3] = {0, 0, 0};
    out.write(reinterpret_cast<const char*>(normal), 12);
    out.write(reinterpret_cast<const char*>(t.data()), 36);
    const std::uint16_t attr = 0;
    out.write(reinterpret_cast<const char*>(&attr), 2);
  }
}

inline void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// A fresh temporary directory for one test.
inline std::filesystem::path TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("chaindyn_render_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace chaindyn::render::test
