// GET/POST/DELETE /robots: the bundled robots, durable uploads shared by replicas.
#include <gtest/gtest.h>

#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

using nlohmann::json;

TEST(Robots, ListAndDescribeTheBundledRobots) {
  TestServer s(TestRobotsDir(), TempDir("data-robots"));
  auto c = s.Client();
  auto r = c.Get("/robots");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  const json list = json::parse(r->body)["robots"];
  std::set<std::string> names;
  for (const auto& e : list) names.insert(e["name"].get<std::string>());
  EXPECT_TRUE(names.count("planar2r"));
  for (const char* bundled : {"ur5", "panda", "mr_example"})
    if (std::filesystem::exists(std::filesystem::path(CHAINDYN_SOURCE_DIR) / "robots" / bundled)) {
      EXPECT_TRUE(names.count(bundled)) << bundled;
    }
  auto d = c.Get("/robots/planar2r");
  ASSERT_EQ(d->status, 200);
  const json desc = json::parse(d->body);
  EXPECT_EQ(desc["dof"], 2);
  EXPECT_EQ(desc["joints"][0]["name"], "shoulder");
  EXPECT_EQ(desc["joints"][1]["type"], "revolute");
  EXPECT_EQ(desc["joints"][1]["limits"]["upper"], 3.0);
  EXPECT_EQ(desc["tip_frame"], "tool");
  EXPECT_NEAR(desc["mass"].get<double>(), kM1 + kM2, 1e-12);
  EXPECT_TRUE(desc["warnings"].is_array());
  auto u = c.Get("/robots/planar2r/urdf");
  EXPECT_EQ(u->body, Planar2R());
  EXPECT_EQ(c.Get("/robots/nope")->status, 404);
}

TEST(Robots, UploadIsDurableSharedAndDeletable) {
  const auto data = TempDir("data-upload");
  std::string id_tau;
  {
    TestServer s(TestRobotsDir(), data);
    auto c = s.Client();
    auto up = c.Post("/robots?name=my_arm", Planar2R("my_arm"), "application/xml");
    ASSERT_TRUE(up);
    ASSERT_EQ(up->status, 201) << up->body;
    EXPECT_EQ(json::parse(up->body)["dof"], 2);
    EXPECT_EQ(up->get_header_value("Location"), "/robots/my_arm");
    EXPECT_EQ(c.Post("/robots?name=my_arm", Planar2R("my_arm"), "application/xml")->status, 409);
    EXPECT_EQ(c.Post("/robots?name=planar2r", Planar2R(), "application/xml")->status, 409);  // bundled
    EXPECT_EQ(c.Post("/robots?name=../evil", Planar2R(), "application/xml")->status, 400);
    EXPECT_EQ(c.Post("/robots?name=broken", "<robot name=\"x\"><link", "application/xml")->status, 400);
    EXPECT_FALSE(std::filesystem::exists(data / "robots" / "broken"));
    const json q = {{"robot", "my_arm"}, {"q", {0.1, 0.2}}, {"qd", {0, 0}}, {"qdd", {0, 0}}};
    auto id = c.Post("/inverse-dynamics", q.dump(), "application/json");
    ASSERT_EQ(id->status, 200) << id->body;
    id_tau = id->body;
  }
  // Restart: the upload is still there and gives the same answer.
  TestServer s(TestRobotsDir(), data);
  TestServer replica(TestRobotsDir(), data);
  auto c = s.Client();
  const json q = {{"robot", "my_arm"}, {"q", {0.1, 0.2}}, {"qd", {0, 0}}, {"qdd", {0, 0}}};
  auto id = c.Post("/inverse-dynamics", q.dump(), "application/json");
  ASSERT_EQ(id->status, 200);
  EXPECT_EQ(id->body, id_tau);
  ASSERT_EQ(replica.Client().Post("/inverse-dynamics", q.dump(), "application/json")->status, 200);
  // Delete on one replica: gone on both.
  EXPECT_EQ(c.Delete("/robots/my_arm")->status, 204);
  EXPECT_EQ(c.Get("/robots/my_arm")->status, 404);
  EXPECT_EQ(replica.Client().Post("/inverse-dynamics", q.dump(), "application/json")->status, 404);
  EXPECT_EQ(c.Delete("/robots/my_arm")->status, 404);
  EXPECT_EQ(c.Delete("/robots/planar2r")->status, 409);
}

TEST(Robots, MultipartUploadWithAMesh) {
  TestServer s(TestRobotsDir(), TempDir("data-multipart"));
  // A one-link robot whose visual is an ASCII STL shipped in the same request.
  const std::string urdf =
      "<robot name=\"m\"><link name=\"base\"/><link name=\"l1\"><inertial><mass value=\"1\"/>"
      "<inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>"
      "<visual><geometry><mesh filename=\"meshes/tri.stl\"/></geometry></visual></link>"
      "<joint name=\"j\" type=\"continuous\"><parent link=\"base\"/><child link=\"l1\"/><axis xyz=\"0 0 1\"/></joint>"
      "</robot>";
  const std::string stl =
      "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\nendloop\nendfacet\n"
      "endsolid t\n";
  httplib::MultipartFormDataItems items = {{"urdf", urdf, "robot.urdf", "application/xml"},
                                           {"mesh", stl, "meshes/tri.stl", "model/stl"}};
  auto r = s.Client().Post("/robots?name=meshy", items);
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
  EXPECT_EQ(json::parse(r->body)["meshes"], json({"tri.stl"}));
  httplib::MultipartFormDataItems evil = {{"urdf", urdf, "robot.urdf", "application/xml"},
                                          {"mesh", stl, "../../tri.stl", "model/stl"}};
  EXPECT_EQ(s.Client().Post("/robots?name=evil", evil)->status, 400);
  // Untrusted meshes reach assimp only as STL or OBJ without mtllib (docs/fuzzing.md 5-7).
  const std::string dae_urdf = std::string(urdf).replace(urdf.find("meshes/tri.stl"), 14, "meshes/tri.dae");
  httplib::MultipartFormDataItems dae = {{"urdf", dae_urdf, "robot.urdf", "application/xml"},
                                         {"mesh", "<COLLADA/>", "meshes/tri.dae", "model/vnd.collada+xml"}};
  auto rd = s.Client().Post("/robots?name=dae", dae);
  ASSERT_TRUE(rd);
  EXPECT_EQ(rd->status, 415) << rd->body;
  EXPECT_NE(rd->body.find("meshes/tri.dae"), std::string::npos) << rd->body;
  const std::string obj_urdf = std::string(urdf).replace(urdf.find("meshes/tri.stl"), 14, "meshes/tri.obj");
  httplib::MultipartFormDataItems mtl = {
      {"urdf", obj_urdf, "robot.urdf", "application/xml"},
      {"mesh", "v 0 0 0\nv 1 0 0\nv 0 1 0\n  mtllib ../../../etc/passwd\nf 1 2 3\n", "meshes/tri.obj", "model/obj"}};
  auto rm = s.Client().Post("/robots?name=mtl", mtl);
  ASSERT_TRUE(rm);
  EXPECT_EQ(rm->status, 415) << rm->body;
  EXPECT_EQ(s.Client().Get("/robots/dae")->status, 404);
  EXPECT_EQ(s.Client().Get("/robots/mtl")->status, 404);
  httplib::MultipartFormDataItems obj = {{"urdf", obj_urdf, "robot.urdf", "application/xml"},
                                         {"mesh", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "meshes/tri.obj", "model/obj"}};
  EXPECT_EQ(s.Client().Post("/robots?name=objok", obj)->status, 201);
}

}  // namespace
}  // namespace chaindyn::api::test
