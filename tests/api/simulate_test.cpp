// POST /simulate and the stored results: energy of a free swing, the in-process core as the
// reference, durable results shared by replicas, frames, plot and view.
#include <gtest/gtest.h>

#include <cmath>

#include "core/simulate.hpp"
#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

using nlohmann::json;

class Simulation : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    data_ = new std::filesystem::path(TempDir("data-sim"));
    Limits l;
    l.max_steps_dof = 200000;
    l.max_frames = 50;
    l.max_pixels = 320 * 240;
    server_ = new TestServer(TestRobotsDir(), *data_, l);
  }
  static void TearDownTestSuite() {
    delete server_;
    delete data_;
  }
  static json Post(const std::string& path, const json& body, int expect = 200) {
    auto c = server_->Client();
    auto r = c.Post(path, body.dump(), "application/json");
    EXPECT_TRUE(r);
    if (!r) return json();
    EXPECT_EQ(r->status, expect) << r->body.substr(0, 500);
    return json::parse(r->body);
  }
  static TestServer* server_;
  static std::filesystem::path* data_;
};
TestServer* Simulation::server_ = nullptr;
std::filesystem::path* Simulation::data_ = nullptr;

json Swing(int steps, const std::string& integrator = "rk4") {
  return {{"robot", "planar2r"}, {"q0", {0.8, -0.4}}, {"qd0", {0.0, 0.5}}, {"dt", 1e-3}, {"steps", steps},
          {"integrator", integrator}, {"gravity", {0, -9.81, 0}}};
}

TEST_F(Simulation, FreeSwingConservesEnergyAndStartsAtQ0) {
  const json r = Post("/simulate", Swing(1000));
  ASSERT_TRUE(r["ok"].get<bool>());
  ASSERT_EQ(r["t"].size(), 1001u);
  ASSERT_EQ(r["q"].size(), 1001u);
  EXPECT_EQ(r["q"][0], json({0.8, -0.4}));  // q[0] = q0
  EXPECT_EQ(r["t"][0], 0.0);
  EXPECT_NEAR(r["t"][1000].get<double>(), 1.0, 1e-12);
  const double e0 = r["energy"][0].get<double>();
  double worst = 0;
  for (const auto& e : r["energy"]) worst = std::max(worst, std::abs(e.get<double>() - e0));
  EXPECT_LT(worst, 1e-6 * (1 + std::abs(e0)));  // RK4 at 1 ms: energy drift far below 1e-6
  EXPECT_GT(std::abs(r["q"][1000][0].get<double>() - 0.8), 0.05);  // it did move
}

TEST_F(Simulation, EqualsTheCoreSimulationBitForBit) {
  const json r = Post("/simulate", Swing(200, "euler"));
  RobotPtr robot = server_->service().robots().Find("planar2r");
  Data data(robot->robot->model);
  SimulationOptions o;
  o.dt = 1e-3;
  o.steps = 200;
  o.integrator = Integrator::kEuler;
  o.loads = Loads::Of(robot->robot->model);
  o.loads.gravity = Vector3d(0, -9.81, 0);
  VectorXd q0(2), qd0(2);
  q0 << 0.8, -0.4;
  qd0 << 0.0, 0.5;
  const SimulationResult s = chaindyn::Simulate(robot->robot->model, data, q0, qd0, o, {});
  for (int k : {1, 100, 200})
    for (int j = 0; j < 2; ++j) {
      EXPECT_EQ(r["q"][k][j].get<double>(), s.q(k, j));
      EXPECT_EQ(r["qdd"][k][j].get<double>(), s.qdd(k, j));
    }
}

TEST_F(Simulation, RecordStrideAndTorqueTable) {
  json b = Swing(100);
  b["record_every"] = 10;
  b["torques"] = {{"table", {{"t", {0.0, 0.1}}, {"tau", {{0.0, 0.0}, {1.0, -1.0}}}}}};
  const json r = Post("/simulate", b);
  ASSERT_EQ(r["t"].size(), 11u);
  EXPECT_NEAR(r["t"][10].get<double>(), 0.1, 1e-12);
  // tau is the table interpolated at the recorded times.
  EXPECT_NEAR(r["tau"][5][0].get<double>(), 0.5, 1e-9);
  EXPECT_NEAR(r["tau"][5][1].get<double>(), -0.5, 1e-9);
}

TEST_F(Simulation, ComputedTorqueReachesTheGoal) {
  json b = Swing(1500);
  b["torques"] = {{"controller", {{"kind", "computed_torque"}, {"goal", {0.2, 0.9}}, {"duration", 1.0},
                                  {"kp", 400}, {"kd", 40}}}};
  const json r = Post("/simulate", b);
  ASSERT_TRUE(r["ok"].get<bool>());
  EXPECT_NEAR(r["q"][1500][0].get<double>(), 0.2, 1e-3);
  EXPECT_NEAR(r["q"][1500][1].get<double>(), 0.9, 1e-3);
}

TEST_F(Simulation, NonFiniteStopsAndReportsTheStep) {
  json b = Swing(50, "euler");
  b["dt"] = 1.0;
  b["torques"] = {{"constant", {1e308, -1e308}}};
  const json r = Post("/simulate", b);
  EXPECT_FALSE(r["ok"].get<bool>());
  ASSERT_TRUE(r["failed_step"].is_number_integer());
  const int failed = r["failed_step"].get<int>();
  EXPECT_GE(failed, 0);
  EXPECT_LT(failed, 50);
  EXPECT_LE(r["q"].size(), static_cast<std::size_t>(failed) + 1);  // data up to the failure
  for (const auto& row : r["q"])
    for (const auto& x : row) EXPECT_TRUE(x.is_number());  // only finite values were kept
}

TEST_F(Simulation, StoredResultSurvivesARestartAndIsSharedByReplicas) {
  const json r = Post("/simulate", Swing(20));
  const std::string id = r["id"];
  auto c = server_->Client();
  auto g = c.Get("/simulations/" + id);
  ASSERT_TRUE(g);
  EXPECT_EQ(json::parse(g->body), r);
  // A second server (a replica, or the same one after a restart) on the same data dir.
  TestServer replica(TestRobotsDir(), *data_);
  auto g2 = replica.Client().Get("/simulations/" + id);
  ASSERT_TRUE(g2);
  EXPECT_EQ(g2->status, 200);
  EXPECT_EQ(json::parse(g2->body), r);
  EXPECT_EQ(replica.Client().Get("/simulations/0123456789abcdef0123456789abcdef")->status, 404);
  EXPECT_EQ(replica.Client().Get("/simulations/..%2f..%2fetc")->status, 404);
}

TEST_F(Simulation, BadRequestsNameTheField) {
  auto problem = [](json b, const std::string& pointer) {
    const json p = Post("/simulate", b, 400);
    EXPECT_EQ(p["pointer"], pointer) << p.dump();
    return p;
  };
  json b = Swing(10);
  b["dt"] = 0;
  problem(b, "/dt");
  b = Swing(10);
  b["dt"] = -1e-3;
  problem(b, "/dt");
  b = Swing(100001);  // 100001 steps x 2 joints > 200000
  EXPECT_EQ(problem(b, "/steps")["limit"]["name"], "max-steps-dof");
  b = Swing(10);
  b["duration"] = 1;
  problem(b, "/duration");
  b = Swing(10);
  b["integrator"] = "rk5";
  problem(b, "/integrator");
  b = Swing(10);
  b["q0"] = {0.1};
  problem(b, "/q0");
  b = Swing(1000);
  b["render"] = {{"fps", 100}, {"width", 160}, {"height", 120}};  // 1 s x 100 fps > 50 frames
  EXPECT_EQ(problem(b, "/render/fps")["limit"]["name"], "max-frames");
  b = Swing(10);
  b["render"] = {{"width", 640}, {"height", 480}};
  EXPECT_EQ(problem(b, "/render/width")["limit"]["name"], "max-pixels");
  b = Swing(10);
  b["torques"] = {{"constant", {0, 0}}, {"table", {{"t", {0}}, {"tau", {{0, 0}}}}}};
  problem(b, "/torques");
  b = Swing(10);
  b["torques"] = {{"constant", {0, 0, 0}}};
  problem(b, "/torques/constant");
}

TEST_F(Simulation, FramesPlotAndView) {
  json b = Swing(500);
  b["render"] = {{"fps", 10}, {"width", 160}, {"height", 120}};
  const json r = Post("/simulate", b);
  ASSERT_EQ(r["frames"].size(), 5u);  // 0.5 s at 10 fps
  const std::string id = r["id"];
  auto c = server_->Client();
  auto f = c.Get(r["frames"][0].get<std::string>());
  ASSERT_TRUE(f);
  ASSERT_EQ(f->status, 200) << f->body;
  EXPECT_EQ(f->get_header_value("Content-Type"), "image/png");
  ASSERT_GT(f->body.size(), 24u);
  EXPECT_EQ(f->body.substr(1, 3), "PNG");
  // IHDR width/height (big-endian at bytes 16..23)
  auto be32 = [&](std::size_t at) {
    return (static_cast<unsigned char>(f->body[at]) << 24) | (static_cast<unsigned char>(f->body[at + 1]) << 16) |
           (static_cast<unsigned char>(f->body[at + 2]) << 8) | static_cast<unsigned char>(f->body[at + 3]);
  };
  EXPECT_EQ(be32(16), 160);
  EXPECT_EQ(be32(20), 120);
  // Second fetch: from the disk cache, byte for byte.
  const auto rendered = server_->service().metrics().frames_rendered.load();
  auto f2 = c.Get(r["frames"][0].get<std::string>());
  EXPECT_EQ(f2->body, f->body);
  EXPECT_EQ(server_->service().metrics().frames_rendered.load(), rendered);
  EXPECT_TRUE(std::filesystem::exists(*data_ / "simulations" / id / "frames" / "0.png"));
  EXPECT_EQ(c.Get("/simulations/" + id + "/frames/5.png")->status, 404);
  EXPECT_EQ(c.Get("/simulations/" + id + "/frames/-1.png")->status, 404);

  auto plot = c.Get("/simulations/" + id + "/plot.svg");
  ASSERT_EQ(plot->status, 200);
  EXPECT_EQ(plot->get_header_value("Content-Type"), "image/svg+xml");
  std::size_t lines = 0;
  for (std::size_t at = 0; (at = plot->body.find("<polyline", at)) != std::string::npos; ++at) ++lines;
  EXPECT_EQ(lines, 5u);  // q of 2 joints, tau of 2 joints, energy
  auto view = c.Get("/simulations/" + id + "/view");
  ASSERT_EQ(view->status, 200);
  // URLs relative to the page's route /simulations/{id}/view (an "ID/" prefix would resolve to
  // /simulations/ID/ID/...; tests/browser/view_test.py loads the real page in chromium).
  EXPECT_NE(view->body.find("frames/0.png"), std::string::npos);
  EXPECT_EQ(view->body.find(id + "/frames/0.png"), std::string::npos);
  EXPECT_NE(view->body.find("plot.svg"), std::string::npos);
}

TEST_F(Simulation, RenderReturnsAPng) {
  auto c = server_->Client();
  auto r = c.Post("/render", json({{"robot", "planar2r"}, {"q", {0.3, 0.6}}, {"width", 96}, {"height", 64}}).dump(),
                  "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(r->body.substr(1, 3), "PNG");
  auto bad = c.Post("/render", json({{"robot", "planar2r"}, {"q", {0.3, 0.6}}, {"width", 96}, {"height", 64},
                                 {"camera", {{"fov_deg", 500}}}}).dump(),
                    "application/json");
  EXPECT_EQ(bad->status, 400);
  EXPECT_EQ(json::parse(bad->body)["pointer"], "/camera/fov_deg");
}

}  // namespace
}  // namespace chaindyn::api::test
