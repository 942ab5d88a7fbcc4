// POST /simulate and the stored results: energy of a free swing, the in-process core as the
// reference, durable results shared by replicas, frames, plot and view.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "core/coupled_dynamics.hpp"
#include "core/simulate.hpp"
#include "core/urdf/robot.hpp"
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
    // The suite counts the frames each request draws: none drawn ahead in the background
    // (tests of the read-ahead are below).
    l.frame_readahead = 0;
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

// The swing with frames at 10 fps, 160 x 120 (steps / 100 of them).
json FramedSwing(int steps) {
  json b = Swing(steps);
  b["render"] = {{"fps", 10}, {"width", 160}, {"height", 120}};
  return b;
}

// POST /simulate of FramedSwing(steps) through `c`; the answer (null if it is not a 200).
json SimulateFramed(httplib::Client& c, int steps) {
  auto r = c.Post("/simulate", FramedSwing(steps).dump(), "application/json");
  EXPECT_TRUE(r && r->status == 200) << (r ? r->body : "no answer");
  return r && r->status == 200 ? json::parse(r->body) : json();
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
  json b = Swing(200, "euler");
  b["joint_limits"] = "ignore";  // the book's equations alone (8.5): the core's default mode
  const json r = Post("/simulate", b);
  EXPECT_EQ(r["status"], "done");
  EXPECT_EQ(r["joint_limits"], "ignore");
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
  b["joint_limits"] = "ignore";  // enforce would saturate the torques at the effort limit
  b["torques"] = {{"constant", {1e308, -1e308}}};
  const json r = Post("/simulate", b);
  EXPECT_FALSE(r["ok"].get<bool>());
  EXPECT_EQ(r["status"], "failed");
  EXPECT_EQ(r["reason"], "diverged");
  EXPECT_NE(r.value("advice", std::string()).find("smaller dt"), std::string::npos) << r.dump().substr(0, 600);
  ASSERT_FALSE(r["warnings"].empty());
  EXPECT_EQ(r["warnings"].back()["kind"], "diverged") << r["warnings"].dump();
  EXPECT_NE(r["message"].get<std::string>().find("diverged"), std::string::npos) << r["message"];
  EXPECT_EQ(r["message"].get<std::string>().find("singular"), std::string::npos) << r["message"];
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
  b = Swing(10);
  b["joint_limits"] = "soft";
  problem(b, "/joint_limits");
  b = Swing(10);
  b["dynamics"] = "crba";
  problem(b, "/dynamics");
  b = Swing(10);
  b["restitution"] = -0.1;
  problem(b, "/restitution");
  b = Swing(10);
  b["async"] = "yes";
  problem(b, "/async");
}

TEST_F(Simulation, FramesPlotAndView) {
  const json r = Post("/simulate", FramedSwing(500));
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

// Eight clients fetching one cold frame at once: it is drawn once (the others wait for that
// drawing or read the cached file), and every client gets the same bytes.
TEST_F(Simulation, ConcurrentFetchesOfAColdFrameDrawItOnce) {
  json b = Swing(500);
  b["render"] = {{"fps", 10}, {"width", 320}, {"height", 240}};
  const json r = Post("/simulate", b);
  const std::string url = r["frames"][2];
  const auto before = server_->service().metrics().frames_rendered.load();
  std::vector<std::string> bodies(8);
  std::vector<std::thread> clients;
  for (auto& body : bodies)
    clients.emplace_back([&] {
      auto c = server_->Client();
      auto f = c.Get(url);
      if (f && f->status == 200) body = f->body;
    });
  for (auto& t : clients) t.join();
  EXPECT_EQ(server_->service().metrics().frames_rendered.load(), before + 1);
  for (const auto& body : bodies) {
    ASSERT_EQ(body.substr(1, 3), "PNG");
    EXPECT_EQ(body, bodies[0]);
  }
}

// The camera and grid are kept per simulation, the request's budget is not: a frame fetched
// after the first frame's --compute-timeout has passed is drawn, not refused 503.
TEST(SimulationFrames, EachFrameRequestHasItsOwnBudget) {
  Limits l;
  l.compute_timeout_s = 1;
  l.frame_readahead = 0;  // frame 1 is drawn by its own request, not ahead of it
  TestServer server(TestRobotsDir(), TempDir("data-frame-budget"), l);
  auto c = server.Client();
  const json sim = SimulateFramed(c, 500);
  ASSERT_FALSE(sim.is_null());
  ASSERT_EQ(c.Get(sim["frames"][0].get<std::string>())->status, 200);
  std::this_thread::sleep_for(std::chrono::milliseconds(1300));
  auto f = c.Get(sim["frames"][1].get<std::string>());
  EXPECT_EQ(f->status, 200) << f->body;
}

// After a request draws frame k, frames k+1..k+N are drawn in the background (a viewer's next
// requests), and after a cached frame k, frame k+N; never past the last frame. They equal the
// frames a request draws itself, byte for byte, and a request for one of them draws nothing.
TEST(SimulationFrames, ReadAheadDrawsTheNextFramesInTheBackground) {
  Limits ahead, none;
  ahead.frame_readahead = 3;
  none.frame_readahead = 0;
  const std::filesystem::path data = TempDir("data-readahead");
  TestServer server(TestRobotsDir(), data, ahead);
  TestServer reference(TestRobotsDir(), TempDir("data-readahead-ref"), none);
  auto c = server.Client(), rc = reference.Client();
  const json sim = SimulateFramed(c, 1000), ref = SimulateFramed(rc, 1000);
  ASSERT_EQ(sim["frames"].size(), 10u);
  ASSERT_EQ(ref["frames"].size(), 10u);
  const std::filesystem::path frames = data / "simulations" / sim["id"].get<std::string>() / "frames";
  const auto drawn = [&] {
    std::vector<int> ks;
    for (int k = 0; k < 10; ++k)
      if (std::filesystem::exists(frames / (std::to_string(k) + ".png"))) ks.push_back(k);
    return ks;
  };
  const auto fetch = [&](int k) {
    auto f = c.Get(sim["frames"][k].get<std::string>());
    EXPECT_EQ(f->status, 200);
    server.service().background().WaitIdle();
    return f->body;
  };
  const auto reference_frame = [&](int k) { return rc.Get(ref["frames"][k].get<std::string>())->body; };

  Metrics& m = server.service().metrics();
  const auto before = m.frames_rendered.load();
  fetch(2);  // cold: 2, then 3, 4, 5 ahead
  EXPECT_EQ(m.frames_rendered.load(), before + 4);
  EXPECT_EQ(drawn(), (std::vector<int>{2, 3, 4, 5}));
  EXPECT_EQ(fetch(3), reference_frame(3));  // cached: 6 enters the window
  EXPECT_EQ(m.frames_rendered.load(), before + 5);
  EXPECT_EQ(drawn(), (std::vector<int>{2, 3, 4, 5, 6}));
  EXPECT_EQ(fetch(6), reference_frame(6));  // drawn ahead, served from the cache; 9 enters
  EXPECT_EQ(fetch(8), reference_frame(8));  // cold: 8, then 9 (cached already) and no further
  EXPECT_EQ(m.frames_rendered.load(), before + 7);
  EXPECT_EQ(drawn(), (std::vector<int>{2, 3, 4, 5, 6, 8, 9}));
}

// Frames are drawn ahead only into the frame cache: a server that keeps none (no data dir)
// draws only what is asked for.
TEST(SimulationFrames, WithoutAFrameCacheNothingIsDrawnAhead) {
  Limits l;
  l.frame_readahead = 4;
  Options o = TestServer::MakeOptions(TestRobotsDir(), "", l);
  o.data_dir.clear();
  TestServer server(o);
  auto c = server.Client();
  const json sim = SimulateFramed(c, 1000);
  ASSERT_FALSE(sim.is_null());
  const auto before = server.service().metrics().frames_rendered.load();
  ASSERT_EQ(c.Get(sim["frames"][0].get<std::string>())->status, 200);
  server.service().background().WaitIdle();
  EXPECT_EQ(server.service().metrics().frames_rendered.load(), before + 1);
}

// A server stopped while frames are queued or being drawn ahead stops cleanly (the
// sanitizer build checks that no draw outlives what it uses).
TEST(SimulationFrames, StoppingWhileDrawingAheadIsClean) {
  Limits l;
  l.frame_readahead = 8;
  for (int round = 0; round < 3; ++round) {
    TestServer server(TestRobotsDir(), TempDir("data-readahead-stop"), l);
    auto c = server.Client();
    const json sim = SimulateFramed(c, 1000);
    ASSERT_FALSE(sim.is_null());
    ASSERT_EQ(c.Get(sim["frames"][0].get<std::string>())->status, 200);
  }
}

// The frame cache is written without fsync, so a crash can leave a cut file: only a whole PNG
// is served from it; anything else is drawn again (and the file replaced).
TEST_F(Simulation, ACutCachedFrameIsDrawnAgain) {
  const json r = Post("/simulate", FramedSwing(500));
  const std::string id = r["id"];
  auto c = server_->Client();
  auto f = c.Get(r["frames"][1].get<std::string>());
  ASSERT_EQ(f->status, 200);
  const auto file = *data_ / "simulations" / id / "frames" / "1.png";
  ASSERT_TRUE(std::filesystem::exists(file));
  std::filesystem::resize_file(file, f->body.size() / 2);
  const auto before = server_->service().metrics().frames_rendered.load();
  auto again = c.Get(r["frames"][1].get<std::string>());
  ASSERT_EQ(again->status, 200);
  EXPECT_EQ(again->body, f->body);
  EXPECT_EQ(server_->service().metrics().frames_rendered.load(), before + 1);
  EXPECT_EQ(std::filesystem::file_size(file), f->body.size());
}

// Passive runs of real robots under the default joint_limits "enforce": every record within
// 1e-3 of the limits, position events listed, no energy gained at the stops.
TEST_F(Simulation, PassivePandaAndUr5StayWithinTheirLimits) {
  for (const char* robot : {"panda", "ur5"}) {
    auto c = server_->Client();
    const json desc = json::parse(c.Get(std::string("/robots/") + robot)->body);
    const std::size_t n = desc["dof"].get<std::size_t>();
    std::vector<double> q0(n, 0.0);
    if (std::string(robot) == "panda") q0 = {0, 0, 0, -1.5, 0, 1.5, 0, 0.02, 0.02};
    json b = {{"robot", robot}, {"q0", q0}, {"dt", 1e-3}, {"duration", 3}, {"integrator", "rk4"}};
    const json r = Post("/simulate", b);
    ASSERT_EQ(r["joint_limits"], "enforce");
    std::vector<double> lower(n), upper(n);
    for (std::size_t j = 0; j < n; ++j) {
      const json& lim = desc["joints"][j]["limits"];
      lower[j] = lim.contains("lower") && lim["lower"].is_number() ? lim["lower"].get<double>() : -1e300;
      upper[j] = lim.contains("upper") && lim["upper"].is_number() ? lim["upper"].get<double>() : 1e300;
      if (lower[j] == upper[j]) lower[j] = -1e300, upper[j] = 1e300;  // no limits
    }
    for (const auto& row : r["q"])
      for (std::size_t j = 0; j < n; ++j) {
        EXPECT_GE(row[j].get<double>(), lower[j] - 1e-3) << robot << " joint " << j;
        EXPECT_LE(row[j].get<double>(), upper[j] + 1e-3) << robot << " joint " << j;
      }
    bool position_event = false;
    for (const auto& e : r["events"]) {
      ASSERT_TRUE(e["step"].is_number_integer() && e["t"].is_number() && e["joint"].is_string() && e["kind"].is_string());
      position_event = position_event || e["kind"] == "position_limit";
    }
    if (std::string(robot) == "panda") {
      EXPECT_TRUE(position_event) << "the Panda falls onto a stop in 3 s";
    }
    const json& eb = r["energy_balance"];
    EXPECT_GE(eb["loss_impacts"].get<double>(), 0);
    EXPECT_LE(r["energy"].back().get<double>(), r["energy"][0].get<double>() + 1e-6 * (1 + eb["scale"].get<double>()))
        << robot << " gained energy";
  }
}

TEST_F(Simulation, EffortIsSaturatedAndReported) {
  json b = Swing(100);
  b["torques"] = {{"constant", {500, -500}}};  // planar2r: effort 50 N m
  const json r = Post("/simulate", b);
  for (const auto& row : r["tau"]) {
    EXPECT_LE(std::abs(row[0].get<double>()), 50 + 1e-12);
    EXPECT_LE(std::abs(row[1].get<double>()), 50 + 1e-12);
  }
  bool effort = false;
  for (const auto& e : r["events"]) effort = effort || e["kind"] == "effort_limit";
  EXPECT_TRUE(effort);
  b["joint_limits"] = "ignore";
  EXPECT_EQ(Post("/simulate", b)["tau"][50][0].get<double>(), 500.0);
}

TEST_F(Simulation, Q0OutsideTheLimitsIs400UnderEnforceAndAWarningUnderIgnore) {
  json b = Swing(10);
  b["q0"] = {0.1, 3.5};  // elbow limit 3 rad
  const json p = Post("/simulate", b, 400);
  EXPECT_EQ(p["pointer"], "/q0/1");
  EXPECT_NE(p["detail"].get<std::string>().find("elbow"), std::string::npos) << p["detail"];
  b["joint_limits"] = "ignore";
  const json r = Post("/simulate", b);
  bool warned = false;
  for (const auto& w : r["warnings"]) warned = warned || w["kind"] == "q0_outside_limits";
  EXPECT_TRUE(warned) << r["warnings"].dump();
}

TEST_F(Simulation, CoarseEulerWarnsOfEnergyDrift) {
  json b = {{"robot", "mr_example"}, {"q0", {0.1, 0.1, 0.1}}, {"dt", 0.05}, {"duration", 5}, {"joint_limits", "ignore"}};
  const json r = Post("/simulate", b);
  bool drift = false;
  for (const auto& w : r["warnings"])
    if (w["kind"] == "energy_drift") {
      drift = true;
      const std::string d = w["detail"];
      EXPECT_NE(d.find("dt"), std::string::npos) << d;
      EXPECT_NE(d.find("rk4"), std::string::npos) << d;
    }
  EXPECT_TRUE(drift) << r["warnings"].dump();
  b["dt"] = 1e-3;
  b["integrator"] = "rk4";
  const json fine = Post("/simulate", b);
  for (const auto& w : fine["warnings"]) EXPECT_NE(w["kind"], "energy_drift");
}

TEST_F(Simulation, NewtonEulerDynamicsAgreesWithAba) {
  json b = Swing(300);
  const json aba = Post("/simulate", b);
  b["dynamics"] = "newton_euler";
  const json ne = Post("/simulate", b);
  EXPECT_EQ(ne["dynamics"], "newton_euler");
  for (std::size_t k = 0; k < aba["q"].size(); ++k)
    for (std::size_t j = 0; j < 2; ++j)
      EXPECT_NEAR(ne["q"][k][j].get<double>(), aba["q"][k][j].get<double>(), 1e-10);
}

TEST_F(Simulation, ControllerRunsCarryTheReferenceAndTheError) {
  json b = Swing(1000);
  json ctrl = {{"kind", "computed_torque"}, {"goal", {0.2, 0.9}}, {"duration", 1.0}, {"kp", 400}, {"kd", 40}};
  b["torques"] = {{"controller", ctrl}};
  const json r = Post("/simulate", b);
  ASSERT_EQ(r["q_ref"].size(), r["q"].size());
  ASSERT_EQ(r["qd_ref"].size(), r["q"].size());
  ASSERT_EQ(r["error"].size(), r["q"].size());
  for (std::size_t k = 0; k < r["q"].size(); k += 97)
    for (std::size_t j = 0; j < 2; ++j)
      EXPECT_NEAR(r["error"][k][j].get<double>(), r["q_ref"][k][j].get<double>() - r["q"][k][j].get<double>(), 1e-12);
  EXPECT_NEAR(r["q_ref"].back()[1].get<double>(), 0.9, 1e-12);
  // A wrong model (the controller believes gravity is zero) tracks worse than the true one.
  ctrl["model"] = {{"robot", "planar2r"}, {"gravity", {0, 0, 0}}};
  b["torques"] = {{"controller", ctrl}};
  const json wrong = Post("/simulate", b);
  auto worst = [](const json& a) {
    double m = 0;
    for (const auto& row : a["error"])
      for (const auto& x : row) m = std::max(m, std::abs(x.get<double>()));
    return m;
  };
  EXPECT_GT(worst(wrong), 2 * worst(r));
  ctrl["model"] = {{"robot", "ur5"}};
  b["torques"] = {{"controller", ctrl}};
  EXPECT_EQ(Post("/simulate", b, 400)["pointer"], "/torques/controller/model/robot");
  // Open-loop runs have none of them.
  EXPECT_FALSE(Post("/simulate", Swing(10)).contains("q_ref"));
}

TEST_F(Simulation, RestitutionBouncesOffTheStop) {
  // planar2r's elbow thrown into its +3 rad stop, without gravity or friction.
  json b = {{"robot", "planar2r"}, {"q0", {0.0, 2.9}}, {"qd0", {0.0, 3.0}}, {"dt", 1e-4}, {"steps", 2000},
            {"integrator", "rk4"}, {"gravity", {0, 0, 0}}, {"joint_friction", false}};
  const json plastic = Post("/simulate", b);
  b["restitution"] = 1.0;
  const json elastic = Post("/simulate", b);
  EXPECT_LE(plastic["q"].back()[1].get<double>(), 3.0 + 1e-9);
  EXPECT_LT(elastic["q"].back()[1].get<double>(), plastic["q"].back()[1].get<double>() - 0.1);  // it came back
  EXPECT_GT(elastic["energy_balance"]["end"].get<double>(), plastic["energy_balance"]["end"].get<double>());
  b["restitution"] = 1.5;
  EXPECT_EQ(Post("/simulate", b, 400)["pointer"], "/restitution");
}

TEST_F(Simulation, PlotSeparatesUnitsMarksEventsAndDrawsTheReference) {
  auto c = server_->Client();
  auto count = [](const std::string& svg, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = 0; (at = svg.find(what, at)) != std::string::npos; ++at) ++n;
    return n;
  };
  // Panda: 7 revolute joints (rad, N m) and 2 prismatic fingers (m, N) on separate panels;
  // falling onto its stops gives limit events, drawn as markers.
  json b = {{"robot", "panda"}, {"q0", {0, 0, 0, -1.5, 0, 1.5, 0, 0.02, 0.02}}, {"dt", 1e-3}, {"duration", 2},
            {"integrator", "rk4"}};
  const json r = Post("/simulate", b);
  const std::string svg = c.Get(r["plot_url"].get<std::string>())->body;
  EXPECT_EQ(count(svg, "joint angles q (rad)"), 1u);
  EXPECT_EQ(count(svg, "joint positions q (m)"), 1u);
  EXPECT_EQ(count(svg, "joint torques tau (N m)"), 1u);
  EXPECT_EQ(count(svg, "joint forces tau (N)"), 1u);
  EXPECT_EQ(count(svg, "<polyline"), 9u + 9u + 1u);
  std::size_t marked = 0;  // position and effort events are drawn, velocity events are not
  for (const auto& e : r["events"]) marked += e["kind"] != "velocity_limit";
  EXPECT_EQ(count(svg, "class=\"event\""), marked);
  // planar2r's elbow thrown into its stop: one position event, one marker.
  json stop = {{"robot", "planar2r"}, {"q0", {0.0, 2.9}}, {"qd0", {0.0, 3.0}}, {"dt", 1e-4}, {"steps", 1000},
               {"gravity", {0, 0, 0}}, {"joint_friction", false}};
  const json rs = Post("/simulate", stop);
  ASSERT_FALSE(rs["events"].empty());
  EXPECT_GE(count(c.Get(rs["plot_url"].get<std::string>())->body, "class=\"event\""), 1u);
  // The legend column fits the longest joint name ("panda_finger_joint1", 19 characters).
  const std::size_t w = svg.find("width=\"");
  const int width = std::stoi(svg.substr(w + 7));
  const std::size_t label = svg.find(">panda_finger_joint1<");
  ASSERT_NE(label, std::string::npos);
  const std::size_t x = svg.rfind("x=\"", label);
  EXPECT_LE(std::stod(svg.substr(x + 3)) + 7 * 19, width);
  // A controller run: the reference dashed and a tracking-error panel.
  json ct = Swing(500);
  ct["torques"] = {{"controller", {{"goal", {0.2, 0.9}}, {"duration", 0.5}, {"kp", 400}, {"kd", 40}}}};
  const std::string csvg = c.Get(Post("/simulate", ct)["plot_url"].get<std::string>())->body;
  EXPECT_EQ(count(csvg, "tracking error q_ref - q (rad)"), 1u);
  EXPECT_EQ(count(csvg, "stroke-dasharray=\"6 4\""), 2u);  // q_ref of both joints
  EXPECT_EQ(count(csvg, "<polyline"), 2u + 2u + 2u + 2u + 1u);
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

// ---- robots with mimic joints: the run is over the independent joints ----

Eigen::MatrixXd Rows(const json& rows) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows[0].size()));
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t c = 0; c < rows[r].size(); ++c)
      m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c].get<double>();
  return m;
}
json Arr(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

// The mimic arm (q_c = -0.7 q_b + 0.3) simulated through HTTP over its 2 independent joints;
// each recorded qdd is the mimic-free arm's dynamics with the coupling applied here by hand:
//   qdd = (G^T M_full G)^-1 (tau - G^T (c_full + g_full)) at q_full = G q + o, qd_full = G qd,
// M_full and c_full + g_full from /mass-matrix and /bias-forces of the mimic-free arm.
TEST_F(Simulation, MimicRobotRunsOnItsIndependentJointsAsTheFreeRobotWithG) {
  const json mimic = {{"urdf", ThreeJointArm(true)}}, free = {{"urdf", ThreeJointArm(false)}};
  Eigen::MatrixXd G(3, 2);
  G << 1, 0, 0, 1, 0, -0.7;
  const Eigen::Vector3d o(0, 0, 0.3);
  json req = {{"robot", mimic}, {"q0", {0.4, -0.9}}, {"qd0", {0.7, 1.3}}, {"dt", 1e-3}, {"steps", 300},
              {"integrator", "rk4"}, {"torques", {{"constant", {0.5, -0.2}}}}, {"render", {{"fps", 10}, {"width", 64}, {"height", 48}}}};
  const json r = Post("/simulate", req);
  ASSERT_TRUE(r["ok"].get<bool>()) << r.dump().substr(0, 400);
  EXPECT_EQ(r["joints"], json({"a", "b"}));
  const Eigen::MatrixXd q = Rows(r["q"]), qd = Rows(r["qd"]), qdd = Rows(r["qdd"]), tau = Rows(r["tau"]);
  ASSERT_EQ(q.cols(), 2);
  ASSERT_EQ(q.rows(), 301);
  for (int k : {0, 120, 300}) {
    const Eigen::VectorXd qk = q.row(k).transpose(), qdk = qd.row(k).transpose();
    const json M = Post("/mass-matrix", {{"robot", free}, {"q", Arr(G * qk + o)}});
    const json b = Post("/bias-forces", {{"robot", free}, {"q", Arr(G * qk + o)}, {"qd", Arr(G * qdk)}});
    Eigen::VectorXd h(3);
    for (int i = 0; i < 3; ++i) h[i] = b["c"][i].get<double>() + b["g"][i].get<double>();
    const Eigen::MatrixXd Mq = G.transpose() * Rows(M["mass_matrix"]) * G;
    const Eigen::VectorXd by_hand = Mq.llt().solve(tau.row(k).transpose() - G.transpose() * h);
    EXPECT_LT((qdd.row(k).transpose() - by_hand).cwiseAbs().maxCoeff(), 1e-9 * (1 + by_hand.norm())) << "record " << k;
  }
  const json& e = r["energy_balance"];
  EXPECT_LT(std::abs(e["mismatch"].get<double>()), 1e-6 * e["scale"].get<double>()) << e.dump();
  // q0 over the full tree is refused: the coordinates are the independent joints
  req["q0"] = {0.4, -0.9, 0.93};
  EXPECT_EQ(Post("/simulate", req, 400)["pointer"], "/q0");
  // frames draw the full tree (q_full = G q + o)
  auto c = server_->Client();
  auto png = c.Get(r["frames"][2].get<std::string>());
  ASSERT_TRUE(png);
  EXPECT_EQ(png->status, 200) << png->body.substr(0, 300);
  EXPECT_EQ(png->body.substr(1, 3), "PNG");
  EXPECT_EQ(c.Get(r["plot_url"].get<std::string>())->status, 200);
}

// The published Kinova Gen3 + Robotiq 2F-85 (five mimic finger joints) as a --robots entry with
// the kortex package on --package-path: a passive run under enforce over its 8 coordinates
// balances its energy, both fingers mirror each other at every record (the gripper is symmetric
// under a half turn about its axis: right = Rz(pi) left in robotiq_arg2f_base_link, from the
// full tree's FK of q_full = G q + o, here in process), and its frames render.
TEST(SimulationMimic, Gen3WithRobotiq2F85PassiveRunKeepsTheFingersSymmetric) {
  const std::filesystem::path src(CHAINDYN_SOURCE_DIR);
  const auto robots = TempDir("robots-gen3");
  std::filesystem::copy_file(src / "tests/data/robots/gen3_robotiq_2f_85.urdf", robots / "gen3_2f85.urdf");
  Options o = TestServer::MakeOptions(robots, TempDir("data-gen3"));
  o.package_paths = {src / "tests/data/realworld"};
  TestServer s(o);
  const json req = {{"robot", "gen3_2f85"}, {"q0", {0, 0.3, 0, 1.2, 0, 0.8, 0, 0.4}}, {"dt", 1e-3}, {"steps", 600},
                    {"integrator", "rk4"}, {"render", {{"fps", 10}, {"width", 96}, {"height", 72}}}};
  auto res = s.Client().Post("/simulate", req.dump(), "application/json");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body.substr(0, 500);
  const json r = json::parse(res->body);
  ASSERT_TRUE(r["ok"].get<bool>()) << r["message"];
  ASSERT_EQ(r["joints"].size(), 8u);
  EXPECT_EQ(r["joints"][7], "finger_joint");
  const json& e = r["energy_balance"];
  EXPECT_LT(std::abs(e["mismatch"].get<double>()), 1e-5 * e["scale"].get<double>()) << e.dump();
  EXPECT_GT(e["scale"].get<double>(), 1.0);  // it moved: gravity did work

  urdf::LoadOptions lo;
  lo.package_paths = o.package_paths;
  const urdf::Robot robot = urdf::LoadUrdfFile(robots / "gen3_2f85.urdf", lo);
  CoupledData cd(robot.model, robot.coupling);
  const int base = robot.model.FindFrame("robotiq_arg2f_base_link");
  const int left = robot.model.FindFrame("left_inner_finger_pad"), right = robot.model.FindFrame("right_inner_finger_pad");
  ASSERT_GE(base, 0);
  ASSERT_GE(left, 0);
  ASSERT_GE(right, 0);
  Eigen::Matrix3d half_turn = Eigen::Vector3d(-1, -1, 1).asDiagonal();
  const Eigen::MatrixXd q = Rows(r["q"]);
  ASSERT_EQ(q.cols(), 8);
  double finger_moved = 0;
  for (Eigen::Index k = 0; k < q.rows(); ++k) {
    CoupledFramesForwardKinematics(robot.model, robot.coupling, cd, q.row(k).transpose());
    const SE3 Tb = cd.full.oMf[base];
    const Eigen::Vector3d pl = Tb.R.transpose() * (cd.full.oMf[left].p - Tb.p);
    const Eigen::Vector3d pr = Tb.R.transpose() * (cd.full.oMf[right].p - Tb.p);
    EXPECT_LT((pr - half_turn * pl).norm(), 1e-12) << "record " << k;
    finger_moved = std::max(finger_moved, std::abs(q(k, 7) - 0.4));
  }
  EXPECT_GT(finger_moved, 1e-3);  // the fingers swung, so the symmetry is not that of a rest
  for (const auto& f : {r["frames"][0], r["frames"][5]}) {
    auto png = s.Client().Get(f.get<std::string>());
    ASSERT_TRUE(png);
    EXPECT_EQ(png->status, 200) << png->body.substr(0, 300);
    EXPECT_EQ(png->body.substr(1, 3), "PNG");
  }
}

}  // namespace
}  // namespace chaindyn::api::test
