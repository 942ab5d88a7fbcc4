// chaindyn/meshconv/format.hpp — the project's own triangle mesh format (".cdm"), written by
// chaindyn-meshconv (the only code that runs assimp) and read by the renderer.
//
// Little endian throughout; every size is checked against the file length before it is used.
//
//   offset  size        field
//   0       8           magic "CDMESH\r\n" (43 44 4D 45 53 48 0D 0A)
//   8       4   u32     version (kFormatVersion = 1)
//   12      4   u32     submesh count S (1 .. limits.max_submeshes)
//   16      24  f32[6]  bounds: min x y z, max x y z of every vertex (metres)
//   40      32 S        submesh table, per submesh:
//                         u32 vertex count V, u32 triangle count T,
//                         f32[4] diffuse colour r g b a (0..1), f32 opacity (0..1],
//                         u32 flags (bit 0: the file gave a colour; the other bits are 0)
//   40+32S  ...         per submesh in table order: f32[3V] positions (metres, link frame,
//                         Z up), f32[3V] unit normals, u32[3T] vertex indices (< V)
//
// The file length equals 40 + 32 S + sum over submeshes of (24 V + 12 T) exactly. Values are
// finite, bounds contain every vertex, every index is below its submesh's V, V and T are >= 1.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace chaindyn::meshconv {

inline constexpr char kMagic[8] = {'C', 'D', 'M', 'E', 'S', 'H', '\r', '\n'};
inline constexpr std::uint32_t kFormatVersion = 1;
inline constexpr std::size_t kHeaderBytes = 40;
inline constexpr std::size_t kSubmeshEntryBytes = 32;

struct Submesh {
  std::vector<float> positions;         // 3 per vertex, metres
  std::vector<float> normals;           // 3 per vertex, unit length
  std::vector<std::uint32_t> indices;   // 3 per triangle
  float color[4] = {0.7f, 0.7f, 0.72f, 1.0f};  // diffuse r g b a
  float opacity = 1.0f;                 // (0, 1]: what the renderer uses as alpha
  bool has_color = false;               // the file gave this submesh a material colour
  std::size_t vertex_count() const { return positions.size() / 3; }
  std::size_t triangle_count() const { return indices.size() / 3; }
};

struct TriMesh {
  std::vector<Submesh> submeshes;
  float bounds_min[3] = {0, 0, 0};
  float bounds_max[3] = {0, 0, 0};
  std::size_t triangles() const;
  std::size_t vertices() const;
  void ComputeBounds();  // bounds of every vertex
};

struct FormatLimits {
  std::size_t max_submeshes = 4096;
  std::size_t max_triangles = 2'000'000;  // over all submeshes
  std::size_t max_vertices = 6'000'000;   // over all submeshes
};

// A converted file that is not a valid .cdm (the message names the field and the numbers).
class FormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The source formats chaindyn-meshconv converts, by file extension (any case, with the dot):
// ".stl", ".obj" (with its ".mtl"), ".dae" (COLLADA), ".ply".
bool IsSupportedMeshExtension(const std::string& extension);

// The bytes of `mesh` (throws FormatError if it breaks an invariant above).
std::string WriteTriMesh(const TriMesh& mesh);
// Parses and validates `bytes`; throws FormatError.
TriMesh ReadTriMesh(std::string_view bytes, const FormatLimits& limits = {});

}  // namespace chaindyn::meshconv
