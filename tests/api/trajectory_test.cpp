// POST /trajectory and POST /time-optimal through the real server, against independent truths:
// the book's JointTrajectory and ScrewTrajectory examples, the closed-form time scalings, the
// bang-bang closed form of a constant inertia, /inverse-dynamics and /forward-kinematics of the
// answers' own samples, and the time scaling law of a problem without gravity.
#include "core/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

using nlohmann::json;

class Chapter9 : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { server_ = new TestServer(TestRobotsDir(), TempDir("data-ch9")); }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  static json Post(const std::string& path, const json& body, int expect = 200) {
    auto c = server_->Client();
    auto r = c.Post(path, body.dump(), "application/json");
    EXPECT_TRUE(r) << path;
    if (!r) return json();
    EXPECT_EQ(r->status, expect) << path << " " << r->body.substr(0, 400);
    return json::parse(r->body);
  }
  // A problem's pointer, and its detail containing `words`.
  static void ExpectProblem(const std::string& path, const json& body, int status, const std::string& pointer,
                            const std::string& words = "") {
    const json p = Post(path, body, status);
    EXPECT_EQ(p.value("pointer", "?"), pointer) << p.dump();
    if (!words.empty()) { EXPECT_NE(p.value("detail", "").find(words), std::string::npos) << p.dump(); }
  }
  static TestServer* server_;
};
TestServer* Chapter9::server_ = nullptr;

json Pose(const Matrix4d& X) {
  json rows = json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({X(r, 0), X(r, 1), X(r, 2), X(r, 3)});
  return rows;
}
Matrix4d PoseOf(const json& j) {
  Matrix4d X;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) X(r, c) = j[r][c].get<double>();
  return X;
}

// The book's JointTrajectory example (cubic, Tf = 4, N = 6), with the derivatives of 9.15.
TEST_F(Chapter9, JointTrajectoryBookExample) {
  const std::vector<double> start = {1, 0, 0, 1, 1, 0.2, 0, 1}, end = {1.2, 0.5, 0.6, 1.1, 2, 2, 0.9, 1};
  const json r =
      Post("/trajectory",
           {{"kind", "joint"}, {"start", start}, {"end", end}, {"duration", 4}, {"scaling", "cubic"}, {"samples", 6}});
  const double expected[6][8] = {{1, 0, 0, 1, 1, 0.2, 0, 1},
                                 {1.0208, 0.052, 0.0624, 1.0104, 1.104, 0.3872, 0.0936, 1},
                                 {1.0704, 0.176, 0.2112, 1.0352, 1.352, 0.8336, 0.3168, 1},
                                 {1.1296, 0.324, 0.3888, 1.0648, 1.648, 1.3664, 0.5832, 1},
                                 {1.1792, 0.448, 0.5376, 1.0896, 1.896, 1.8128, 0.8064, 1},
                                 {1.2, 0.5, 0.6, 1.1, 2, 2, 0.9, 1}};
  ASSERT_EQ(r["q"].size(), 6u);
  for (int i = 0; i < 6; ++i) {
    const double t = 0.8 * i, tau = t / 4;
    EXPECT_NEAR(r["t"][i].get<double>(), t, 1e-15);
    EXPECT_NEAR(r["s"][i].get<double>(), 3 * tau * tau - 2 * tau * tau * tau, 1e-15);
    EXPECT_NEAR(r["sdot"][i].get<double>(), (6 * tau - 6 * tau * tau) / 4, 1e-15);
    // the cubic's acceleration jumps at both ends: there sddot is the value outside, 0
    EXPECT_NEAR(r["sddot"][i].get<double>(), i == 0 || i == 5 ? 0.0 : (6 - 12 * tau) / 16, 1e-15);
    for (int j = 0; j < 8; ++j) {
      EXPECT_NEAR(r["q"][i][j].get<double>(), expected[i][j], 1e-14);
      EXPECT_NEAR(r["qd"][i][j].get<double>(), r["sdot"][i].get<double>() * (end[j] - start[j]), 1e-15);
      EXPECT_NEAR(r["qdd"][i][j].get<double>(), r["sddot"][i].get<double>() * (end[j] - start[j]), 1e-15);
    }
  }
  // the book's CubicTimeScaling(2, 0.6) = 0.216 and QuinticTimeScaling(2, 0.6) = 0.16308
  for (const auto& [scaling, value] : {std::pair{"cubic", 0.216}, std::pair{"quintic", 0.16308}}) {
    const json q =
        Post("/trajectory",
             {{"kind", "joint"}, {"start", {0}}, {"end", {1}}, {"duration", 2}, {"scaling", scaling}, {"dt", 0.6}});
    EXPECT_NEAR(q["s"][1].get<double>(), value, 1e-15) << scaling;
  }
}

// With dt the samples are k dt, and the last one is the duration itself.
TEST_F(Chapter9, DtEndsAtTheDuration) {
  const json r =
      Post("/trajectory", {{"kind", "joint"}, {"start", {0, 1}}, {"end", {1, 0}}, {"duration", 1.05}, {"dt", 0.1}});
  ASSERT_EQ(r["t"].size(), 12u);  // 0, 0.1, ..., 1.0, 1.05
  EXPECT_NEAR(r["t"][10].get<double>(), 1.0, 1e-15);
  EXPECT_EQ(r["t"][11].get<double>(), 1.05);
  EXPECT_EQ(r["s"][11].get<double>(), 1.0);
  EXPECT_EQ(r["q"][11][0].get<double>(), 1.0);
  // a dt that divides the duration: no repeated last sample
  const json e = Post("/trajectory", {{"kind", "joint"}, {"start", {0}}, {"end", {1}}, {"duration", 1}, {"dt", 0.25}});
  ASSERT_EQ(e["t"].size(), 5u);
  EXPECT_EQ(e["t"][4].get<double>(), 1.0);
}

// The book's ScrewTrajectory (cubic) and CartesianTrajectory (quintic) examples: the samples are the
// core's to the last bit (JSON numbers round-trip), and the book's printed values to 3 decimals.
TEST_F(Chapter9, ScrewAndCartesianBookExamples) {
  Matrix4d Xs, Xe;
  Xs << 1, 0, 0, 1, 0, 1, 0, 0, 0, 0, 1, 1, 0, 0, 0, 1;
  Xe << 0, 0, 1, 0.1, 1, 0, 0, 0, 0, 1, 0, 4.1, 0, 0, 0, 1;
  const json screw = Post("/trajectory", {{"kind", "screw"},
                                          {"start", Pose(Xs)},
                                          {"end", Pose(Xe)},
                                          {"duration", 5},
                                          {"scaling", "cubic"},
                                          {"samples", 4}});
  const json cart = Post("/trajectory", {{"kind", "cartesian"},
                                         {"start", Pose(Xs)},
                                         {"end", Pose(Xe)},
                                         {"duration", 5},
                                         {"scaling", "quintic"},
                                         {"samples", 4}});
  const std::vector<Matrix4d> s_core = ScrewTrajectory(Xs, Xe, 5, 4, 3), c_core = CartesianTrajectory(Xs, Xe, 5, 4, 5);
  ASSERT_EQ(screw["poses"].size(), 4u);
  ASSERT_EQ(cart["poses"].size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT((PoseOf(screw["poses"][i]) - s_core[i]).cwiseAbs().maxCoeff(), 1e-15) << i;
    EXPECT_LT((PoseOf(cart["poses"][i]) - c_core[i]).cwiseAbs().maxCoeff(), 1e-15) << i;
  }
  EXPECT_NEAR(PoseOf(screw["poses"][1])(0, 3), 0.441, 5e-4);
  EXPECT_NEAR(PoseOf(screw["poses"][2])(2, 3), 3.274, 5e-4);
  EXPECT_NEAR(PoseOf(cart["poses"][1])(0, 0), 0.937, 5e-4);
  EXPECT_NEAR(PoseOf(cart["poses"][2])(2, 3), 3.449, 5e-4);
  EXPECT_FALSE(screw.contains("q"));
}

// inverse_kinematics: the joint path whose forward kinematics is every pose.
TEST_F(Chapter9, CartesianWithInverseKinematicsTracksThePoses) {
  const std::vector<double> qa = {0.1, -1.2, 1.4, -0.6, 1.2, 0.3}, qb = {0.6, -1.0, 1.1, -0.9, 1.0, 0.5};
  const Matrix4d Xa = PoseOf(Post("/forward-kinematics", {{"robot", "ur5"}, {"q", qa}})["transform"]);
  const Matrix4d Xb = PoseOf(Post("/forward-kinematics", {{"robot", "ur5"}, {"q", qb}})["transform"]);
  const json r = Post("/trajectory", {{"robot", "ur5"},
                                      {"kind", "cartesian"},
                                      {"start", Pose(Xa)},
                                      {"end", Pose(Xb)},
                                      {"duration", 2},
                                      {"samples", 11},
                                      {"inverse_kinematics", true},
                                      {"q0", qa}});
  ASSERT_EQ(r["q"].size(), 11u);
  ASSERT_EQ(r["success"].size(), 11u);
  for (int i = 0; i < 11; ++i) {
    EXPECT_TRUE(r["success"][i].get<bool>()) << i;
    const Matrix4d X = PoseOf(Post("/forward-kinematics", {{"robot", "ur5"}, {"q", r["q"][i]}})["transform"]);
    EXPECT_LT((X - PoseOf(r["poses"][i])).cwiseAbs().maxCoeff(), 1e-5) << i;
  }
}

TEST_F(Chapter9, TrajectoryBadInput) {
  const json good = {{"kind", "joint"}, {"start", {0, 0}}, {"end", {1, 1}}, {"duration", 1}, {"samples", 3}};
  Post("/trajectory", good);
  auto with = [&](const char* key, const json& v) {
    json b = good;
    if (v.is_null()) b.erase(key);
    else b[key] = v;
    return b;
  };
  ExpectProblem("/trajectory", with("kind", "spline"), 400, "/kind");
  ExpectProblem("/trajectory", with("end", {1, 1, 1}), 400, "/end");
  ExpectProblem("/trajectory", with("duration", 0), 400, "/duration");
  ExpectProblem("/trajectory", with("scaling", "septic"), 400, "/scaling");
  ExpectProblem("/trajectory", with("samples", 1), 400, "/samples");
  ExpectProblem("/trajectory", with("samples", nullptr), 400, "/samples");
  ExpectProblem("/trajectory", with("dt", 0.1), 400, "/samples");
  json tiny_dt = good;
  tiny_dt.erase("samples");
  tiny_dt["dt"] = 1e-9;
  ExpectProblem("/trajectory", tiny_dt, 400, "/dt");
  ExpectProblem("/trajectory", with("colour", "red"), 400, "/colour");
  ExpectProblem("/trajectory", with("inverse_kinematics", true), 400, "/inverse_kinematics");
  ExpectProblem("/trajectory", with("robot", "ur5"), 400, "/start");  // 2 entries, the UR5 has 6 joints
  json screw = {{"kind", "screw"},
                {"start", {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}},
                {"end", {{2, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}},
                {"duration", 1},
                {"samples", 3}};
  ExpectProblem("/trajectory", screw, 400, "/end", "rigid");
}

// ---- /time-optimal ----

// One joint of the planar 2R moves, no gravity: tau_2 = M22 qdd_2 = m2 L2^2 qdd_2 (the elbow's
// inertia does not change with q_2 and qd_1 = 0 leaves no velocity term at joint 2), so with joint 1
// unlimited the answer is bang-bang: T = 2 sqrt(d M22 / tau_max).
TEST_F(Chapter9, TimeOptimalBangBangClosedForm) {
  const double d = 1.5, tau = 2.0, M22 = kM2 * kL2 * kL2;
  const json r = Post("/time-optimal", {{"robot", "planar2r"},
                                        {"path", {{"q", {{0.3, -0.5}, {0.3, -0.5 + d}}}}},
                                        {"tau_max", {1e6, tau}},
                                        {"gravity", {0, 0, 0}},
                                        {"grid", 400}});
  const double T = 2 * std::sqrt(d * M22 / tau);
  EXPECT_NEAR(r["duration"].get<double>(), T, 0.005 * T);
  EXPECT_EQ(r["t"].back().get<double>(), r["duration"].get<double>());
  EXPECT_EQ(r["method"], "reachability analysis (TOPP-RA)");
  ASSERT_EQ(r["switches"].size(), 1u);
  EXPECT_NEAR(r["switches"][0].get<double>(), 0.5, 0.01);
  for (const char* key : {"t", "s", "sdot", "sddot", "q", "qd", "qdd", "tau"}) EXPECT_EQ(r[key].size(), 400u) << key;
  // the same path as a /trajectory request: the same answer
  const json via = Post(
      "/time-optimal",
      {{"robot", "planar2r"},
       {"path",
        {{"trajectory",
          {{"kind", "joint"}, {"start", {0.3, -0.5}}, {"end", {0.3, -0.5 + d}}, {"duration", 1}, {"samples", 2}}}}},
       {"tau_max", {1e6, tau}},
       {"gravity", {0, 0, 0}},
       {"grid", 400}});
  EXPECT_EQ(via["duration"], r["duration"]);
}

// Random splines for the bundled UR5 and Panda under their URDF effort limits (GET /robots/NAME):
// every sample's torque recomputed by /inverse-dynamics is within its limit + 0.5 %, and at almost
// every sample some joint is at its limit (bang-bang).
TEST_F(Chapter9, TimeOptimalBundledRobotsStayInsideTheirLimits) {
  for (const auto& [robot, seed] : {std::pair{std::string("ur5"), 1u}, std::pair{std::string("panda"), 2u}}) {
    auto c = server_->Client();
    const auto g = c.Get("/robots/" + robot);
    ASSERT_TRUE(g && g->status == 200) << robot;
    const json info = json::parse(g->body);
    std::vector<double> lo, hi, effort;
    for (const json& jt : info["joints"]) {
      const json& l = jt["limits"];
      lo.push_back(std::max(l["lower"].get<double>(), -3.0));
      hi.push_back(std::min(l["upper"].get<double>(), 3.0));
      effort.push_back(l["effort"].get<double>());
    }
    const int n = static_cast<int>(effort.size());
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> U(0.25, 0.75);
    json wp = json::array();
    for (int k = 0; k < 4; ++k) {
      json q = json::array();
      for (int j = 0; j < n; ++j) q.push_back(lo[j] + (hi[j] - lo[j]) * U(rng));
      wp.push_back(q);
    }
    const int G = 300;
    const json r = Post("/time-optimal", {{"robot", robot}, {"path", {{"q", wp}}}, {"grid", G}});
    ASSERT_EQ(r["q"].size(), static_cast<size_t>(G)) << robot;
    json states = json::array();
    for (int i = 0; i < G; ++i) states.push_back({{"q", r["q"][i]}, {"qd", r["qd"][i]}, {"qdd", r["qdd"][i]}});
    const json id = Post("/inverse-dynamics", {{"robot", robot}, {"states", states}});
    ASSERT_EQ(id["results"].size(), static_cast<size_t>(G));
    int saturated = 0;
    for (int i = 0; i < G; ++i) {
      double worst = 0;
      for (int j = 0; j < n; ++j) {
        const double t = id["results"][i]["tau"][j].get<double>();
        EXPECT_LE(std::abs(t), effort[j] * 1.005) << robot << " sample " << i << " joint " << j;
        EXPECT_NEAR(t, r["tau"][i][j].get<double>(), 1e-9 * (1 + std::abs(t)));
        worst = std::max(worst, std::abs(t) / effort[j]);
      }
      saturated += worst >= 0.995;
    }
    EXPECT_GE(saturated, 0.95 * G) << robot;
    EXPECT_FALSE(r["switches"].empty()) << robot;
  }
}

// Without gravity the problem scales: tau_max times k gives sddot times k, sdot times sqrt(k) and
// the duration over sqrt(k), exactly on the same grid.
TEST_F(Chapter9, TimeOptimalScalesWithTheLimits) {
  const json path = {{"q", {{0, -1, 1, 0, 0.5, 0}, {0.8, -1.4, 1.6, 0.4, 0.2, 0.3}, {1.2, -1.1, 0.9, 0.6, 0.8, 0}}}};
  const json a = Post("/time-optimal", {{"robot", "ur5"},
                                        {"path", path},
                                        {"gravity", {0, 0, 0}},
                                        {"grid", 200},
                                        {"tau_max", {150, 150, 150, 28, 28, 28}}});
  const json b = Post("/time-optimal", {{"robot", "ur5"},
                                        {"path", path},
                                        {"gravity", {0, 0, 0}},
                                        {"grid", 200},
                                        {"tau_max", {600, 600, 600, 112, 112, 112}}});
  EXPECT_NEAR(b["duration"].get<double>(), a["duration"].get<double>() / 2, 1e-9 * a["duration"].get<double>());
  EXPECT_NEAR(b["sdot"][100].get<double>(), 2 * a["sdot"][100].get<double>(), 1e-9 * b["sdot"][100].get<double>());
}

TEST_F(Chapter9, TimeOptimalBadInput) {
  const json good = {
      {"robot", "ur5"}, {"path", {{"q", {{0, -1, 1, 0, 0.5, 0}, {0.8, -1.4, 1.6, 0.4, 0.2, 0.3}}}}}, {"grid", 50}};
  Post("/time-optimal", good);
  auto with = [&](const char* key, const json& v) {
    json b = good;
    if (v.is_null()) b.erase(key);
    else b[key] = v;
    return b;
  };
  ExpectProblem("/time-optimal", with("path", {{"q", {{0, 0, 0, 0, 0, 0}, {1, 1, 1}}}}), 400, "/path/q/1");
  ExpectProblem("/time-optimal", with("path", {{"q", {{0, 0, 0, 0, 0, 0}}}}), 400, "/path/q");
  ExpectProblem("/time-optimal", with("path", json::object()), 400, "/path");
  ExpectProblem("/time-optimal", with("path", nullptr), 400, "/path");
  ExpectProblem("/time-optimal", with("tau_max", {150, 150, -1, 28, 28, 28}), 400, "/tau_max");
  ExpectProblem("/time-optimal", with("tau_max", {150, 150}), 400, "/tau_max");
  ExpectProblem("/time-optimal", with("qd_max", {1, 1, 1, 1, 1, 0}), 400, "/qd_max");
  ExpectProblem("/time-optimal", with("grid", 2), 400, "/grid");
  ExpectProblem("/time-optimal", with("grid", 1e9), 400, "/grid");
  ExpectProblem("/time-optimal", with("speed", 1), 400, "/speed");
  ExpectProblem("/time-optimal", with("path", {{"q", {{0, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 0}}}}), 400, "/path",
                "does not move");
  // the elbow's limits are +-pi: a waypoint beyond them
  ExpectProblem("/time-optimal", with("path", {{"q", {{0, -1, 1, 0, 0.5, 0}, {0, -1, 3.5, 0, 0.5, 0}}}}), 422, "/path",
                "position limits");
  // gravity alone beyond the shoulder's limit: the first s where it is, and the joint
  ExpectProblem("/time-optimal", with("tau_max", {150, 5, 150, 28, 28, 28}), 422, "/path", "shoulder_lift_joint");
  ExpectProblem(
      "/time-optimal",
      with("path",
           {{"trajectory", {{"kind", "joint"}, {"start", {0, 0}}, {"end", {1, 1}}, {"duration", 1}, {"samples", 2}}}}),
      400, "/path/trajectory/start");
}

// /simulate tracks a /time-optimal answer given as the computed-torque controller's reference:
// with effort saturation on (joint_limits "enforce") every torque stays inside the efforts. The
// largest distance from the plan (linear interpolation of its samples, ~2 ms apart), with and
// without saturation, is recorded as the properties enforce_max_error and ignore_max_error.
TEST_F(Chapter9, SimulationTracksATimeOptimalPlan) {
  const json plan =
      Post("/time-optimal",
           {{"robot", "ur5"},
            {"path", {{"q", {{0, -1, 1, 0, 0.5, 0}, {0.8, -1.4, 1.6, 0.4, 0.2, 0.3}, {1.2, -1.1, 0.9, 0.6, 0.8, 0}}}}},
            {"grid", 500}});
  const double T = plan["duration"].get<double>(), dt = 1e-3;
  const int steps = static_cast<int>(std::ceil(T / dt)) + 50;  // and a little rest at the goal
  const std::vector<double> effort = {150, 150, 150, 28, 28, 28};
  auto run = [&](const char* limits, bool saturated) {
    const json sim = Post(
        "/simulate",
        {{"robot", "ur5"},
         {"q0", plan["q"][0]},
         {"dt", dt},
         {"steps", steps},
         {"integrator", "rk4"},
         {"joint_limits", limits},
         {"torques", {{"controller", {{"kind", "computed_torque"}, {"kp", 2500}, {"kd", 100}, {"reference", plan}}}}}});
    EXPECT_TRUE(sim.contains("q_ref")) << sim.dump().substr(0, 300);
    const json& pt = plan["t"];
    std::size_t i = 0;
    double worst = 0;
    for (std::size_t k = 0; k < sim["t"].size(); ++k) {
      const double t = sim["t"][k].get<double>();
      if (saturated) {
        for (int j = 0; j < 6; ++j) EXPECT_LE(std::abs(sim["tau"][k][j].get<double>()), effort[j] * (1 + 1e-12)) << k;
      }
      if (t > T) {
        for (int j = 0; j < 6; ++j)
          worst = std::max(worst, std::abs(sim["q"][k][j].get<double>() - plan["q"].back()[j].get<double>()));
        continue;
      }
      while (i + 2 < pt.size() && pt[i + 1].get<double>() < t) ++i;
      const double t0 = pt[i].get<double>(), t1 = pt[i + 1].get<double>(), w = (t - t0) / (t1 - t0);
      for (int j = 0; j < 6; ++j) {
        const double planned = (1 - w) * plan["q"][i][j].get<double>() + w * plan["q"][i + 1][j].get<double>();
        worst = std::max(worst, std::abs(sim["q"][k][j].get<double>() - planned));
      }
    }
    return worst;
  };
  const double ignored = run("ignore", false), enforced = run("enforce", true);
  RecordProperty("ignore_max_error", std::to_string(ignored));
  RecordProperty("enforce_max_error", std::to_string(enforced));
  std::printf("tracking a time-optimal plan: max error %.3g rad (efforts saturated), %.3g rad (not)\n", enforced,
              ignored);
  // a reference and a goal at once: 400 naming the reference
  const json both = {{"robot", "ur5"},
                     {"q0", plan["q"][0]},
                     {"dt", dt},
                     {"steps", 10},
                     {"torques", {{"controller", {{"reference", plan}, {"goal", {0, 0, 0, 0, 0, 0}}}}}}};
  ExpectProblem("/simulate", both, 400, "/torques/controller/reference");
  json short_q = plan;
  short_q["q"].erase(short_q["q"].begin());
  const json bad = {{"robot", "ur5"},
                    {"q0", plan["q"][0]},
                    {"dt", dt},
                    {"steps", 10},
                    {"torques", {{"controller", {{"reference", short_q}}}}}};
  ExpectProblem("/simulate", bad, 400, "/torques/controller/reference/q");
}

}  // namespace
}  // namespace chaindyn::api::test
