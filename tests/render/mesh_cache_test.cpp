// Mesh loading: the three formats, COLLADA units and up-axis, limits, bad files, the cache.
#include "render/mesh_cache.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "render_test_robots.hpp"

namespace chaindyn::render {
namespace {
namespace fs = std::filesystem;

std::string Dae(const std::string& unit_meter, const std::string& up, const std::string& positions) {
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="u" meter=")" + unit_meter + R"("/><up_axis>)" + up + R"(</up_axis></asset>
  <library_effects><effect id="red-fx"><profile_COMMON><technique sid="common"><phong>
    <diffuse><color>0.8 0.1 0.1 1</color></diffuse></phong></technique></profile_COMMON></effect></library_effects>
  <library_materials><material id="red" name="red"><instance_effect url="#red-fx"/></material></library_materials>
  <library_geometries><geometry id="tri" name="tri"><mesh>
    <source id="tri-pos"><float_array id="tri-pos-array" count="9">)" + positions + R"(</float_array>
      <technique_common><accessor source="#tri-pos-array" count="3" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="tri-vtx"><input semantic="POSITION" source="#tri-pos"/></vertices>
    <triangles material="mat" count="1"><input semantic="VERTEX" source="#tri-vtx" offset="0"/><p>0 1 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="Scene"><node id="n" name="n">
    <instance_geometry url="#tri"><bind_material><technique_common>
      <instance_material symbol="mat" target="#red"/></technique_common></bind_material></instance_geometry>
  </node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>
)";
}

void ExpectBox(const AlignedBox3d& b, const Vector3d& lo, const Vector3d& hi, double tol = 1e-6) {
  EXPECT_LT((b.min() - lo).cwiseAbs().maxCoeff(), tol) << b.min().transpose();
  EXPECT_LT((b.max() - hi).cwiseAbs().maxCoeff(), tol) << b.max().transpose();
}

std::string LoadError(const fs::path& path, const MeshLimits& limits = {}) {
  try {
    LoadMesh(path, limits);
  } catch (const MeshError& e) {
    EXPECT_EQ(e.path(), path);
    return e.what();
  }
  ADD_FAILURE() << "no MeshError for " << path;
  return "";
}

class MeshFiles : public ::testing::Test {
 protected:
  fs::path dir = test::TempDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
  void TearDown() override { fs::remove_all(dir); }
};

TEST_F(MeshFiles, BinaryStlBoxLoadsWithOutwardNormals) {
  test::WriteBinaryStl(dir / "box.stl", test::BoxTriangles(Vector3d(-0.1, -0.2, 0), Vector3d(0.1, 0.2, 0.5)));
  const auto mesh = LoadMesh(dir / "box.stl");
  EXPECT_EQ(mesh->triangles, 12u);
  ExpectBox(mesh->bounds, Vector3d(-0.1, -0.2, 0), Vector3d(0.1, 0.2, 0.5));
  // 60 degree crease: the box keeps hard edges, so every normal is an axis and points outwards
  const Vector3d centre(0, 0, 0.25);
  ASSERT_EQ(mesh->parts.size(), 1u);
  const MeshPart& part = mesh->parts[0];
  EXPECT_FALSE(part.has_color);
  for (size_t v = 0; v < part.positions.size() / 3; ++v) {
    const Vector3d p(part.positions[3 * v], part.positions[3 * v + 1], part.positions[3 * v + 2]);
    const Vector3d n(part.normals[3 * v], part.normals[3 * v + 1], part.normals[3 * v + 2]);
    EXPECT_NEAR(n.norm(), 1.0, 1e-6);
    EXPECT_NEAR(n.cwiseAbs().maxCoeff(), 1.0, 1e-6) << n.transpose();
    EXPECT_GT(n.dot(p - centre), 0.0);
  }
}

TEST_F(MeshFiles, AsciiStlLoads) {
  test::WriteText(dir / "t.STL", "solid t\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n"
                                 "   vertex 0 2 0\n  endloop\n endfacet\nendsolid t\n");
  const auto mesh = LoadMesh(dir / "t.STL");
  EXPECT_EQ(mesh->triangles, 1u);
  ExpectBox(mesh->bounds, Vector3d(0, 0, 0), Vector3d(1, 2, 0));
}

TEST_F(MeshFiles, ObjWithMaterialKeepsItsColour) {
  test::WriteText(dir / "c.mtl", "newmtl green\nKd 0.1 0.9 0.2\n");
  std::string obj = "mtllib c.mtl\nusemtl green\n";
  for (int i = 0; i < 8; ++i)
    obj += "v " + std::to_string(i & 1) + " " + std::to_string((i >> 1) & 1) + " " + std::to_string((i >> 2) & 1) + "\n";
  obj += "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";  // quads: triangulated
  test::WriteText(dir / "c.obj", obj);
  const auto mesh = LoadMesh(dir / "c.obj");
  EXPECT_EQ(mesh->triangles, 12u);
  ExpectBox(mesh->bounds, Vector3d(0, 0, 0), Vector3d(1, 1, 1));
  ASSERT_EQ(mesh->parts.size(), 1u);
  EXPECT_TRUE(mesh->parts[0].has_color);
  EXPECT_NEAR(mesh->parts[0].color.g, 0.9f, 1e-6);
  EXPECT_NEAR(mesh->parts[0].color.r, 0.1f, 1e-6);
}

TEST_F(MeshFiles, ColladaZUpInMillimetresKeepsItsCoordinatesInMetres) {
  test::WriteText(dir / "z.dae", Dae("0.001", "Z_UP", "0 0 0 100 0 0 0 0 200"));
  const auto mesh = LoadMesh(dir / "z.dae");
  EXPECT_EQ(mesh->triangles, 1u);
  ExpectBox(mesh->bounds, Vector3d(0, 0, 0), Vector3d(0.1, 0, 0.2));
  ASSERT_EQ(mesh->parts.size(), 1u);
  EXPECT_TRUE(mesh->parts[0].has_color);
  EXPECT_NEAR(mesh->parts[0].color.r, 0.8f, 1e-6);
}

// Honoured on request (MeshLimits::convert.collada_honour_up_axis, Gazebo's reading): the
// file's up axis is turned onto the link's +z.
TEST_F(MeshFiles, ColladaUpAxisTurnsTheFileUpOntoZWhenHonoured) {
  MeshLimits honour;
  honour.convert.collada_honour_up_axis = true;
  // Y_UP: the file's +y is up, so it becomes the link's +z (x stays, y -> z, z -> -y)
  test::WriteText(dir / "y.dae", Dae("1", "Y_UP", "0 0 0 0.1 0 0 0 0.2 0"));
  ExpectBox(LoadMesh(dir / "y.dae", honour)->bounds, Vector3d(0, 0, 0), Vector3d(0.1, 0, 0.2));
  test::WriteText(dir / "y2.dae", Dae("1", "Y_UP", "0 0 0 0.1 0 0 0 0 0.3"));
  ExpectBox(LoadMesh(dir / "y2.dae", honour)->bounds, Vector3d(0, -0.3, 0), Vector3d(0.1, 0, 0));
  // X_UP: the file's +x is up (and its +y points along the link's -x), unit 1 cm
  test::WriteText(dir / "x.dae", Dae("0.01", "X_UP", "0 0 0 10 0 0 0 20 0"));
  ExpectBox(LoadMesh(dir / "x.dae", honour)->bounds, Vector3d(-0.2, 0, 0), Vector3d(0, 0, 0.1));
}

// By default <up_axis> is ignored, as rviz and coal do: the file's coordinates (with its unit)
// are the link's. The rule is part of the converted-file cache key: the same file read under
// the other rule is converted again, not served from the first conversion.
TEST_F(MeshFiles, ColladaUpAxisIsIgnoredByDefault) {
  test::WriteText(dir / "y.dae", Dae("1", "Y_UP", "0 0 0 0.1 0 0 0 0.2 0"));
  ExpectBox(LoadMesh(dir / "y.dae")->bounds, Vector3d(0, 0, 0), Vector3d(0.1, 0.2, 0));
  test::WriteText(dir / "x.dae", Dae("0.01", "X_UP", "0 0 0 10 0 0 0 20 0"));
  ExpectBox(LoadMesh(dir / "x.dae")->bounds, Vector3d(0, 0, 0), Vector3d(0.1, 0.2, 0));
  MeshLimits honour;
  honour.convert.collada_honour_up_axis = true;
  ExpectBox(LoadMesh(dir / "y.dae", honour)->bounds, Vector3d(0, 0, 0), Vector3d(0.1, 0, 0.2));
  ExpectBox(LoadMesh(dir / "y.dae")->bounds, Vector3d(0, 0, 0), Vector3d(0.1, 0.2, 0));
}

TEST_F(MeshFiles, MissingEmptyAndUnsupportedFilesAreClearErrors) {
  EXPECT_NE(LoadError(dir / "missing.stl").find("does not exist"), std::string::npos);
  test::WriteText(dir / "empty.stl", "");
  EXPECT_NE(LoadError(dir / "empty.stl").find("empty file"), std::string::npos);
  test::WriteBinaryStl(dir / "zero.stl", {});
  EXPECT_NE(LoadError(dir / "zero.stl").find("0 triangles"), std::string::npos);
  test::WriteText(dir / "m.3ds", "MM");
  EXPECT_NE(LoadError(dir / "m.3ds").find("unsupported mesh format"), std::string::npos);
  test::WriteText(dir / "m.ply", "ply\nformat ascii 1.0\nend_header\n");  // supported, but no faces
  EXPECT_FALSE(LoadError(dir / "m.ply").empty());
  EXPECT_NE(LoadError(dir).find("unsupported"), std::string::npos);  // a directory, no extension
  fs::create_directories(dir / "d.stl");
  EXPECT_NE(LoadError(dir / "d.stl").find("not a regular file"), std::string::npos);
}

TEST_F(MeshFiles, CorruptStlIsRefusedBeforeParsing) {
  // declares 12 triangles, holds 5
  auto tris = test::BoxTriangles(Vector3d::Zero(), Vector3d::Ones());
  tris.resize(5);
  test::WriteBinaryStl(dir / "short.stl", tris, 12);
  const std::string e = LoadError(dir / "short.stl");
  EXPECT_NE(e.find("corrupt binary STL"), std::string::npos) << e;
  EXPECT_NE(e.find("declares 12 triangles"), std::string::npos) << e;
  test::WriteText(dir / "tiny.stl", "abc");
  EXPECT_NE(LoadError(dir / "tiny.stl").find("too short"), std::string::npos);
}

TEST_F(MeshFiles, TenMillionTrianglesAreOverTheLimits) {
  // a sparse 500 MB binary STL declaring 10^7 triangles (its size matches the count)
  const std::uint32_t n = 10'000'000;
  {
    std::ofstream out(dir / "huge.stl", std::ios::binary);
    char header[80] = {};
    out.write(header, 80);
    out.write(reinterpret_cast<const char*>(&n), 4);
  }
  fs::resize_file(dir / "huge.stl", 84 + 50ull * n);
  std::string e = LoadError(dir / "huge.stl");
  EXPECT_NE(e.find("bytes, the limit is"), std::string::npos) << e;
  MeshLimits big_files;
  big_files.max_file_bytes = 1ull << 30;
  e = LoadError(dir / "huge.stl", big_files);
  EXPECT_NE(e.find("has 10000000 triangles, the limit is 2000000"), std::string::npos) << e;
  // the post-parse count is enforced for formats without a header count
  MeshLimits ten;
  ten.max_triangles = 10;
  test::WriteText(dir / "c.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                 "f 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"
                                 "f 1 2 3\nf 1 2 4\nf 1 3 4\n");
  e = LoadError(dir / "c.obj", ten);
  EXPECT_NE(e.find("has 11 triangles, the limit is 10"), std::string::npos) << e;
}

TEST_F(MeshFiles, GarbageIsAnErrorNotACrash) {
  std::mt19937 rng(5);
  std::string junk(4096, '\0');
  for (char& c : junk) c = static_cast<char>(rng());
  for (const char* name : {"g.dae", "g.obj", "g.stl"}) {
    test::WriteText(dir / name, junk);
    EXPECT_FALSE(LoadError(dir / name).empty()) << name;
  }
  test::WriteText(dir / "t.dae", "<?xml version=\"1.0\"?><COLLADA><library_geometries>");  // truncated XML
  EXPECT_FALSE(LoadError(dir / "t.dae").empty());
  test::WriteText(dir / "nan.stl", "solid t\n facet normal 0 0 1\n  outer loop\n   vertex nan 0 0\n   vertex 1 0 0\n"
                                   "   vertex 0 2 0\n  endloop\n endfacet\nendsolid t\n");
  EXPECT_FALSE(LoadError(dir / "nan.stl").empty());
}

TEST_F(MeshFiles, CacheLoadsOnceAndSharesAcrossThreads) {
  test::WriteBinaryStl(dir / "box.stl", test::BoxTriangles(Vector3d::Zero(), Vector3d::Ones()));
  MeshCache cache;
  std::vector<std::shared_ptr<const Mesh>> got(8);
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i) threads.emplace_back([&, i] { got[i] = cache.Get(dir / "box.stl"); });
  for (auto& t : threads) t.join();
  for (const auto& m : got) EXPECT_EQ(m.get(), got[0].get());
  EXPECT_EQ(cache.Get(dir / "." / "box.stl").get(), got[0].get());  // same file, other spelling
  EXPECT_EQ(cache.size(), 1u);
  // failures are cached while the file stays as it is, and a file that appears later is loaded
  std::string first, second;
  try { cache.Get(dir / "later.stl"); } catch (const MeshError& e) { first = e.what(); }
  try { cache.Get(dir / "later.stl"); } catch (const MeshError& e) { second = e.what(); }
  EXPECT_FALSE(first.empty());
  EXPECT_EQ(first, second);
  test::WriteBinaryStl(dir / "later.stl", test::BoxTriangles(Vector3d::Zero(), Vector3d::Ones()));
  EXPECT_EQ(cache.Get(dir / "later.stl")->triangles, 12u);
  cache.Clear();
  EXPECT_EQ(cache.size(), 0u);
  EXPECT_EQ(cache.bytes(), 0u);
}

// A file replaced on disk (a robot deleted and uploaded again under its name, maybe through
// another replica) is loaded again; an unchanged one is the same object.
TEST_F(MeshFiles, CacheReloadsAFileThatWasReplaced) {
  MeshCache cache;
  const fs::path p = dir / "part.stl";
  test::WriteBinaryStl(p, test::BoxTriangles(Vector3d::Zero(), Vector3d::Ones()));
  const auto a = cache.Get(p);
  EXPECT_EQ(cache.Get(p).get(), a.get());
  // New content in a new file renamed over the old one (as uploads are written).
  test::WriteBinaryStl(dir / "tmp.stl", test::BoxTriangles(Vector3d::Zero(), Vector3d(2, 3, 4)));
  fs::rename(dir / "tmp.stl", p);
  const auto b = cache.Get(p);
  EXPECT_NE(b.get(), a.get());
  ExpectBox(b->bounds, Vector3d::Zero(), Vector3d(2, 3, 4));
  ExpectBox(a->bounds, Vector3d::Zero(), Vector3d::Ones());  // a holder of the old mesh keeps it
  EXPECT_EQ(cache.size(), 1u);
}

// Bounded: beyond max_cache_bytes the least recently used meshes go; the bytes stay in bounds.
TEST_F(MeshFiles, CacheIsBoundedLeastRecentlyUsedFirst) {
  for (int i = 0; i < 6; ++i)
    test::WriteBinaryStl(dir / (std::to_string(i) + ".stl"), test::BoxTriangles(Vector3d::Zero(), Vector3d::Ones() * (i + 1)));
  MeshCache probe;
  probe.Get(dir / "0.stl");
  const std::size_t one = probe.bytes();
  ASSERT_GT(one, 12u * 3 * 3 * sizeof(float));
  MeshLimits limits;
  limits.max_cache_bytes = 3 * one + one / 2;  // room for three
  MeshCache cache(limits);
  const auto m0 = cache.Get(dir / "0.stl");
  cache.Get(dir / "1.stl");
  cache.Get(dir / "2.stl");
  EXPECT_EQ(cache.Get(dir / "0.stl").get(), m0.get());  // 0 is now the most recently used
  cache.Get(dir / "3.stl");                            // evicts 1, the least recently used
  EXPECT_EQ(cache.size(), 3u);
  EXPECT_LE(cache.bytes(), limits.max_cache_bytes);
  EXPECT_EQ(cache.Get(dir / "0.stl").get(), m0.get());  // still cached
  for (int i = 4; i < 6; ++i) cache.Get(dir / (std::to_string(i) + ".stl"));
  EXPECT_EQ(cache.size(), 3u);
  EXPECT_LE(cache.bytes(), limits.max_cache_bytes);
  // Many distinct missing files are bounded too.
  for (int i = 0; i < 5000; ++i) EXPECT_THROW(cache.Get(dir / ("missing-" + std::to_string(i) + ".stl")), MeshError);
  EXPECT_LE(cache.bytes(), limits.max_cache_bytes);
  EXPECT_LT(cache.size(), 5000u);
}

// Converted once: a file converted in a temporary folder under the name it will have after a
// rename (ConvertIntoCache) is a cache hit for LoadMesh at the new name (proved with the
// converter made unavailable); PruneMeshCache of that folder removes its entries (a miss then);
// BoundMeshCache keeps the folder within max_disk_cache_bytes, the least recently used going first.
TEST_F(MeshFiles, UploadConversionIsReusedPrunedWithItsFolderAndBounded) {
  MeshLimits limits;
  limits.cache_dir = dir / "cache";
  const fs::path tmp = dir / ".tmp-robot", final = dir / "robot";
  fs::create_directories(tmp / "m");
  test::WriteBinaryStl(tmp / "m" / "a.stl", test::BoxTriangles(Vector3d(0, 0, 0), Vector3d(1, 2, 3)));
  ASSERT_TRUE(ConvertIntoCache(tmp / "m" / "a.stl", final / "m" / "a.stl", limits).ok);
  fs::rename(tmp, final);
  const fs::path converter = meshconv::ConverterPath();
  meshconv::SetConverterPath(dir / "no-such-converter");
  std::shared_ptr<const Mesh> mesh;
  EXPECT_NO_THROW(mesh = LoadMesh(final / "m" / "a.stl", limits));  // a hit: no conversion
  ASSERT_TRUE(mesh);
  EXPECT_EQ(mesh->triangles, 12u);
  EXPECT_TRUE(EnsureConverted(final / "m" / "a.stl", limits).ok);
  EXPECT_EQ(PruneMeshCache(dir / "elsewhere", limits), 0u);
  EXPECT_EQ(PruneMeshCache(final, limits), 1u);
  EXPECT_FALSE(EnsureConverted(final / "m" / "a.stl", limits).ok);  // a miss, and no converter
  EXPECT_NE(LoadError(final / "m" / "a.stl", limits), "");
  meshconv::SetConverterPath(converter);

  // three ~700-byte conversions in a folder bounded to two of them
  for (const char* n : {"b.stl", "c.stl", "d.stl"})
    test::WriteBinaryStl(final / n, test::BoxTriangles(Vector3d(0, 0, 0), Vector3d(1, 1, 1)));
  ASSERT_TRUE(EnsureConverted(final / "b.stl", limits).ok);
  std::uintmax_t one = 0;
  for (const auto& f : fs::directory_iterator(limits.cache_dir)) one += fs::file_size(f.path());
  limits.max_disk_cache_bytes = 2 * one + one / 2;
  ASSERT_TRUE(EnsureConverted(final / "c.stl", limits).ok);
  // b used again after c: d's conversion then drops c, the least recently used
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(LoadMesh(final / "b.stl", limits));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(EnsureConverted(final / "d.stl", limits).ok);
  std::uintmax_t total = 0;
  int keys = 0;
  for (const auto& f : fs::directory_iterator(limits.cache_dir)) {
    total += fs::file_size(f.path());
    keys += f.path().extension() == ".key";
  }
  EXPECT_LE(total, limits.max_disk_cache_bytes);
  EXPECT_EQ(keys, 2);
  meshconv::SetConverterPath(dir / "no-such-converter");
  EXPECT_NO_THROW(LoadMesh(final / "b.stl", limits));
  EXPECT_NO_THROW(LoadMesh(final / "d.stl", limits));
  EXPECT_FALSE(EnsureConverted(final / "c.stl", limits).ok);
  meshconv::SetConverterPath(converter);
}

TEST_F(MeshFiles, RobotMeshesUsePlaceholdersUnlessStrict) {
  test::WriteBinaryStl(dir / "box.stl", test::BoxTriangles(Vector3d(0, 0, 0), Vector3d(1, 2, 3)));
  urdf::Robot robot = test::Arm3();
  urdf::Visual good = robot.visuals[2];
  good.type = urdf::GeometryType::kMesh;
  good.mesh_path = dir / "box.stl";
  good.scale = Vector3d(0.1, -0.1, 0.2);  // a mirrored axis too
  urdf::Visual bad = good;
  bad.link = "link3";
  bad.mesh_path = dir / "missing.stl";
  robot.visuals.push_back(good);
  robot.visuals.push_back(bad);
  MeshCache cache;
  const RobotMeshes rm = LoadRobotMeshes(robot, cache);
  ASSERT_EQ(rm.meshes.size(), robot.visuals.size());
  EXPECT_TRUE(rm.meshes[5]);
  EXPECT_FALSE(rm.meshes[6]);
  EXPECT_FALSE(rm.meshes[0]);  // a primitive
  EXPECT_EQ(rm.triangles, 12u);
  ExpectBox(rm.local_bounds[5], Vector3d(0, -0.2, 0), Vector3d(0.1, 0, 0.6));
  ExpectBox(rm.local_bounds[6], Vector3d::Constant(-kPlaceholderEdge / 2), Vector3d::Constant(kPlaceholderEdge / 2));
  ASSERT_EQ(rm.warnings.size(), 1u);
  EXPECT_EQ(rm.warnings[0].link, "link3");
  EXPECT_TRUE(rm.warnings[0].failed);
  EXPECT_NE(rm.warnings[0].message().find("link3"), std::string::npos);
  EXPECT_NE(rm.warnings[0].message().find("missing.stl"), std::string::npos);
  EXPECT_NE(rm.warnings[0].reason.find("does not exist"), std::string::npos);
  EXPECT_THROW(LoadRobotMeshes(robot, cache, /*strict=*/true), MeshError);
}

}  // namespace
}  // namespace chaindyn::render
