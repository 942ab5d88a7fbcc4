// GET/POST/DELETE /robots: the bundled robots, durable uploads shared by replicas.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <iterator>
#include <set>
#include <thread>

#include "meshconv/client.hpp"
#include "render/mesh_cache.hpp"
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
  // Every mesh goes through the confined converter at upload. A visual mesh it cannot convert
  // is no refusal of the robot (its dynamics are fine): a mesh_failed warning naming it, kept
  // by GET /robots/{name}, and a placeholder in the picture. A file no visual names that it
  // cannot convert is a 422 naming the file, and no robot is stored.
  const std::string dae_urdf = std::string(urdf).replace(urdf.find("meshes/tri.stl"), 14, "meshes/tri.dae");
  httplib::MultipartFormDataItems dae = {{"urdf", dae_urdf, "robot.urdf", "application/xml"},
                                         {"mesh", "<COLLADA/>", "meshes/tri.dae", "model/vnd.collada+xml"}};
  auto rd = s.Client().Post("/robots?name=dae", dae);
  ASSERT_TRUE(rd);
  ASSERT_EQ(rd->status, 201) << rd->body;
  const auto failed = [](const json& d) {
    for (const auto& w : d["warnings"])
      if (w["kind"] == "mesh_failed" &&
          w["detail"].get<std::string>().find("'meshes/tri.dae' cannot be converted") != std::string::npos)
        return true;
    return false;
  };
  EXPECT_TRUE(failed(json::parse(rd->body))) << rd->body;
  auto gd = s.Client().Get("/robots/dae");
  ASSERT_EQ(gd->status, 200);
  EXPECT_TRUE(failed(json::parse(gd->body))) << gd->body;
  auto pd = s.Client().Post("/render", R"({"robot":"dae","q":[0.3],"width":64,"height":48})", "application/json");
  ASSERT_EQ(pd->status, 200) << pd->body;
  EXPECT_NE(pd->get_header_value("Chaindyn-Warnings").find("mesh_failed"), std::string::npos);
  httplib::MultipartFormDataItems junk = {{"urdf", urdf, "robot.urdf", "application/xml"},
                                          {"mesh", stl, "meshes/tri.stl", "model/stl"},
                                          {"mesh", "<COLLADA/>", "meshes/junk.dae", "model/vnd.collada+xml"}};
  auto rj = s.Client().Post("/robots?name=junk", junk);
  ASSERT_TRUE(rj);
  EXPECT_EQ(rj->status, 422) << rj->body;
  EXPECT_NE(rj->body.find("meshes/junk.dae"), std::string::npos) << rj->body;
  EXPECT_EQ(s.Client().Get("/robots/junk")->status, 404);
  // An OBJ's mtllib is read by the converter in its private folder only: a path out of it
  // opens nothing, and the mesh converts without its material.
  const std::string obj_urdf = std::string(urdf).replace(urdf.find("meshes/tri.stl"), 14, "meshes/tri.obj");
  httplib::MultipartFormDataItems mtl = {
      {"urdf", obj_urdf, "robot.urdf", "application/xml"},
      {"mesh", "v 0 0 0\nv 1 0 0\nv 0 1 0\n  mtllib ../../../etc/passwd\nf 1 2 3\n", "meshes/tri.obj", "model/obj"}};
  auto rm = s.Client().Post("/robots?name=mtl", mtl);
  ASSERT_TRUE(rm);
  EXPECT_EQ(rm->status, 201) << rm->body;
  httplib::MultipartFormDataItems obj = {{"urdf", obj_urdf, "robot.urdf", "application/xml"},
                                         {"mesh", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "meshes/tri.obj", "model/obj"}};
  EXPECT_EQ(s.Client().Post("/robots?name=objok", obj)->status, 201);
  httplib::MultipartFormDataItems txt = {{"urdf", urdf, "robot.urdf", "application/xml"},
                                         {"mesh", "hello", "meshes/notes.txt", "text/plain"}};
  auto rt = s.Client().Post("/robots?name=txt", txt);
  EXPECT_EQ(rt->status, 415) << rt->body;
  EXPECT_NE(rt->body.find("meshes/notes.txt"), std::string::npos) << rt->body;
}

// A one-triangle ASCII STL with its vertices scaled by `size` (metres).
std::string TriangleStl(double size) {
  const std::string a = std::to_string(size);
  return "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex " + a + " 0 0\nvertex 0 " + a +
         " 0\nendloop\nendfacet\nendsolid t\n";
}

// A robot of one revolute joint per entry of `mesh_uris`, link i drawing mesh_uris[i].
std::string ChainUrdf(const std::vector<std::string>& mesh_uris, const std::string& extra_joint_xml = "") {
  std::string x = "<robot name=\"chain\"><link name=\"base\"/>";
  for (std::size_t i = 0; i < mesh_uris.size(); ++i) {
    const std::string l = "l" + std::to_string(i), p = i == 0 ? "base" : "l" + std::to_string(i - 1);
    x += "<link name=\"" + l + "\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" "
         "ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial><visual><geometry><mesh filename=\"" + mesh_uris[i] +
         "\"/></geometry></visual></link><joint name=\"j" + std::to_string(i) + "\" type=\"revolute\"><parent link=\"" +
         p + "\"/><child link=\"" + l + "\"/><origin xyz=\"0.1 0 0\"/><axis xyz=\"0 0 1\"/>"
         "<limit lower=\"-3\" upper=\"3\" effort=\"10\" velocity=\"1\"/>" + (i == 2 ? extra_joint_xml : "") + "</joint>";
  }
  return x + "</robot>";
}

std::set<std::string> Kinds(const json& warnings) {
  std::set<std::string> kinds;
  for (const auto& w : warnings) kinds.insert(w.at("kind").get<std::string>());
  return kinds;
}

TEST(Robots, PartsNamedByTheUrdfsUrisAndMissingMeshesWarn) {
  TestServer s(TestRobotsDir(), TempDir("data-uri-parts"));
  const std::string urdf = ChainUrdf({"package://my_pkg/meshes/a.stl", "package:///my_pkg/meshes/b.stl",
                                      "file://meshes/c.stl", "package://my_pkg/meshes/gone.stl"});
  // a, b, c by their exact URI strings; the fourth mesh is not sent.
  httplib::MultipartFormDataItems items = {
      {"urdf", urdf, "robot.urdf", "application/xml"},
      {"m1", TriangleStl(0.1), "package://my_pkg/meshes/a.stl", "model/stl"},
      {"m2", TriangleStl(0.2), "package:///my_pkg/meshes/b.stl", "model/stl"},
      {"m3", TriangleStl(0.3), "file://meshes/c.stl", "model/stl"}};
  auto r = s.Client().Post("/robots?name=uris", items);
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
  const json up = json::parse(r->body);
  std::set<std::string> stored;
  for (const auto& m : up["meshes"]) stored.insert(m.get<std::string>());
  EXPECT_EQ(stored, (std::set<std::string>{"a.stl", "b.stl", "c.stl"}));
  auto d = s.Client().Get("/robots/uris");
  ASSERT_EQ(d->status, 200);
  const json desc = json::parse(d->body);
  EXPECT_EQ(desc["meshes"], up["meshes"]);  // reloaded from disk: the same parts
  const std::set<std::string> kinds = Kinds(desc["warnings"]);
  EXPECT_TRUE(kinds.count("mesh_missing")) << desc["warnings"].dump();
  EXPECT_TRUE(kinds.count("package_uri_three_slashes")) << desc["warnings"].dump();
  bool names_gone = false;
  for (const auto& w : desc["warnings"])
    names_gone = names_gone || (w["kind"] == "mesh_missing" && w["link"] == "l3" &&
                                w["detail"].get<std::string>().find("gone.stl") != std::string::npos);
  EXPECT_TRUE(names_gone) << desc["warnings"].dump();
  // The URDF is stored untouched.
  EXPECT_EQ(s.Client().Get("/robots/uris/urdf")->body, urdf);
  // The picture carries the same warnings in a header, the missing mesh among them.
  const json q = {{"robot", "uris"}, {"q", {0, 0, 0, 0}}, {"width", 64}, {"height", 48}};
  auto png = s.Client().Post("/render", q.dump(), "application/json");
  ASSERT_EQ(png->status, 200) << png->body;
  ASSERT_TRUE(png->has_header("Chaindyn-Warnings"));
  const json header = json::parse(png->get_header_value("Chaindyn-Warnings"));
  EXPECT_TRUE(Kinds(header).count("mesh_missing")) << header.dump();
  EXPECT_TRUE(Kinds(header).count("mesh_failed")) << header.dump();  // gone.stl is drawn as a placeholder
  // Parts named by the path relative to the package root still work.
  httplib::MultipartFormDataItems relative = {
      {"urdf", ChainUrdf({"package://my_pkg/meshes/a.stl"}), "robot.urdf", "application/xml"},
      {"m1", TriangleStl(0.1), "meshes/a.stl", "model/stl"}};
  auto rr = s.Client().Post("/robots?name=relative", relative);
  ASSERT_EQ(rr->status, 201) << rr->body;
  EXPECT_EQ(json::parse(rr->body)["meshes"], json({"a.stl"}));
  EXPECT_TRUE(Kinds(json::parse(rr->body)["warnings"]).empty()) << rr->body;
}

// An upload with none of its meshes: the upload succeeds and every mesh its URDF names is a
// mesh_missing warning in GET /robots/{name} and in /render's Chaindyn-Warnings, although an
// earlier upload stored a package of that name and the bundled robots have one too: an upload's
// meshes are only its own files.
TEST(Robots, AnUploadWithoutItsMeshesListsEveryOneAsMissing) {
  TestServer s(TestRobotsDir(), TempDir("data-bare"));
  httplib::MultipartFormDataItems with = {{"urdf", ChainUrdf({"package://p/meshes/a.stl"}), "robot.urdf", "application/xml"},
                                          {"m", TriangleStl(0.1), "package://p/meshes/a.stl", "model/stl"}};
  ASSERT_EQ(s.Client().Post("/robots?name=with_meshes", with)->status, 201);
  const std::vector<std::string> uris = {"package://p/meshes/a.stl", "package://ur5/meshes/base.stl", "meshes/b.stl",
                                         "package://nowhere/c.dae"};
  httplib::MultipartFormDataItems bare = {{"urdf", ChainUrdf(uris), "robot.urdf", "application/xml"}};
  auto r = s.Client().Post("/robots?name=bare", bare);
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
  const json d = json::parse(s.Client().Get("/robots/bare")->body);
  EXPECT_TRUE(d["meshes"].empty()) << d["meshes"].dump();
  auto missing = [&](const json& warnings) {
    std::set<std::string> named;
    for (const auto& w : warnings)
      if (w["kind"] == "mesh_missing")
        for (const auto& u : uris)
          if (w["detail"].get<std::string>().find("'" + u + "'") != std::string::npos) named.insert(u);
    return named;
  };
  const std::set<std::string> all(uris.begin(), uris.end());
  EXPECT_EQ(missing(d["warnings"]), all) << d["warnings"].dump();
  EXPECT_EQ(missing(json::parse(r->body)["warnings"]), all) << r->body;
  const json q = {{"robot", "bare"}, {"q", {0, 0, 0, 0}}, {"width", 48}, {"height", 36}};
  auto png = s.Client().Post("/render", q.dump(), "application/json");
  ASSERT_EQ(png->status, 200) << png->body;
  EXPECT_EQ(missing(json::parse(png->get_header_value("Chaindyn-Warnings"))), all)
      << png->get_header_value("Chaindyn-Warnings");
  // the robot that has the package still draws its own mesh
  EXPECT_TRUE(Kinds(json::parse(s.Client().Get("/robots/with_meshes")->body)["warnings"]).empty());
}

// A mesh is converted once, at upload, into the renderer's cache under the robot's folder name;
// deleting the robot removes that conversion from the cache.
TEST(Robots, AnUploadsConversionIsCachedAndLeavesWithTheRobot) {
  const auto data = TempDir("data-conversions");
  TestServer s(TestRobotsDir(), data);
  httplib::MultipartFormDataItems with = {{"urdf", ChainUrdf({"package://p/meshes/a.stl"}), "robot.urdf", "application/xml"},
                                          {"m", TriangleStl(0.17), "package://p/meshes/a.stl", "model/stl"}};
  ASSERT_EQ(s.Client().Post("/robots?name=converted", with)->status, 201);
  const std::string folder = std::filesystem::canonical(data / "robots" / "converted").string() + "/";
  auto entries = [&] {
    int n = 0;
    for (const auto& f : std::filesystem::directory_iterator(render::DefaultMeshCacheDir())) {
      if (f.path().extension() != ".key") continue;
      std::ifstream in(f.path());
      const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      n += text.find("\nsource " + folder) != std::string::npos;
    }
    return n;
  };
  EXPECT_EQ(entries(), 1);  // converted at upload, under the name the renderer reads
  // drawn from that conversion: with the converter unavailable the mesh still draws
  const std::filesystem::path converter = meshconv::ConverterPath();
  meshconv::SetConverterPath(data / "no-such-converter");
  const json q = {{"robot", "converted"}, {"q", {0}}, {"width", 32}, {"height", 24}};
  auto png = s.Client().Post("/render", q.dump(), "application/json");
  meshconv::SetConverterPath(converter);
  ASSERT_EQ(png->status, 200);
  EXPECT_TRUE(json::parse(png->get_header_value("Chaindyn-Warnings")).empty()) << png->get_header_value("Chaindyn-Warnings");
  EXPECT_EQ(entries(), 1);
  EXPECT_EQ(s.Client().Delete("/robots/converted")->status, 204);
  EXPECT_EQ(entries(), 0);
}

// A visual mesh that crashes or exhausts the converter: the robot is stored with a mesh_failed
// warning naming it (also after a restart), the server lives on.
TEST(Robots, AConverterCrashOnAVisualMeshIsAWarningAndTheServerLivesOn) {
  const auto data = TempDir("data-hostile-dae");
  const std::filesystem::path known = std::filesystem::path(CHAINDYN_SOURCE_DIR) / "fuzz" / "known" / "fuzz_mesh_dae";
  const std::vector<std::string> files{"self_instance_node_stack_overflow.dae", "huge_float_array_count_oom.dae"};
  const auto named = [](const std::string& body, const std::string& uri) {
    const json d = json::parse(body);
    for (const auto& w : d["warnings"])
      if (w["kind"] == "mesh_failed" && w["detail"].get<std::string>().find(uri) != std::string::npos) return true;
    return false;
  };
  {
    TestServer s(TestRobotsDir(), data);
    for (std::size_t k = 0; k < files.size(); ++k) {
      std::ifstream in(known / files[k], std::ios::binary);
      ASSERT_TRUE(in) << files[k];
      const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      const std::string uri = "package://evil/meshes/" + files[k];
      httplib::MultipartFormDataItems items = {{"urdf", ChainUrdf({uri}), "robot.urdf", "application/xml"},
                                               {"m", bytes, uri, "model/vnd.collada+xml"}};
      auto r = s.Client().Post("/robots?name=evil" + std::to_string(k), items);
      ASSERT_TRUE(r) << files[k];
      EXPECT_EQ(r->status, 201) << files[k] << ": " << r->body;
      EXPECT_TRUE(named(r->body, uri)) << r->body;
      EXPECT_EQ(s.Client().Get("/healthz")->status, 200);
    }
  }
  TestServer again(TestRobotsDir(), data);  // the warning is stored with the robot
  auto g = again.Client().Get("/robots/evil0");
  ASSERT_EQ(g->status, 200);
  EXPECT_TRUE(named(g->body, "package://evil/meshes/" + files[0])) << g->body;
}

TEST(Robots, MimicJointsAreListedAndTheCoordinatesAreTheIndependentJoints) {
  TestServer s(TestRobotsDir(), TempDir("data-mimic"));
  const std::string urdf =
      ChainUrdf({"m/a.stl", "m/a.stl", "m/a.stl"}, "<mimic joint=\"j1\" multiplier=\"-2\" offset=\"0.5\"/>");
  httplib::MultipartFormDataItems items = {{"urdf", urdf, "robot.urdf", "application/xml"},
                                           {"m", TriangleStl(0.1), "m/a.stl", "model/stl"}};
  auto r = s.Client().Post("/robots?name=mimicky", items);
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
  const json d = json::parse(s.Client().Get("/robots/mimicky")->body);
  EXPECT_EQ(d["dof"], 2);
  ASSERT_EQ(d["joints"].size(), 2u);
  EXPECT_EQ(d["joints"][0]["name"], "j0");
  EXPECT_EQ(d["joints"][1]["name"], "j1");
  EXPECT_EQ(d["joints"][1]["index"], 1);
  EXPECT_EQ(d["mimic"], json::parse(R"([{"name":"j2","joint":"j1","multiplier":-2.0,"offset":0.5}])"));
  // /render takes q over the independent joints.
  const json q = {{"robot", "mimicky"}, {"q", {0.1, 0.2}}, {"width", 32}, {"height", 32}};
  EXPECT_EQ(s.Client().Post("/render", q.dump(), "application/json")->status, 200);
  const json q3 = {{"robot", "mimicky"}, {"q", {0.1, 0.2, 0.3}}, {"width", 32}, {"height", 32}};
  EXPECT_EQ(s.Client().Post("/render", q3.dump(), "application/json")->status, 400);
  // A mimic cycle is a 400.
  std::string cycle = ChainUrdf({"m/a.stl", "m/a.stl", "m/a.stl"}, "<mimic joint=\"j1\"/>");
  cycle.insert(cycle.find("</joint>", cycle.find("name=\"j1\"")), "<mimic joint=\"j2\"/>");
  httplib::MultipartFormDataItems bad = {{"urdf", cycle, "robot.urdf", "application/xml"},
                                         {"m", TriangleStl(0.1), "m/a.stl", "model/stl"}};
  auto rc = s.Client().Post("/robots?name=cycle", bad);
  EXPECT_EQ(rc->status, 400) << rc->body;
  EXPECT_NE(rc->body.find("mimic"), std::string::npos) << rc->body;
}

// A client's uploads are bounded by --max-robots (429) and
// --max-robot-store-bytes (507), with its own numbers; another client still uploads; the
// attribution is kept in the robot's folder across a restart; a DELETE frees room.
TEST(Robots, AClientOverItsShareOfUploadsIs429Or507AndTheOthersUpload) {
  const auto dir = TempDir("robots-share");
  std::ofstream(dir / "keys.txt") << "alice-key-0001 alice\nbob-key-00002 bob\n";
  Options o = TestServer::MakeOptions(TestRobotsDir(), dir / "data");
  o.api_keys_file = dir / "keys.txt";
  o.limits.max_robots = 2;
  const std::string urdf = Planar2R("arm");
  o.limits.max_robot_store_bytes = 5 * urdf.size();
  auto upload = [&](TestServer& s, const char* key, const std::string& name, const std::string& text) {
    return s.Client().Post(("/robots?name=" + name).c_str(), {{"X-API-Key", key}}, text, "application/xml");
  };
  // A share's problem document: its type, whose share, what it holds, asked for, may hold.
  auto expect_share = [](const json& p, const std::string& type, const char* client, std::size_t used,
                         std::size_t asked, std::size_t cap) {
    EXPECT_EQ(p["type"], "urn:chaindyn:problem:" + type) << p;
    EXPECT_EQ(p["client"], client);
    EXPECT_EQ(p["used"], used);
    EXPECT_EQ(p["asked"], asked);
    EXPECT_EQ(p["cap"], cap);
  };
  {
    TestServer s(o);
    ASSERT_EQ(upload(s, "alice-key-0001", "a1", urdf)->status, 201);
    ASSERT_EQ(upload(s, "alice-key-0001", "a2", urdf)->status, 201);
    auto third = upload(s, "alice-key-0001", "a3", urdf);
    ASSERT_EQ(third->status, 429);
    const json p = json::parse(third->body);
    expect_share(p, "too-many-robots", "key:alice", 2, 1, 2);
    EXPECT_EQ(p["limit"]["name"], "max-robots");
    // bob: a robot too big for his bytes, then one that fits
    std::string big = urdf;
    big.insert(big.find("<link"), std::string(5 * urdf.size(), ' '));
    auto too_big = upload(s, "bob-key-00002", "b0", big);
    ASSERT_EQ(too_big->status, 507);
    expect_share(json::parse(too_big->body), "client-robot-store-full", "key:bob", 0, big.size(), 5 * urdf.size());
    EXPECT_EQ(upload(s, "bob-key-00002", "b1", urdf)->status, 201);
  }
  TestServer s(o);  // a restart: the shares are read from the robots' folders
  EXPECT_EQ(upload(s, "alice-key-0001", "a3", urdf)->status, 429);
  EXPECT_EQ(s.Client().Delete("/robots/a1", {{"X-API-Key", "alice-key-0001"}})->status, 204);
  EXPECT_EQ(upload(s, "alice-key-0001", "a3", urdf)->status, 201);
  EXPECT_EQ(upload(s, "bob-key-00002", "b2", urdf)->status, 201);
}

// Behind a reverse proxy every connection comes from the proxy: with --trusted-proxies the
// shares count the client the proxy names in X-Forwarded-For, and only from a trusted peer (a
// client talking to the server directly cannot escape its share by writing the header).
TEST(Robots, BehindATrustedProxyTheShareIsTheForwardedClients) {
  const auto dir = TempDir("robots-proxy");
  Options o = TestServer::MakeOptions(TestRobotsDir(), dir / "data");
  o.limits.max_robots = 1;
  o.trusted_proxies = "127.0.0.1";
  const std::string urdf = Planar2R("arm");
  TestServer s(o);
  auto upload = [&](const char* forwarded_for, const std::string& name) {
    httplib::Headers h;
    if (forwarded_for) h.emplace("X-Forwarded-For", forwarded_for);
    return s.Client().Post(("/robots?name=" + name).c_str(), h, urdf, "application/xml");
  };
  ASSERT_EQ(upload("203.0.113.7", "p1")->status, 201);
  auto second = upload("203.0.113.7", "p2");
  ASSERT_EQ(second->status, 429);
  EXPECT_EQ(json::parse(second->body)["client"], "addr:203.0.113.7");
  EXPECT_EQ(upload("6.6.6.6, 198.51.100.2", "p3")->status, 201);  // another client; its own entry counts
  // not trusted: the header is not read, the peer's share is its own
  o.trusted_proxies = "";
  o.data_dir = dir / "data-untrusted";
  TestServer direct(o);
  auto d1 = direct.Client().Post("/robots?name=d1", {{"X-Forwarded-For", "203.0.113.8"}}, urdf, "application/xml");
  ASSERT_EQ(d1->status, 201);
  auto d2 = direct.Client().Post("/robots?name=d2", {{"X-Forwarded-For", "203.0.113.9"}}, urdf, "application/xml");
  ASSERT_EQ(d2->status, 429);
  EXPECT_EQ(json::parse(d2->body)["client"], "addr:127.0.0.1");
}

}  // namespace
// Uploads whose meshes convert at once share --max-converters: three uploads, each a ~180,000-face
// OBJ, with one converter allowed: never two converter processes at a time, and all stored.
TEST(Robots, MeshConvertersRunWithinTheGlobalBound) {
  Limits l;
  l.max_converters = 1;
  TestServer s(TestRobotsDir(), TempDir("data-converters"), l);
  std::string obj;
  constexpr int kN = 300;
  for (int i = 0; i < kN; ++i)
    for (int j = 0; j < kN; ++j) obj += "v " + std::to_string(i * 0.001) + " " + std::to_string(j * 0.001) + " 0\n";
  for (int i = 0; i + 1 < kN; ++i)
    for (int j = 0; j + 1 < kN; ++j) {
      const int a = i * kN + j + 1, b = a + 1, c = a + kN, d = c + 1;
      obj += "f " + std::to_string(a) + " " + std::to_string(b) + " " + std::to_string(d) + "\nf " + std::to_string(a) +
             " " + std::to_string(d) + " " + std::to_string(c) + "\n";
    }
  const std::string urdf =
      "<robot name=\"m\"><link name=\"base\"/><link name=\"l1\"><inertial><mass value=\"1\"/>"
      "<inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>"
      "<visual><geometry><mesh filename=\"meshes/grid.obj\"/></geometry></visual></link>"
      "<joint name=\"j\" type=\"continuous\"><parent link=\"base\"/><child link=\"l1\"/><axis xyz=\"0 0 1\"/></joint>"
      "</robot>";
  std::atomic<bool> done{false};
  std::atomic<int> most{0};
  std::thread watch([&] {
    while (!done) {
      most = std::max(most.load(), meshconv::RunningConverters());
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });
  std::vector<std::thread> uploads;
  std::vector<int> status(3, 0);
  for (int k = 0; k < 3; ++k)
    uploads.emplace_back([&, k] {
      httplib::MultipartFormDataItems items = {
          {"urdf", urdf, "robot.urdf", "application/xml"},
          {"mesh", obj + "# " + std::to_string(k) + "\n", "meshes/grid.obj", "model/obj"}};
      auto r = s.Client().Post("/robots?name=grid" + std::to_string(k), items);
      status[static_cast<std::size_t>(k)] = r ? r->status : -1;
    });
  for (auto& t : uploads) t.join();
  done = true;
  watch.join();
  for (int k = 0; k < 3; ++k) EXPECT_EQ(status[static_cast<std::size_t>(k)], 201) << k;
  EXPECT_EQ(most.load(), 1);
}

}  // namespace chaindyn::api::test
