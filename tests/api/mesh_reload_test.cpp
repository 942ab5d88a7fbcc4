// A robot deleted and uploaded again under the same name with a different mesh is drawn with
// the new mesh (the mesh cache validates files by identity, render/mesh_cache.hpp), here and
// on a second replica sharing the data dir that had drawn the old one.
#include <gtest/gtest.h>

#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

using nlohmann::json;

std::string Urdf() {
  return "<robot name=\"m\"><link name=\"base\"/><link name=\"l1\"><inertial><mass value=\"1\"/>"
         "<inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>"
         "<visual><geometry><mesh filename=\"meshes/part.stl\"/></geometry></visual></link>"
         "<joint name=\"j\" type=\"continuous\"><parent link=\"base\"/><child link=\"l1\"/><axis xyz=\"0 0 1\"/></joint>"
         "</robot>";
}

// An ASCII STL triangle of side `a` metres in the z = 0 plane.
std::string Triangle(double a) {
  const std::string s = std::to_string(a);
  return "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex " + s + " 0 0\nvertex 0 " + s +
         " 0\nendloop\nendfacet\nendsolid t\n";
}

std::string Render(TestServer& s) {
  const json body = {{"robot", "meshy"}, {"q", {0.0}}, {"width", 64}, {"height", 48}, {"grid", false},
                     {"camera", {{"position", {0.3, 0.3, 1.0}}, {"target", {0.3, 0.3, 0.0}}, {"up", {0, 1, 0}}}}};
  auto r = s.Client().Post("/render", body.dump(), "application/json");
  EXPECT_TRUE(r);
  if (!r) return "";
  EXPECT_EQ(r->status, 200) << r->body;
  return r->body;
}

void Upload(TestServer& s, double side) {
  httplib::MultipartFormDataItems items = {{"urdf", Urdf(), "robot.urdf", "application/xml"},
                                           {"mesh", Triangle(side), "meshes/part.stl", "model/stl"}};
  auto r = s.Client().Post("/robots?name=meshy", items);
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
}

TEST(MeshReload, ReuploadedRobotIsDrawnWithItsNewMeshOnEveryReplica) {
  const auto data = TempDir("data-mesh-reload");
  TestServer a(TestRobotsDir(), data), b(TestRobotsDir(), data);
  Upload(a, 0.1);
  const std::string small_a = Render(a), small_b = Render(b);
  EXPECT_EQ(small_a, small_b);
  ASSERT_EQ(a.Client().Delete("/robots/meshy")->status, 204);
  Upload(a, 0.5);
  const std::string big_a = Render(a);
  EXPECT_NE(big_a, small_a) << "replica A drew the old mesh";
  // Replica B learns of the new robot from the shared folder; its mesh cache must notice too.
  std::string big_b;
  for (int i = 0; i < 50 && (big_b = Render(b)) == small_b; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(big_b, big_a) << "replica B drew the old mesh";
}

}  // namespace
}  // namespace chaindyn::api::test
