// chaindyn/fuzz/fuzz_mesh.cpp — libFuzzer targets fuzz_mesh_stl / _obj / _dae / _ply: the code
// chaindyn-meshconv runs, in process: meshconv::ImportMesh on arbitrary bytes named with the
// target's extension (CHAINDYN_FUZZ_MESH_EXT, set by fuzz/CMakeLists.txt), then the converted
// mesh through WriteTriMesh and ReadTriMesh (what the renderer reads).
//
// Contract under test (meshconv/import.hpp, meshconv/format.hpp): a bad file throws ImportError,
// never anything else. A mesh that imports must be writable and read back equal: every index
// inside its submesh's vertices, positions finite, normals unit length, colours and opacity in
// range, the triangle count within the limit. Crashes and memory exhaustion inside assimp are
// findings here even though the server is safe from them (the converter runs confined: a crash
// there is a clean 422); fuzz/known/ keeps the reproducers, and tests/meshconv converts each.
//
// Coverage note: assimp is Debian's uninstrumented shared library, so libFuzzer's coverage
// feedback comes from meshconv's code (and the C++ runtime) only. See docs/fuzzing.md.
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_util.hpp"
#include "meshconv/format.hpp"
#include "meshconv/import.hpp"

#ifndef CHAINDYN_FUZZ_MESH_EXT
#error "define CHAINDYN_FUZZ_MESH_EXT (\".stl\", \".obj\", \".dae\" or \".ply\")"
#endif

namespace {

using chaindyn::fuzz::Fail;
namespace mc = chaindyn::meshconv;

void CheckMesh(const mc::TriMesh& mesh, const mc::ImportLimits& limits) {
  if (mesh.submeshes.empty()) Fail("an imported mesh has no submeshes");
  for (const auto& part : mesh.submeshes) {
    if (part.positions.size() % 3 != 0 || part.normals.size() != part.positions.size()) Fail("position/normal sizes");
    if (part.indices.size() % 3 != 0) Fail("index count not a multiple of 3");
    const std::size_t nv = part.vertex_count();
    for (std::uint32_t i : part.indices)
      if (i >= nv) Fail("index outside the submesh's vertices");
    for (float p : part.positions)
      if (!std::isfinite(p)) Fail("position not finite");
    for (std::size_t v = 0; v < nv; ++v) {
      const float* n = &part.normals[3 * v];
      const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (!(std::fabs(len - 1.0f) < 1e-3f)) Fail("normal not unit length");
    }
    for (float c : part.color)
      if (!(c >= 0.0f && c <= 1.0f)) Fail("colour outside [0, 1]");
    if (!(part.opacity > 0.0f && part.opacity <= 1.0f)) Fail("opacity outside (0, 1]");
  }
  if (mesh.triangles() == 0 || mesh.triangles() > limits.max_triangles) Fail("triangle count");
  const mc::TriMesh back = mc::ReadTriMesh(mc::WriteTriMesh(mesh));
  if (back.triangles() != mesh.triangles() || back.vertices() != mesh.vertices()) Fail("round trip");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  mc::ImportLimits limits;
  limits.max_triangles = 200'000;
  const std::string name = std::string("input") + CHAINDYN_FUZZ_MESH_EXT;
  std::vector<mc::InputFile> files{{name, std::string(reinterpret_cast<const char*>(data), size)}};
  try {
    CheckMesh(mc::ImportMesh(files, name, limits).mesh, limits);
  } catch (const mc::ImportError&) {
    // refused with a message: fine
  } catch (const mc::FormatError& e) {
    Fail((std::string("an imported mesh breaks the format: ") + e.what()).c_str());
  }
  return 0;
}
