// The importer in process: COLLADA unit, up axis (ignored as rviz does, or honoured), cameras
// and lights dropped, node transforms, submeshes and materials, opacity 0, the files assimp may
// open, STL header checks, PLY.
#include "meshconv/import.hpp"

#include <assimp/postprocess.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <fstream>
#include <sstream>

#include "meshconv_test_util.hpp"

namespace chaindyn::meshconv {
namespace {

struct Box {
  float lo[3], hi[3];
};
Box BoundsOf(const Submesh& m) {
  Box b{{1e30f, 1e30f, 1e30f}, {-1e30f, -1e30f, -1e30f}};
  for (size_t i = 0; i < m.positions.size(); ++i)
    b.lo[i % 3] = std::min(b.lo[i % 3], m.positions[i]), b.hi[i % 3] = std::max(b.hi[i % 3], m.positions[i]);
  return b;
}
void ExpectBox(const Submesh& m, std::initializer_list<float> lo, std::initializer_list<float> hi) {
  const Box b = BoundsOf(m);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(b.lo[k], lo.begin()[k], 1e-6) << "axis " << k;
    EXPECT_NEAR(b.hi[k], hi.begin()[k], 1e-6) << "axis " << k;
  }
}

ImportResult Import(const std::string& name, const std::string& bytes, std::vector<InputFile> more = {},
                    const ImportLimits& limits = {}) {
  more.push_back({name, bytes});
  return ImportMesh(more, name, limits);
}

ImportLimits Honour() {
  ImportLimits l;
  l.collada_up_axis = ColladaUpAxis::kHonour;
  return l;
}

std::string Regression(const std::string& rel) {
  std::ifstream in(std::string(CHAINDYN_SOURCE_DIR) + "/tests/data/regressions/" + rel, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The submesh with this red component (submesh order follows the materials).
const Submesh& ByRed(const TriMesh& m, float r) {
  for (const Submesh& s : m.submeshes)
    if (std::abs(s.color[0] - r) < 1e-6) return s;
  ADD_FAILURE() << "no submesh with red " << r;
  return m.submeshes.at(0);
}

TEST(Import, ColladaNodesBecomeSubmeshesWithTheirTransformsAndMaterials) {
  const ImportResult r = Import("two.dae", test::TwoNodeDae("1", "Z_UP", 0.5, "0.25"));
  ASSERT_EQ(r.mesh.submeshes.size(), 2u);
  const Submesh& a = ByRed(r.mesh, 0.9f);
  const Submesh& b = ByRed(r.mesh, 0.1f);
  // a: (0,0,0) (1,0,0) (0,1,0) scaled by 2, then moved by (0.5, 0, 0)
  ExpectBox(a, {0.5f, 0, 0}, {2.5f, 2, 0});
  ExpectBox(b, {0, 0, 0}, {0, 1, 1});
  EXPECT_TRUE(a.has_color);
  EXPECT_NEAR(a.opacity, 0.25f, 1e-6);
  EXPECT_NEAR(b.color[2], 0.9f, 1e-6);
  EXPECT_EQ(b.opacity, 1.0f);
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_EQ(r.mesh.bounds_max[0], 2.5f);
}

// rviz's rule (the default): <up_axis> is ignored, the file's coordinates are the link's; the
// unit applies.
TEST(Import, ColladaUpAxisIsIgnoredByDefaultAndTheUnitApplies) {
  for (const char* up : {"Y_UP", "X_UP", "Z_UP"}) {
    const ImportResult r = Import("y.dae", test::TwoNodeDae("0.001", up, 500, ""));
    ExpectBox(ByRed(r.mesh, 0.9f), {0.5f, 0, 0}, {0.502f, 0.002f, 0});
    ExpectBox(ByRed(r.mesh, 0.1f), {0, 0, 0}, {0, 0.001f, 0.001f});
  }
  // The regression package: a Y_UP file authored in Z-up coordinates (as rviz draws it) stands
  // upright, its 0.3 m bar along +z.
  const ImportResult bar = Import("upper_arm.dae", Regression("collada_y_up/meshes/upper_arm.dae"));
  ASSERT_EQ(bar.mesh.submeshes.size(), 2u);
  EXPECT_NEAR(bar.mesh.bounds_max[2], 0.3f, 1e-6);
  EXPECT_NEAR(bar.mesh.bounds_max[0], 0.12f, 1e-6);
  EXPECT_NEAR(bar.mesh.bounds_min[1], -0.02f, 1e-6);
  // honoured, it lies along -y
  const ImportResult turned = Import("upper_arm.dae", Regression("collada_y_up/meshes/upper_arm.dae"), {}, Honour());
  EXPECT_NEAR(turned.mesh.bounds_min[1], -0.3f, 1e-6);
  EXPECT_NEAR(turned.mesh.bounds_max[2], 0.02f, 1e-6);
}

// Gazebo's rule, on request: <up_axis> honoured.
TEST(Import, ColladaYUpIsTurnedOntoZWhenHonoured) {
  // Y_UP: p_link = (x, -z, y); millimetres
  const ImportResult r = Import("y.dae", test::TwoNodeDae("0.001", "Y_UP", 500, ""), {}, Honour());
  const Submesh& a = ByRed(r.mesh, 0.9f);
  const Submesh& b = ByRed(r.mesh, 0.1f);
  ExpectBox(a, {0.5f, 0, 0}, {0.502f, 0, 0.002f});
  ExpectBox(b, {0, -0.001f, 0}, {0, 0, 0.001f});
  // the same shape declared Z_UP keeps its coordinates
  const ImportResult z = Import("z.dae", test::TwoNodeDae("0.001", "Z_UP", 500, ""), {}, Honour());
  ExpectBox(ByRed(z.mesh, 0.9f), {0.5f, 0, 0}, {0.502f, 0.002f, 0});
  // normals turn with the vertices: b lies in the file's x = 0 plane, so its normal stays along x
  EXPECT_NEAR(std::abs(b.normals[0]), 1.0f, 1e-6);
}

// An upper-arm COLLADA whose two cameras share a name (and with a light): assimp's structure
// validation refused the file; cameras and lights are dropped before it, so the arm converts,
// the same as the file without them.
TEST(Import, CamerasAndLightsAreDroppedBeforeValidation) {
  const std::string dae = Regression("dae_duplicate_cameras/meshes/upper_arm.dae");
  ASSERT_NE(dae.find("<instance_camera url=\"#cam2\"/>"), std::string::npos);
  const ImportResult r = Import("upper_arm.dae", dae);
  ASSERT_EQ(r.mesh.submeshes.size(), 1u);
  EXPECT_EQ(r.mesh.triangles(), 12u);
  EXPECT_NEAR(r.mesh.bounds_max[2], 0.3f, 1e-6);
  EXPECT_NEAR(r.mesh.submeshes[0].color[2], 0.8f, 1e-6);
  EXPECT_TRUE(r.warnings.empty());
  // The file assimp's validation refused: read it as before (validation with the cameras).
  Assimp::Importer importer;
  EXPECT_EQ(importer.ReadFileFromMemory(dae.data(), dae.size(), aiProcess_ValidateDataStructure, "dae"), nullptr);
  EXPECT_NE(std::string(importer.GetErrorString()).find("Camera"), std::string::npos) << importer.GetErrorString();
}

TEST(Import, OpacityZeroIsOpaqueWithAWarning) {
  const ImportResult r = Import("t.dae", test::TwoNodeDae("1", "Z_UP", 0, "0"));
  EXPECT_EQ(ByRed(r.mesh, 0.9f).opacity, 1.0f);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("material 'A' has opacity 0, taken as opaque"), std::string::npos) << r.warnings[0];
}

TEST(Import, ObjReadsItsMtlBesideItAndNothingElse) {
  const std::string mtl = "newmtl red\nKd 0.8 0.1 0.1\n";
  ImportResult r = Import("c.obj", test::CubeObj("c.mtl"), {{"c.mtl", mtl}});
  ASSERT_EQ(r.mesh.submeshes.size(), 1u);
  EXPECT_TRUE(r.mesh.submeshes[0].has_color);
  EXPECT_NEAR(r.mesh.submeshes[0].color[0], 0.8f, 1e-6);
  EXPECT_EQ(r.mesh.triangles(), 12u);
  // paths, and an MTL under another extension, are refused: no colour, a warning naming it
  for (const std::string lib : {"../c.mtl", "/etc/hostname", "sub/c.mtl", "c.stl"}) {
    r = Import("d.obj", test::CubeObj(lib), {{"c.mtl", mtl}, {"c.stl", mtl}});
    ASSERT_EQ(r.mesh.submeshes.size(), 1u) << lib;
    EXPECT_NE(r.mesh.submeshes[0].color[0], 0.8f) << lib;  // not the MTL's red
    const bool named = std::any_of(r.warnings.begin(), r.warnings.end(),
                                   [&](const std::string& w) { return w.find("refused to open '" + lib) != std::string::npos; });
    EXPECT_TRUE(named) << lib;
  }
}

TEST(Import, OnlyTheExtensionsImporterRuns) {
  // MTL text named .stl is parsed as an STL (and fails), never as anything else
  const std::string mtl = "newmtl red\nKd 0.8 0.1 0.1\n";
  EXPECT_THROW(Import("c.stl", mtl), ImportError);
  // an OBJ's bytes named .dae are not an OBJ
  EXPECT_THROW(Import("c.dae", test::CubeObj("")), ImportError);
  EXPECT_THROW(Import("c.3ds", "x"), ImportError);
}

TEST(Import, StlHeaderIsCheckedBeforeParsing) {
  std::string head(84, '\0');
  head[80] = 12;  // declares 12 triangles
  try {
    CheckStlHeader(head, 84 + 50 * 5, {});
    ADD_FAILURE();
  } catch (const ImportError& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt binary STL: declares 12 triangles (684 bytes) but the file has 334"),
              std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(CheckStlHeader(head, 84 + 50 * 12, {}));
  ImportLimits ten;
  ten.max_triangles = 10;
  EXPECT_THROW(CheckStlHeader(head, 84 + 50 * 12, ten), ImportError);
  EXPECT_THROW(CheckStlHeader("abc", 3, {}), ImportError);
  EXPECT_NO_THROW(CheckStlHeader("solid x\n", 8, {}));  // ASCII: the parser decides
}

TEST(Import, PlyTriangles) {
  const std::string ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                          "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 0 2\n3 0 1 2\n";
  const ImportResult r = Import("p.ply", ply);
  ASSERT_EQ(r.mesh.submeshes.size(), 1u);
  ExpectBox(r.mesh.submeshes[0], {0, 0, 0}, {1, 0, 2});
  EXPECT_FALSE(r.mesh.submeshes[0].has_color);
}

TEST(Import, InstancedTrianglesCountAgainstTheLimit) {
  // one triangle instanced by 3 nodes: 3 triangles once baked
  std::string dae = test::TwoNodeDae("1", "Z_UP", 0, "");
  const std::string extra = "<node id=\"x1\"><instance_geometry url=\"#a\"/></node><node id=\"x2\"><instance_geometry url=\"#a\"/></node>";
  dae.insert(dae.find("</visual_scene>"), extra);
  ImportLimits three;
  three.max_triangles = 3;
  EXPECT_THROW(ImportMesh({{"i.dae", dae}}, "i.dae", three), ImportError);
  three.max_triangles = 4;
  EXPECT_EQ(ImportMesh({{"i.dae", dae}}, "i.dae", three).mesh.triangles(), 4u);
}

}  // namespace
}  // namespace chaindyn::meshconv
