// chaindyn/fuzz/fuzz_mesh.cpp — libFuzzer targets fuzz_mesh_stl / fuzz_mesh_obj / fuzz_mesh_dae:
// chaindyn::render::LoadMesh on arbitrary bytes written to a file with the target's extension
// (CHAINDYN_FUZZ_MESH_EXT, set by fuzz/CMakeLists.txt). LoadMesh takes a path and picks the
// assimp importer by extension, so the bytes go through a file in a private tmpfs folder.
//
// Contract under test (render/mesh_cache.hpp): a bad file throws MeshError, never anything
// else, never a crash, hang or leak. A mesh that loads must be safe to draw: every index
// inside its part's vertices, positions finite, normals unit length, the triangle count within
// the limit and equal to the parts' sum.
//
// Coverage note: assimp is Debian's uninstrumented shared library, so libFuzzer's coverage
// feedback comes from mesh_cache.cpp (and the C++ runtime) only, and ASan sees assimp's heap
// through malloc/free interception but not its out-of-bounds reads. See docs/fuzzing.md.
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_util.hpp"
#include "render/mesh_cache.hpp"

#ifndef CHAINDYN_FUZZ_MESH_EXT
#error "define CHAINDYN_FUZZ_MESH_EXT (\".stl\", \".obj\" or \".dae\")"
#endif

namespace {

using chaindyn::fuzz::Fail;

struct Setup {
  chaindyn::fuzz::TempDir dir;
  std::filesystem::path file = dir.path() / (std::string("input") + CHAINDYN_FUZZ_MESH_EXT);
  chaindyn::render::MeshLimits limits;
  Setup() {
    limits.max_file_bytes = 1u << 20;
    limits.max_triangles = 200'000;
  }
};

void CheckMesh(const chaindyn::render::Mesh& mesh, const chaindyn::render::MeshLimits& limits) {
  std::size_t triangles = 0, vertices = 0;
  if (mesh.parts.empty()) Fail("a loaded mesh has no parts");
  for (const auto& part : mesh.parts) {
    if (part.positions.size() % 3 != 0 || part.normals.size() != part.positions.size()) Fail("position/normal sizes");
    if (part.indices.size() % 3 != 0) Fail("index count not a multiple of 3");
    const std::size_t nv = part.positions.size() / 3;
    for (std::uint32_t i : part.indices)
      if (i >= nv) Fail("index outside the part's vertices");
    for (float p : part.positions)
      if (!std::isfinite(p)) Fail("position not finite");
    for (std::size_t v = 0; v < nv; ++v) {
      const float* n = &part.normals[3 * v];
      const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (!(std::fabs(len - 1.0f) < 1e-3f)) Fail("normal not unit length");
    }
    for (float c : {part.color.r, part.color.g, part.color.b, part.color.a})
      if (!(c >= 0.0f && c <= 1.0f)) Fail("colour outside [0, 1]");
    triangles += part.indices.size() / 3;
    vertices += nv;
  }
  if (triangles == 0 || triangles != mesh.triangles) Fail("triangle count");
  if (triangles > limits.max_triangles) Fail("triangle limit not enforced");
  if (vertices != mesh.vertices) Fail("vertex count");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Setup setup;
  chaindyn::fuzz::WriteFile(setup.file, data, size);
  try {
    const auto mesh = chaindyn::render::LoadMesh(setup.file, setup.limits);
    if (!mesh) Fail("LoadMesh returned null");
    CheckMesh(*mesh, setup.limits);
  } catch (const chaindyn::render::MeshError&) {
    // rejected with a message: fine
  }
  return 0;
}
