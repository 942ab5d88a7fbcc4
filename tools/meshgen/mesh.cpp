// tools/meshgen/mesh.cpp — solids and writers (see mesh.hpp).
#include "meshgen/mesh.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

namespace meshgen {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Orthonormal u, w with (u, w, d) right-handed, chosen deterministically from d.
void Basis(const Vec3& d, Vec3& u, Vec3& w) {
  const Vec3 helper = std::abs(d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  u = d.cross(helper).normalized();
  w = d.cross(u);
}

// Every solid here is convex: orient each new triangle so that its normal points away from
// the solid's centre (outward), whatever order the generator produced.
void Orient(Mesh& m, size_t first, const Vec3& centre) {
  for (size_t k = first; k < m.f.size(); ++k) {
    auto& t = m.f[k];
    const Vec3 a = m.v[t[0]], b = m.v[t[1]], c = m.v[t[2]];
    const Vec3 n = (b - a).cross(c - a);
    if (n.dot((a + b + c) / 3.0 - centre) < 0) std::swap(t[1], t[2]);
  }
}

}  // namespace

void Mesh::Frustum(const Vec3& p0, const Vec3& p1, double r0, double r1, int seg) {
  const size_t first = f.size();
  const Vec3 d = (p1 - p0).normalized();
  Vec3 u, w;
  Basis(d, u, w);
  const int base = static_cast<int>(v.size());
  // ring 0, ring 1, centre 0, centre 1
  for (int ring = 0; ring < 2; ++ring)
    for (int k = 0; k < seg; ++k) {
      const double th = 2 * kPi * k / seg;
      v.push_back((ring ? p1 : p0) + (ring ? r1 : r0) * (std::cos(th) * u + std::sin(th) * w));
    }
  const int c0 = static_cast<int>(v.size());
  v.push_back(p0);
  v.push_back(p1);
  for (int k = 0; k < seg; ++k) {
    const int a = base + k, b = base + (k + 1) % seg, c = base + seg + (k + 1) % seg, e = base + seg + k;
    f.push_back({a, b, c});
    f.push_back({a, c, e});
    if (r0 > 0) f.push_back({c0, b, a});
    if (r1 > 0) f.push_back({c0 + 1, e, c});
  }
  Orient(*this, first, 0.5 * (p0 + p1));
}

void Mesh::Housing(const Vec3& c, const Vec3& axis, double r, double width, int seg) {
  const Vec3 d = axis.normalized() * (0.5 * width);
  Cylinder(c - d, c + d, r, seg);
}

void Mesh::Box(const Vec3& c, const Vec3& h, const Eigen::Matrix3d& R) {
  const size_t first = f.size();
  const int base = static_cast<int>(v.size());
  for (int k = 0; k < 8; ++k)
    v.push_back(c + R * Vec3((k & 1) ? h.x() : -h.x(), (k & 2) ? h.y() : -h.y(), (k & 4) ? h.z() : -h.z()));
  const int faces[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  for (const auto& q : faces) {
    f.push_back({base + q[0], base + q[1], base + q[2]});
    f.push_back({base + q[0], base + q[2], base + q[3]});
  }
  Orient(*this, first, c);
}

void Mesh::Sphere(const Vec3& c, double r, int seg, int rings) {
  const size_t first = f.size();
  const int north = static_cast<int>(v.size());
  v.push_back(c + Vec3(0, 0, r));
  for (int i = 1; i < rings; ++i) {
    const double ph = kPi * i / rings;
    for (int k = 0; k < seg; ++k) {
      const double th = 2 * kPi * k / seg;
      v.push_back(c + r * Vec3(std::sin(ph) * std::cos(th), std::sin(ph) * std::sin(th), std::cos(ph)));
    }
  }
  const int south = static_cast<int>(v.size());
  v.push_back(c - Vec3(0, 0, r));
  const auto at = [&](int ring, int k) { return north + 1 + (ring - 1) * seg + (k % seg); };
  for (int k = 0; k < seg; ++k) {
    f.push_back({north, at(1, k), at(1, k + 1)});
    f.push_back({south, at(rings - 1, k + 1), at(rings - 1, k)});
    for (int i = 1; i < rings - 1; ++i) {
      f.push_back({at(i, k), at(i + 1, k), at(i + 1, k + 1)});
      f.push_back({at(i, k), at(i + 1, k + 1), at(i, k + 1)});
    }
  }
  Orient(*this, first, c);
}

void Mesh::Capsule(const Vec3& p0, const Vec3& p1, double r0, double r1, int seg) {
  Frustum(p0, p1, r0, r1, seg);
  Sphere(p0, r0, seg, seg / 2);
  Sphere(p1, r1, seg, seg / 2);
}

// ---- writers ------------------------------------------------------------------------------
namespace {

void PutU32(std::string& s, std::uint32_t x) {
  for (int k = 0; k < 4; ++k) s.push_back(static_cast<char>((x >> (8 * k)) & 0xff));
}
void PutF32(std::string& s, double d) {
  const float f = static_cast<float>(d);
  std::uint32_t bits;
  std::memcpy(&bits, &f, 4);
  PutU32(s, bits);
}
std::string Fmt(double x) {
  if (std::abs(x) < 5e-7) x = 0;  // no "-0.000000"
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6f", x);
  return buf;
}

}  // namespace

// Binary STL: 80-byte header, uint32 triangle count, then per triangle the unit normal, three
// vertices (float32, little endian) and a zero uint16 attribute.
std::string ToBinaryStl(const Mesh& m, const std::string& name) {
  std::string s;
  std::string header = "chaindyn_meshgen " + name;
  header.resize(80, ' ');
  s += header;
  PutU32(s, static_cast<std::uint32_t>(m.f.size()));
  for (const auto& t : m.f) {
    const Vec3 a = m.v[t[0]], b = m.v[t[1]], c = m.v[t[2]];
    Vec3 n = (b - a).cross(c - a);
    n = n.norm() > 0 ? Vec3(n / n.norm()) : Vec3::Zero();
    for (const Vec3& p : {n, a, b, c})
      for (int k = 0; k < 3; ++k) PutF32(s, p[k]);
    s.push_back(0);
    s.push_back(0);
  }
  return s;
}

std::string ToObj(const Mesh& m, const std::string& name) {
  std::string s = "# chaindyn_meshgen: " + name + " (metres, link frame)\no " + name + "\n";
  for (const auto& p : m.v) s += "v " + Fmt(p.x()) + " " + Fmt(p.y()) + " " + Fmt(p.z()) + "\n";
  for (const auto& t : m.f)
    s += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " + std::to_string(t[2] + 1) + "\n";
  return s;
}

// COLLADA 1.4.1 with one triangle mesh. The coordinates are the link frame's, which is Z up, so
// the file declares Z_UP (a Y_UP file's +y would be turned onto the link's +z).
std::string ToCollada(const Mesh& m, const std::string& name) {
  std::string pos, idx;
  for (const auto& p : m.v) pos += Fmt(p.x()) + " " + Fmt(p.y()) + " " + Fmt(p.z()) + " ";
  for (const auto& t : m.f) idx += std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + " ";
  if (!pos.empty()) pos.pop_back();
  if (!idx.empty()) idx.pop_back();
  const std::string nv = std::to_string(m.v.size()), nf = std::to_string(m.f.size());
  std::string s;
  s += "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n";
  s += "<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" version=\"1.4.1\">\n";
  s += "  <asset>\n    <contributor><authoring_tool>chaindyn_meshgen</authoring_tool></contributor>\n";
  s += "    <created>2026-01-01T00:00:00</created>\n    <modified>2026-01-01T00:00:00</modified>\n";
  s += "    <unit name=\"meter\" meter=\"1\"/>\n    <up_axis>Z_UP</up_axis>\n  </asset>\n";
  s += "  <library_geometries>\n    <geometry id=\"" + name + "-mesh\" name=\"" + name + "\">\n      <mesh>\n";
  s += "        <source id=\"" + name + "-positions\">\n";
  s += "          <float_array id=\"" + name + "-positions-array\" count=\"" + std::to_string(3 * m.v.size()) + "\">" + pos + "</float_array>\n";
  s += "          <technique_common>\n            <accessor source=\"#" + name + "-positions-array\" count=\"" + nv + "\" stride=\"3\">\n";
  s += "              <param name=\"X\" type=\"float\"/>\n              <param name=\"Y\" type=\"float\"/>\n              <param name=\"Z\" type=\"float\"/>\n";
  s += "            </accessor>\n          </technique_common>\n        </source>\n";
  s += "        <vertices id=\"" + name + "-vertices\">\n          <input semantic=\"POSITION\" source=\"#" + name + "-positions\"/>\n        </vertices>\n";
  s += "        <triangles count=\"" + nf + "\">\n          <input semantic=\"VERTEX\" source=\"#" + name + "-vertices\" offset=\"0\"/>\n";
  s += "          <p>" + idx + "</p>\n        </triangles>\n      </mesh>\n    </geometry>\n  </library_geometries>\n";
  s += "  <library_visual_scenes>\n    <visual_scene id=\"Scene\" name=\"Scene\">\n";
  s += "      <node id=\"" + name + "\" name=\"" + name + "\">\n        <instance_geometry url=\"#" + name + "-mesh\"/>\n      </node>\n";
  s += "    </visual_scene>\n  </library_visual_scenes>\n  <scene>\n    <instance_visual_scene url=\"#Scene\"/>\n  </scene>\n</COLLADA>\n";
  return s;
}

}  // namespace meshgen
