// tools/meshgen/robots.hpp — the mesh files of every bundled robot, in each link's frame.
#pragma once

#include <string>
#include <vector>

#include "meshgen/mesh.hpp"

namespace meshgen {

struct MeshFile {
  std::string path;   // relative to robots/, e.g. "panda/meshes/link1.stl"
  Mesh mesh;
};

// Every bundled mesh. The format follows the file extension (.stl binary, .obj, .dae).
std::vector<MeshFile> AllRobotMeshes();
// The file's bytes for its extension.
std::string Encode(const MeshFile& file);

}  // namespace meshgen
