#include "meshconv/format.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace chaindyn::meshconv {
namespace {

static_assert(std::numeric_limits<float>::is_iec559 && sizeof(float) == 4, "IEEE 754 binary32 floats");

// Little-endian scalars, independent of the host's byte order.
void PutU32(std::string& out, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) out.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}
void PutF32(std::string& out, float f) {
  std::uint32_t v;
  std::memcpy(&v, &f, 4);
  PutU32(out, v);
}
std::uint32_t GetU32(const unsigned char* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}
float GetF32(const unsigned char* p) {
  const std::uint32_t v = GetU32(p);
  float f;
  std::memcpy(&f, &v, 4);
  return f;
}

std::string Sub(std::size_t s) { return "submesh " + std::to_string(s); }

// The invariants of the header comment, for one submesh.
void CheckSubmesh(const Submesh& m, std::size_t s) {
  if (m.positions.size() % 3 || m.normals.size() != m.positions.size())
    throw FormatError(Sub(s) + ": positions and normals must hold 3 floats per vertex each");
  if (m.indices.size() % 3) throw FormatError(Sub(s) + ": indices must hold 3 per triangle");
  const std::size_t V = m.vertex_count();
  if (V == 0 || m.indices.empty()) throw FormatError(Sub(s) + ": has no vertices or no triangles");
  for (std::size_t i = 0; i < m.positions.size(); ++i)
    if (!std::isfinite(m.positions[i]) || !std::isfinite(m.normals[i]))
      throw FormatError(Sub(s) + ": vertex " + std::to_string(i / 3) + " is not finite");
  for (std::size_t i = 0; i < m.indices.size(); ++i)
    if (m.indices[i] >= V)
      throw FormatError(Sub(s) + ": index " + std::to_string(i) + " is " + std::to_string(m.indices[i]) +
                        ", the submesh has " + std::to_string(V) + " vertices");
  for (float c : m.color)
    if (!(c >= 0 && c <= 1)) throw FormatError(Sub(s) + ": colour outside [0, 1]");
  if (!(m.opacity > 0 && m.opacity <= 1)) throw FormatError(Sub(s) + ": opacity outside (0, 1]");
}

void CheckBounds(const TriMesh& mesh) {
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(mesh.bounds_min[k]) || !std::isfinite(mesh.bounds_max[k]))
      throw FormatError("bounds are not finite");
  for (std::size_t s = 0; s < mesh.submeshes.size(); ++s) {
    const auto& p = mesh.submeshes[s].positions;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p[i] < mesh.bounds_min[i % 3] || p[i] > mesh.bounds_max[i % 3])
        throw FormatError(Sub(s) + ": vertex " + std::to_string(i / 3) + " lies outside the bounds");
  }
}

}  // namespace

bool IsSupportedMeshExtension(const std::string& extension) {
  std::string x = extension;
  for (char& c : x) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return x == ".stl" || x == ".obj" || x == ".dae" || x == ".ply";
}

std::size_t TriMesh::triangles() const {
  std::size_t n = 0;
  for (const auto& m : submeshes) n += m.triangle_count();
  return n;
}

std::size_t TriMesh::vertices() const {
  std::size_t n = 0;
  for (const auto& m : submeshes) n += m.vertex_count();
  return n;
}

void TriMesh::ComputeBounds() {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 3; ++k) bounds_min[k] = kInf, bounds_max[k] = -kInf;
  for (const auto& m : submeshes)
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
      bounds_min[i % 3] = std::min(bounds_min[i % 3], m.positions[i]);
      bounds_max[i % 3] = std::max(bounds_max[i % 3], m.positions[i]);
    }
  if (!(bounds_min[0] <= bounds_max[0]))
    for (int k = 0; k < 3; ++k) bounds_min[k] = bounds_max[k] = 0;  // no vertices
}

std::string WriteTriMesh(const TriMesh& mesh) {
  if (mesh.submeshes.empty()) throw FormatError("the mesh has no submeshes");
  for (std::size_t s = 0; s < mesh.submeshes.size(); ++s) CheckSubmesh(mesh.submeshes[s], s);
  CheckBounds(mesh);
  std::size_t bytes = kHeaderBytes + kSubmeshEntryBytes * mesh.submeshes.size();
  for (const auto& m : mesh.submeshes) bytes += 24 * m.vertex_count() + 12 * m.triangle_count();
  std::string out;
  out.reserve(bytes);
  out.append(kMagic, sizeof kMagic);
  PutU32(out, kFormatVersion);
  PutU32(out, static_cast<std::uint32_t>(mesh.submeshes.size()));
  for (float f : mesh.bounds_min) PutF32(out, f);
  for (float f : mesh.bounds_max) PutF32(out, f);
  for (const auto& m : mesh.submeshes) {
    PutU32(out, static_cast<std::uint32_t>(m.vertex_count()));
    PutU32(out, static_cast<std::uint32_t>(m.triangle_count()));
    for (float c : m.color) PutF32(out, c);
    PutF32(out, m.opacity);
    PutU32(out, m.has_color ? 1u : 0u);
  }
  for (const auto& m : mesh.submeshes) {
    for (float f : m.positions) PutF32(out, f);
    for (float f : m.normals) PutF32(out, f);
    for (std::uint32_t i : m.indices) PutU32(out, i);
  }
  return out;
}

TriMesh ReadTriMesh(std::string_view bytes, const FormatLimits& limits) {
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t size = bytes.size();
  if (size < kHeaderBytes) throw FormatError("file has " + std::to_string(size) + " bytes, shorter than the header");
  if (std::memcmp(p, kMagic, sizeof kMagic) != 0) throw FormatError("not a chaindyn mesh (bad magic)");
  const std::uint32_t version = GetU32(p + 8);
  if (version != kFormatVersion)
    throw FormatError("version " + std::to_string(version) + ", this reader knows " + std::to_string(kFormatVersion));
  const std::size_t S = GetU32(p + 12);
  if (S == 0 || S > limits.max_submeshes)
    throw FormatError("submesh count " + std::to_string(S) + " is outside [1, " + std::to_string(limits.max_submeshes) + "]");
  if (size < kHeaderBytes + kSubmeshEntryBytes * S) throw FormatError("file ends inside the submesh table");
  TriMesh mesh;
  for (int k = 0; k < 3; ++k) mesh.bounds_min[k] = GetF32(p + 16 + 4 * k), mesh.bounds_max[k] = GetF32(p + 28 + 4 * k);
  // Sizes first, in 64-bit arithmetic (counts are u32: no overflow), against the limits and the length.
  std::uint64_t expected = kHeaderBytes + kSubmeshEntryBytes * S, triangles = 0, vertices = 0;
  mesh.submeshes.resize(S);
  for (std::size_t s = 0; s < S; ++s) {
    const unsigned char* e = p + kHeaderBytes + kSubmeshEntryBytes * s;
    const std::uint64_t V = GetU32(e), T = GetU32(e + 4);
    vertices += V, triangles += T;
    expected += 24 * V + 12 * T;
    Submesh& m = mesh.submeshes[s];
    for (int k = 0; k < 4; ++k) m.color[k] = GetF32(e + 8 + 4 * k);
    m.opacity = GetF32(e + 24);
    const std::uint32_t flags = GetU32(e + 28);
    if (flags > 1) throw FormatError(Sub(s) + ": unknown flags " + std::to_string(flags));
    m.has_color = flags & 1u;
  }
  if (triangles > limits.max_triangles)
    throw FormatError("has " + std::to_string(triangles) + " triangles, the limit is " + std::to_string(limits.max_triangles));
  if (vertices > limits.max_vertices)
    throw FormatError("has " + std::to_string(vertices) + " vertices, the limit is " + std::to_string(limits.max_vertices));
  if (expected != size)
    throw FormatError("file has " + std::to_string(size) + " bytes, its counts need " + std::to_string(expected));
  const unsigned char* q = p + kHeaderBytes + kSubmeshEntryBytes * S;
  for (std::size_t s = 0; s < S; ++s) {
    const unsigned char* e = p + kHeaderBytes + kSubmeshEntryBytes * s;
    const std::size_t V = GetU32(e), T = GetU32(e + 4);
    Submesh& m = mesh.submeshes[s];
    m.positions.resize(3 * V), m.normals.resize(3 * V), m.indices.resize(3 * T);
    for (auto& f : m.positions) f = GetF32(q), q += 4;
    for (auto& f : m.normals) f = GetF32(q), q += 4;
    for (auto& i : m.indices) i = GetU32(q), q += 4;
    CheckSubmesh(m, s);
  }
  CheckBounds(mesh);
  return mesh;
}

}  // namespace chaindyn::meshconv
