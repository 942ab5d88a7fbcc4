// Every piece of work obeys --compute-timeout (a 503 "timeout" soon after it, not when the
// work is done), and a picture over --max-triangles is refused before it is drawn. Each test
// makes a request that takes far longer than a small budget and times the answer through the
// real server.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>

#include "core/inverse_kinematics.hpp"
#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kBudget = 0.25;  // s: --compute-timeout of these servers
constexpr double kSlack = 1.5;    // s: the answer comes within the budget plus this

// One revolute joint whose link carries `visuals` spheres (1440 triangles each).
std::string ManySpheres(int visuals) {
  std::string v;
  for (int i = 0; i < visuals; ++i)
    v += "<visual><origin xyz=\"" + std::to_string(0.05 * (i % 32)) + " " + std::to_string(0.05 * (i / 32)) +
         " 0\"/><geometry><sphere radius=\"0.03\"/></geometry></visual>";
  return "<robot name=\"spheres\"><link name=\"base\"/><link name=\"arm\"><inertial><mass value=\"1\"/>"
         "<inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>" + v +
         "</link><joint name=\"j\" type=\"revolute\"><parent link=\"base\"/><child link=\"arm\"/>"
         "<axis xyz=\"0 0 1\"/><limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint></robot>";
}


nlohmann::json Inline(const std::string& urdf) { return {{"urdf", urdf}}; }

Limits Budget() {
  Limits l;
  l.compute_timeout_s = kBudget;
  l.max_urdf_bytes = 64u << 20;
  return l;
}

struct Timed {
  int status = 0;
  nlohmann::json body;
  double seconds = 0;
};

Timed Post(httplib::Client& c, const std::string& path, const nlohmann::json& body) {
  const auto t0 = Clock::now();
  auto r = c.Post(path.c_str(), body.dump(), "application/json");
  Timed t;
  t.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!r) return t;
  t.status = r->status;
  if (r->get_header_value("Content-Type").find("json") != std::string::npos) t.body = nlohmann::json::parse(r->body);
  return t;
}

void ExpectTimeout(const Timed& t, const std::string& what) {
  EXPECT_EQ(t.status, 503) << what << ": " << t.body.dump();
  if (t.status == 503) {
    EXPECT_EQ(t.body["type"], "urn:chaindyn:problem:timeout") << what;
  }
  EXPECT_LT(t.seconds, kBudget + kSlack) << what << " answered after " << t.seconds << " s";
}

TEST(ComputeBudget, RenderStopsBetweenDrawables) {
  TestServer server(TestRobotsDir(), TempDir("budget"), Budget());
  auto c = server.Client();
  // 1024 spheres at 1920 x 1080 (drawn at 3840 x 2160): seconds of llvmpipe work.
  const Timed t = Post(c, "/render", {{"robot", Inline(ManySpheres(1024))}, {"q", {0.1}}, {"width", 1920},
                                      {"height", 1080}});
  ExpectTimeout(t, "/render");
  // The renderer that timed out draws the next picture whole.
  const Timed ok = Post(c, "/render", {{"robot", "planar2r"}, {"q", {0.1, 0.2}}, {"width", 64}, {"height", 48}});
  EXPECT_EQ(ok.status, 200);
}

TEST(ComputeBudget, SimulationFramesStop) {
  Limits l = Budget();
  TestServer server(TestRobotsDir(), TempDir("budget"), l);
  auto c = server.Client();
  const Timed sim = Post(c, "/simulate", {{"robot", Inline(ManySpheres(1024))}, {"q0", {0.1}}, {"dt", 0.01},
                                          {"steps", 10}, {"render", {{"width", 1920}, {"height", 1080}}}});
  ASSERT_EQ(sim.status, 200) << sim.body.dump();
  const std::string id = sim.body["id"];
  const auto t0 = Clock::now();
  auto r = c.Get(("/simulations/" + id + "/frames/0.png").c_str());
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503) << r->body;
  EXPECT_LT(secs, kBudget + kSlack);
}

TEST(ComputeBudget, InverseKinematicsStopsBetweenIterationsAndStates) {
  TestServer server(TestRobotsDir(), TempDir("budget"), Budget());
  auto c = server.Client();
  // Out of reach, off the chain's axis: every one of the 1000 Newton updates moves q.
  nlohmann::json T = {{1, 0, 0, 3}, {0, 1, 0, 300}, {0, 0, 1, 200}, {0, 0, 0, 1}};
  // One solve on a 500-joint chain (the most links a URDF may have is 512): 1000 updates, each an
  // FK and an SVD of 6 x 500, take ~0.1-0.5 s, so this one runs against a budget of 0.02 s.
  {
    Limits l = Budget();
    l.compute_timeout_s = 0.02;
    TestServer tight(TestRobotsDir(), TempDir("budget"), l);
    auto ct = tight.Client();
    const Timed one = Post(ct, "/inverse-kinematics", {{"robot", Inline(ChainUrdf(500))}, {"target", T},
                                                       {"q0", std::vector<double>(500, 0.01)}, {"max_iterations", 1000}});
    ExpectTimeout(one, "/inverse-kinematics, one state");
  }
  // A batch of 64 such solves on a 200-joint chain.
  nlohmann::json states = nlohmann::json::array();
  for (int s = 0; s < 64; ++s) states.push_back({{"target", T}, {"q0", std::vector<double>(200, 0.01 * s)}});
  const Timed batch = Post(c, "/inverse-kinematics", {{"robot", Inline(ChainUrdf(200))}, {"states", states},
                                                      {"max_iterations", 1000}});
  ExpectTimeout(batch, "/inverse-kinematics, 64 states");
}

TEST(ComputeBudget, InverseKinematicsInChunksIsTheOneCallIteration) {
  // The API runs the Newton iteration in chunks between deadline checks: its answer is the
  // single core call's, bit for bit (a reachable pose of the 2R arm, and one out of reach that
  // runs all 100 updates).
  TestServer server(TestRobotsDir(), TempDir("budget"));
  auto c = server.Client();
  const RobotPtr robot = server.service().robots().Find("planar2r");
  ASSERT_TRUE(robot);
  const Model& model = robot->robot->model;
  int frame = -1;
  for (std::size_t f = 0; f < model.frames.size(); ++f)
    if (model.frames[f].name == "tool") frame = static_cast<int>(f);
  ASSERT_GE(frame, 0);
  for (double reach : {1.0, 3.0}) {
    // the tool's pose at q = (0.3, 0.5), its position scaled by `reach`
    const double a = 0.3, b = 0.8;
    Matrix4d T = Matrix4d::Identity();
    T.topLeftCorner<2, 2>() << std::cos(b), -std::sin(b), std::sin(b), std::cos(b);
    T(0, 3) = reach * (kL1 * std::cos(a) + kL2 * std::cos(b));
    T(1, 3) = reach * (kL1 * std::sin(a) + kL2 * std::sin(b));
    nlohmann::json Tj = nlohmann::json::array();
    for (int r = 0; r < 4; ++r) Tj.push_back({T(r, 0), T(r, 1), T(r, 2), T(r, 3)});
    const Timed t = Post(c, "/inverse-kinematics", {{"robot", "planar2r"}, {"target", Tj}, {"frame", "tool"},
                                                    {"q0", {1.2, -0.7}}, {"max_iterations", 100}});
    ASSERT_EQ(t.status, 200) << t.body.dump();
    Data data(model);
    IKOptions opt;
    opt.max_iterations = 100;
    const IKResult direct = chaindyn::InverseKinematics(model, data, frame, T, Eigen::Vector2d(1.2, -0.7), opt);
    EXPECT_EQ(t.body["success"], direct.success) << reach;
    EXPECT_EQ(t.body["iterations"], direct.iterations) << reach;
    EXPECT_EQ(t.body["error_v"].get<double>(), direct.error_v) << reach;
    if (reach > 1) {
      EXPECT_EQ(direct.iterations, 100);
    }
    if (reach == 1.0) {
      EXPECT_TRUE(direct.success);
    }
    // q is wrapped into the joint ranges after the iteration; these stay inside them
    if (reach == 1.0) {
      for (int k = 0; k < 2; ++k) EXPECT_NEAR(t.body["q"][k].get<double>(), direct.q[k], 1e-12);
    }
  }
}

TEST(ComputeBudget, BatchStopsBetweenStates) {
  TestServer server(TestRobotsDir(), TempDir("budget"), Budget());
  auto c = server.Client();
  // Forward dynamics by the book's method (M(q) from n inverse dynamics, then a solve): O(n^3)
  // per state, ~10 ms on a 300-joint chain; 400 states.
  const int n = 300;
  nlohmann::json states = nlohmann::json::array();
  for (int s = 0; s < 400; ++s)
    states.push_back({{"q", std::vector<double>(n, 0.01 * s)}, {"qd", std::vector<double>(n, 0.1)},
                      {"tau", std::vector<double>(n, 0.0)}});
  const Timed fd = Post(c, "/forward-dynamics", {{"robot", Inline(ChainUrdf(n))}, {"method", "newton_euler"},
                                                 {"states", states}});
  ExpectTimeout(fd, "/forward-dynamics batch");
}

TEST(ComputeBudget, SimulationOfALongChainStops) {
  TestServer server(TestRobotsDir(), TempDir("budget"), Budget());
  auto c = server.Client();
  const int n = 300;
  const Timed t = Post(c, "/simulate", {{"robot", Inline(ChainUrdf(n))}, {"q0", std::vector<double>(n, 0.1)},
                                        {"dt", 0.001}, {"steps", 10000}, {"record_every", 1000},
                                        {"integrator", "rk4"}});
  ExpectTimeout(t, "/simulate");
}

TEST(ComputeBudget, UploadStopsBetweenMeshConversions) {
  TestServer server(TestRobotsDir(), TempDir("budget"), Budget());
  auto c = server.Client();
  // 60 small STL meshes: each is converted by a fresh confined converter process.
  std::string stl(84, '\0');
  stl[80] = 1;
  stl += std::string(50, '\0');
  std::string visuals;
  httplib::MultipartFormDataItems items;
  for (int i = 0; i < 60; ++i) {
    const std::string f = "meshes/m" + std::to_string(i) + ".stl";
    std::string body = stl;
    body[20] = static_cast<char>(i);  // distinct files
    items.push_back({"mesh" + std::to_string(i), body, f, "application/octet-stream"});
    visuals += "<visual><geometry><mesh filename=\"" + f + "\"/></geometry></visual>";
  }
  const std::string urdf = "<robot name=\"meshy\"><link name=\"base\">" + visuals + "</link></robot>";
  items.push_back({"urdf", urdf, "", "application/xml"});
  const auto t0 = Clock::now();
  auto r = c.Post("/robots?name=meshy", items);
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503) << r->body;
  EXPECT_LT(secs, kBudget + kSlack);
  EXPECT_EQ(c.Get("/robots/meshy")->status, 404);  // nothing stored
}

TEST(MaxTriangles, PictureOverTheCapIsRefusedNamingBoth) {
  Limits l;
  l.max_triangles = 20;
  TestServer server(TestRobotsDir(), TempDir("budget"), l);
  auto c = server.Client();
  // planar2r: two boxes of 12 triangles each.
  const Timed t = Post(c, "/render", {{"robot", "planar2r"}, {"q", {0.1, 0.2}}, {"width", 64}, {"height", 48}});
  ASSERT_EQ(t.status, 422) << t.body.dump();
  EXPECT_EQ(t.body["type"], "urn:chaindyn:problem:too-many-triangles");
  EXPECT_EQ(t.body["limit"]["name"], "max-triangles");
  EXPECT_EQ(t.body["limit"]["value"], 20);
  const std::string detail = t.body["detail"];
  EXPECT_NE(detail.find("24 triangles"), std::string::npos) << detail;
  EXPECT_NE(detail.find("--max-triangles 20"), std::string::npos) << detail;
  // A frame of a simulation too.
  const Timed sim = Post(c, "/simulate", {{"robot", "planar2r"}, {"q0", {0.1, 0.2}}, {"dt", 0.01}, {"steps", 10}});
  ASSERT_EQ(sim.status, 200);
  auto r = c.Get(("/simulations/" + sim.body["id"].get<std::string>() + "/frames/0.png").c_str());
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422) << r->body;
  EXPECT_NE(r->body.find("24 triangles"), std::string::npos) << r->body;
}

TEST(MaxTriangles, PictureAtTheCapIsDrawn) {
  Limits l;
  l.max_triangles = 24;
  TestServer server(TestRobotsDir(), TempDir("budget"), l);
  auto c = server.Client();
  const Timed t = Post(c, "/render", {{"robot", "planar2r"}, {"q", {0.1, 0.2}}, {"width", 64}, {"height", 48}});
  EXPECT_EQ(t.status, 200);
}

}  // namespace
}  // namespace chaindyn::api::test
