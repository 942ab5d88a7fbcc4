// chaindyn/meshconv/import.hpp — one mesh file (STL, OBJ with its MTL, COLLADA, PLY) to a
// TriMesh through assimp. Runs inside chaindyn-meshconv, never in the server.
//
// Input: the files, already read into memory (the converter reads its private folder before it
// drops the right to open files). assimp sees only these bytes through an in-memory file
// system: the main file under its own name and, for an OBJ, the sibling files whose names end
// in ".mtl" (an `mtllib` naming anything else, a path with '/', or a missing file is refused
// with a warning). Only the one importer the main file's extension names is registered, so the
// bytes are never sniffed into another format.
//
// Geometry: triangles only (points and lines dropped), node transforms baked in, smooth normals
// generated with a 60 degree crease angle (STL's per-face normals are dropped first). Cameras
// and lights are dropped before assimp validates the scene (they draw nothing, and a file whose
// cameras share a name would fail the validation). COLLADA: <unit meter> applied; <up_axis> as
// ImportLimits::collada_up_axis says:
//   kIgnore (default, the rule of rviz and of hpp-fcl/coal, which Pinocchio uses): the file's
//     coordinates are the link frame's whatever <up_axis> says (rviz 2 sets assimp's
//     AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION; rviz 1 and coal skip the root node's
//     transform, where assimp puts the up-axis turn); vendors check their robots in rviz, so
//     their meshes are authored for it;
//   kHonour: assimp turns X_UP/Z_UP into its Y-up convention and the result is turned from Y
//     up to the link frame's Z up, p_link = R_x(+90 deg) p_assimp = (x, -z, y), so a Z_UP file
//     keeps its coordinates and a Y_UP file has its +y turned onto +z.
//
// Materials: one submesh per assimp mesh, with its material's diffuse colour and
//   opacity = AI_MATKEY_OPACITY if the file gives one, else the diffuse alpha;
// an opacity of 0 (CAD exports write it for "not set") is taken as 1 with a warning.
// STL, PLY and assimp's default material give no colour (has_color = false). An OBJ `usemtl`
// naming a material no MTL defines gets assimp's grey (0.6, 0.6, 0.6).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "meshconv/format.hpp"

namespace chaindyn::meshconv {

struct InputFile {
  std::string name;   // a plain file name (no '/'), e.g. "link1.obj", "link1.mtl"
  std::string bytes;
};

// What a COLLADA file's <up_axis> does (the header).
enum class ColladaUpAxis { kIgnore, kHonour };

struct ImportLimits {
  std::size_t max_triangles = 2'000'000;  // after baking node instances, over all submeshes
  ColladaUpAxis collada_up_axis = ColladaUpAxis::kIgnore;
};

struct ImportResult {
  TriMesh mesh;
  std::vector<std::string> warnings;
};

// A mesh that cannot be converted: unsupported, corrupt, empty, too big.
class ImportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Binary STL: 80-byte header, u32 triangle count n, then n records of 50 bytes; an ASCII STL
// starts with "solid" (some binary exporters write "solid" into the header too, hence the size
// test first). `head` is the file's first 84 bytes (or all of a shorter file) and `size` its
// length: a binary file whose size does not match its count, or whose count is 0 or over the
// limit, is refused before anything parses it. Throws ImportError.
void CheckStlHeader(std::string_view head, std::uint64_t size, const ImportLimits& limits);

// Converts files[main]. Throws ImportError (or std::bad_alloc under a memory limit).
ImportResult ImportMesh(const std::vector<InputFile>& files, const std::string& main, const ImportLimits& limits = {});

}  // namespace chaindyn::meshconv
