// POST /inverse-dynamics and the other query endpoints against independent truths: the
// closed-form 2R dynamics of the book (8.1.1), the in-process core on the same robot
// (bit-identical through JSON, whose numbers round-trip exactly), and identities between
// endpoints (FD(ID(qdd)) = qdd, ID = M qdd + c + g).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "api/wire/gzip.hpp"
#include "core/inverse_dynamics.hpp"
#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

using nlohmann::json;

class Dynamics : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { server_ = new TestServer(TestRobotsDir(), TempDir("data-dyn")); }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  static json Post(const std::string& path, const json& body, int expect = 200) {
    auto c = server_->Client();
    auto r = c.Post(path, body.dump(), "application/json");
    EXPECT_TRUE(r) << path;
    if (!r) return json();
    EXPECT_EQ(r->status, expect) << path << " " << r->body;
    return json::parse(r->body);
  }
  static TestServer* server_;
};
TestServer* Dynamics::server_ = nullptr;

// Book 8.1.1 (Lagrangian of the 2R arm with point masses at the link ends), gravity g along -y.
Eigen::Vector2d ClosedForm2R(double t1, double t2, double d1, double d2, double dd1, double dd2, double g) {
  const double c2 = std::cos(t2), s2 = std::sin(t2), c1 = std::cos(t1), c12 = std::cos(t1 + t2);
  const double M11 = kM1 * kL1 * kL1 + kM2 * (kL1 * kL1 + 2 * kL1 * kL2 * c2 + kL2 * kL2);
  const double M12 = kM2 * (kL1 * kL2 * c2 + kL2 * kL2);
  const double M22 = kM2 * kL2 * kL2;
  const double cc1 = -kM2 * kL1 * kL2 * s2 * (2 * d1 * d2 + d2 * d2);
  const double cc2 = kM2 * kL1 * kL2 * d1 * d1 * s2;
  const double g1 = (kM1 + kM2) * kL1 * g * c1 + kM2 * g * kL2 * c12;
  const double g2 = kM2 * g * kL2 * c12;
  return {M11 * dd1 + M12 * dd2 + cc1 + g1, M12 * dd1 + M22 * dd2 + cc2 + g2};
}

TEST_F(Dynamics, InverseDynamicsMatchesTheClosedForm2R) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-2, 2);
  for (int k = 0; k < 5; ++k) {
    const double t1 = U(rng), t2 = U(rng), d1 = U(rng), d2 = U(rng), a1 = U(rng), a2 = U(rng);
    const json r = Post("/inverse-dynamics", {{"robot", "planar2r"},
                                              {"q", {t1, t2}},
                                              {"qd", {d1, d2}},
                                              {"qdd", {a1, a2}},
                                              {"gravity", {0, -9.81, 0}}});
    const Eigen::Vector2d expect = ClosedForm2R(t1, t2, d1, d2, a1, a2, 9.81);
    ASSERT_EQ(r["tau"].size(), 2u);
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(r["tau"][i].get<double>(), expect[i], 1e-6 * (1 + std::abs(expect[i])));
  }
}

TEST_F(Dynamics, InverseDynamicsIsBitIdenticalToTheCore) {
  RobotPtr robot = server_->service().robots().Find("planar2r");
  ASSERT_TRUE(robot);
  Data data(robot->robot->model);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-3, 3);
  VectorXd q(2), qd(2), qdd(2);
  for (int i = 0; i < 2; ++i) q[i] = U(rng), qd[i] = U(rng), qdd[i] = U(rng);
  Loads loads = Loads::Of(robot->robot->model);
  loads.f_tip << 0.1, -0.2, 0.3, 1.5, -2.5, 3.5;
  const VectorXd tau = chaindyn::InverseDynamics(robot->robot->model, data, q, qd, qdd, loads);
  const json r = Post("/inverse-dynamics", {{"robot", "planar2r"},
                                            {"q", {q[0], q[1]}},
                                            {"qd", {qd[0], qd[1]}},
                                            {"qdd", {qdd[0], qdd[1]}},
                                            {"f_tip", {0.1, -0.2, 0.3, 1.5, -2.5, 3.5}}});
  EXPECT_EQ(r["tau"][0].get<double>(), tau[0]);
  EXPECT_EQ(r["tau"][1].get<double>(), tau[1]);
}

// Each entry of a vector-valued `states` batch (`key` of every result) against the single
// query of the same state through `route`, with the query-level gravity and f_tip unless the
// entry has its own f_tip: equal to 1e-13 of max(1, |single|).
void ExpectBatchEqualsSingles(httplib::Client& c, const std::string& route, const json& states, const json& batch,
                              const std::string& key, const json& gravity, const json& f_tip) {
  ASSERT_EQ(batch["results"].size(), states.size());
  for (std::size_t k = 0; k < states.size(); ++k) {
    json single = states[k];
    single["robot"] = "panda";
    single["gravity"] = gravity;
    if (!single.contains("f_tip")) single["f_tip"] = f_tip;
    auto r = c.Post(route, single.dump(), "application/json");
    ASSERT_TRUE(r && r->status == 200) << k;
    const json one = json::parse(r->body)[key];
    const json& got = batch["results"][k][key];
    ASSERT_EQ(one.size(), 9u) << k;  // the Panda's 9 joints
    ASSERT_EQ(got.size(), 9u) << k;
    double size = 1;
    for (const json& x : one) size = std::max(size, std::abs(x.get<double>()));
    for (std::size_t i = 0; i < one.size(); ++i)
      ASSERT_NEAR(got[i].get<double>(), one[i].get<double>(), 1e-13 * size) << key << " state " << k << " joint " << i;
  }
}

// The batch runs through InverseDynamicsBatch (states in SIMD lanes, vector sin/cos), the single
// query through the single-state recursion: the same torques to 1e-13 of their size, in order,
// for entries with and without their own f_tip, under a query-level f_tip and gravity.
TEST_F(Dynamics, BatchOf1000EqualsSingleQueries) {
  constexpr int kStates = 1000;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-2, 2);
  auto random = [&](int n, double scale) {
    json v = json::array();
    for (int i = 0; i < n; ++i) v.push_back(scale * U(rng));
    return v;
  };
  const json gravity = {0.5, -1.0, -9.81}, f_tip = {0.1, -0.2, 0.3, 1.5, -2.5, 3.5};
  json states = json::array();
  for (int k = 0; k < kStates; ++k) {
    json s = {{"q", random(9, 1)}, {"qd", random(9, 1)}, {"qdd", random(9, 2.5)}};
    if (k % 7 == 3) s["f_tip"] = random(6, 5);
    states.push_back(s);
  }
  const json batch = Post("/inverse-dynamics",
                          {{"robot", "panda"}, {"gravity", gravity}, {"f_tip", f_tip}, {"states", states}});
  ASSERT_EQ(batch["results"].size(), static_cast<std::size_t>(kStates));
  auto c = server_->Client();
  ExpectBatchEqualsSingles(c, "/inverse-dynamics", states, batch, "tau", gravity, f_tip);
}

// /mass-matrix and /forward-dynamics batches run through MassMatrixBatch and
// ForwardDynamicsBatch (states in SIMD lanes), single queries through MassMatrix and the
// single-state ABA: the same answers, in order, to 1e-13 of their size (M), and to 1e-13 of
// max(1, |qdd|) for forward dynamics, with entries with and without their own f_tip.
TEST_F(Dynamics, MassMatrixAndForwardDynamicsBatchesEqualSingleQueries) {
  constexpr int kStates = 300;
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> U(-2, 2);
  auto random = [&](int n, double scale) {
    json v = json::array();
    for (int i = 0; i < n; ++i) v.push_back(scale * U(rng));
    return v;
  };
  const json gravity = {0.5, -1.0, -9.81}, f_tip = {0.1, -0.2, 0.3, 1.5, -2.5, 3.5};
  json mm_states = json::array(), fd_states = json::array();
  for (int k = 0; k < kStates; ++k) {
    mm_states.push_back({{"q", random(9, 1)}});
    json s = {{"q", random(9, 1)}, {"qd", random(9, 1)}, {"tau", random(9, 5)}};
    if (k % 7 == 3) s["f_tip"] = random(6, 5);
    fd_states.push_back(s);
  }
  const json mm = Post("/mass-matrix", {{"robot", "panda"}, {"states", mm_states}});
  const json fd = Post("/forward-dynamics", {{"robot", "panda"}, {"gravity", gravity}, {"f_tip", f_tip}, {"states", fd_states}});
  ASSERT_EQ(mm["results"].size(), static_cast<std::size_t>(kStates));
  ASSERT_EQ(fd["results"].size(), static_cast<std::size_t>(kStates));
  auto c = server_->Client();
  for (int k = 0; k < kStates; ++k) {
    json single = mm_states[k];
    single["robot"] = "panda";
    auto r = c.Post("/mass-matrix", single.dump(), "application/json");
    ASSERT_TRUE(r && r->status == 200) << k;
    const json one = json::parse(r->body)["mass_matrix"];
    const json& got = mm["results"][k]["mass_matrix"];
    ASSERT_EQ(got.size(), 9u) << k;
    double size = 0;
    for (const json& row : one)
      for (const json& x : row) size = std::max(size, std::abs(x.get<double>()));
    for (int i = 0; i < 9; ++i) {
      ASSERT_EQ(got[i].size(), 9u);
      for (int j = 0; j < 9; ++j)
        ASSERT_NEAR(got[i][j].get<double>(), one[i][j].get<double>(), 1e-13 * size) << "M state " << k << " " << i << "," << j;
    }
  }
  ExpectBatchEqualsSingles(c, "/forward-dynamics", fd_states, fd, "qdd", gravity, f_tip);
}

// A batch reads every entry before computing: a bad field, or an entry whose torque overflows,
// still answers that entry's pointer.
TEST_F(Dynamics, BatchErrorsNameTheEntry) {
  json states = json::array();
  for (int k = 0; k < 10; ++k) states.push_back({{"q", {0.1 * k, 0.2}}, {"qd", {0, 0}}, {"qdd", {1, 1}}});
  json bad = states;
  bad[6]["qd"] = {0, "x"};
  json r = Post("/inverse-dynamics", {{"robot", "planar2r"}, {"states", bad}}, 400);
  EXPECT_EQ(r["pointer"], "/states/6/qd/1") << r.dump();
  json huge = states;
  huge[4]["qdd"] = {1e308, 1e308};
  r = Post("/inverse-dynamics", {{"robot", "planar2r"}, {"states", huge}}, 422);
  EXPECT_EQ(r["pointer"], "/states/4") << r.dump();
}

TEST_F(Dynamics, ExplainGivesTheTermsOfTheRecursion) {
  const json r = Post("/inverse-dynamics", {{"robot", "planar2r"},
                                            {"q", {0.3, -0.4}},
                                            {"qd", {0.5, 1.0}},
                                            {"qdd", {-0.2, 0.7}},
                                            {"explain", true}});
  ASSERT_EQ(r["links"].size(), 2u);
  for (int i = 0; i < 2; ++i) {
    const json& l = r["links"][i];
    // tau_i = F_i^T A_i, and V_i = [Ad] V_{i-1} + A_i qd_i (the book's recursion, term by term).
    EXPECT_NEAR(l["tau"].get<double>(), r["tau"][i].get<double>(), 1e-12);
    for (int k = 0; k < 6; ++k)
      EXPECT_NEAR(l["V"][k].get<double>(),
                  l["twist_from_parent"][k].get<double>() + l["twist_added"][k].get<double>(), 1e-12);
  }
  EXPECT_EQ(r["links"][0]["joint"], "shoulder");
}

TEST_F(Dynamics, EndpointsAgree) {
  const json q = {0.4, -1.1}, qd = {0.7, -0.3}, qdd = {1.5, -0.5};
  const json id = Post("/inverse-dynamics", {{"robot", "planar2r"}, {"q", q}, {"qd", qd}, {"qdd", qdd}});
  const json mm = Post("/mass-matrix", {{"robot", "planar2r"}, {"q", q}});
  const json bias = Post("/bias-forces", {{"robot", "planar2r"}, {"q", q}, {"qd", qd}});
  const json fd = Post("/forward-dynamics", {{"robot", "planar2r"}, {"q", q}, {"qd", qd}, {"tau", id["tau"]}});
  ASSERT_EQ(mm["mass_matrix"].size(), 2u);
  for (int i = 0; i < 2; ++i) {
    // tau = M qdd + c + g  (8.1)
    double sum = bias["c"][i].get<double>() + bias["g"][i].get<double>() + bias["jt_f"][i].get<double>();
    for (int j = 0; j < 2; ++j) sum += mm["mass_matrix"][i][j].get<double>() * qdd[j].get<double>();
    EXPECT_NEAR(sum, id["tau"][i].get<double>(), 1e-9 * (1 + std::abs(sum)));
    // FD(ID(qdd)) = qdd
    EXPECT_NEAR(fd["qdd"][i].get<double>(), qdd[i].get<double>(), 1e-9);
    EXPECT_NEAR(mm["mass_matrix"][i][1 - i].get<double>(), mm["mass_matrix"][1 - i][i].get<double>(), 1e-12);
  }
}

TEST_F(Dynamics, ForwardKinematicsAndJacobianOfThe2R) {
  const double t1 = 0.3, t2 = 0.9;
  const json fk = Post("/forward-kinematics", {{"robot", "planar2r"}, {"q", {t1, t2}}});
  EXPECT_EQ(fk["frame"], "tool");
  EXPECT_NEAR(fk["transform"][0][3].get<double>(), kL1 * std::cos(t1) + kL2 * std::cos(t1 + t2), 1e-9);
  EXPECT_NEAR(fk["transform"][1][3].get<double>(), kL1 * std::sin(t1) + kL2 * std::sin(t1 + t2), 1e-9);
  EXPECT_EQ(fk["transform"][3], json({0, 0, 0, 1}));
  const json js = Post("/jacobian", {{"robot", "planar2r"}, {"q", {t1, t2}}, {"kind", "space"}});
  ASSERT_EQ(js["jacobian"].size(), 6u);
  // Space Jacobian of a planar 2R (angular rows first): omega_z = 1 for both joints,
  // joint 2's linear part = -omega x q2 with q2 = (L1 c1, L1 s1, 0): (L1 s1, -L1 c1, 0).
  EXPECT_NEAR(js["jacobian"][2][0].get<double>(), 1, 1e-12);
  EXPECT_NEAR(js["jacobian"][2][1].get<double>(), 1, 1e-12);
  EXPECT_NEAR(js["jacobian"][3][1].get<double>(), kL1 * std::sin(t1), 1e-9);
  EXPECT_NEAR(js["jacobian"][4][1].get<double>(), -kL1 * std::cos(t1), 1e-9);
}

TEST_F(Dynamics, InverseKinematicsReachesAPoseFromForwardKinematics) {
  const json fk = Post("/forward-kinematics", {{"robot", "planar2r"}, {"q", {0.5, 0.8}}});
  const json ik = Post("/inverse-kinematics",
                       {{"robot", "planar2r"}, {"target", fk["transform"]}, {"q0", {0.3, 0.5}}});
  EXPECT_TRUE(ik["success"].get<bool>()) << ik.dump();
  EXPECT_NEAR(ik["q"][0].get<double>(), 0.5, 1e-5);
  EXPECT_NEAR(ik["q"][1].get<double>(), 0.8, 1e-5);
}

// The planar 2R with its shoulder changed: `type` (revolute | continuous) and its limits.
json Planar2RWithShoulder(const std::string& type, const std::string& limits) {
  std::string urdf = Planar2R("shoulder_" + type);
  const std::string joint = "<joint name=\"shoulder\" type=\"revolute\">";
  urdf.replace(urdf.find(joint), joint.size(), "<joint name=\"shoulder\" type=\"" + type + "\">");
  const std::string range = "lower=\"-3\" upper=\"3\"";
  urdf.replace(urdf.find(range), range.size(), limits);
  return {{"urdf", urdf}};
}

// IK answers are taken whole turns into the joint ranges: a seed two turns away still gives the
// angles inside the limits (the same pose).
TEST_F(Dynamics, InverseKinematicsWrapsIntoTheJointRange) {
  const double kTwoPi = 2 * M_PI;
  const json fk = Post("/forward-kinematics", {{"robot", "planar2r"}, {"q", {0.5, 0.8}}});
  const json ik = Post("/inverse-kinematics", {{"robot", "planar2r"},
                                               {"target", fk["transform"]},
                                               {"q0", {0.6 + kTwoPi, 0.7 - kTwoPi}}});
  EXPECT_TRUE(ik["success"].get<bool>()) << ik.dump();
  EXPECT_FALSE(ik.contains("reason"));
  EXPECT_NEAR(ik["q"][0].get<double>(), 0.5, 1e-6);  // not 0.5 + 2 pi
  EXPECT_NEAR(ik["q"][1].get<double>(), 0.8, 1e-6);  // not 0.8 - 2 pi
}

// A continuous shoulder: its angle in (-pi, pi], whatever the seed.
TEST_F(Dynamics, InverseKinematicsWrapsContinuousJointsIntoMinusPiPi) {
  const json robot = Planar2RWithShoulder("continuous", "");
  const json fk = Post("/forward-kinematics", {{"robot", robot}, {"q", {3.3, 0.8}}});
  const json ik = Post("/inverse-kinematics", {{"robot", robot}, {"target", fk["transform"]}, {"q0", {3.2, 0.7}}});
  EXPECT_TRUE(ik["success"].get<bool>()) << ik.dump();
  EXPECT_NEAR(ik["q"][0].get<double>(), 3.3 - 2 * M_PI, 1e-6);
  EXPECT_NEAR(ik["q"][1].get<double>(), 0.8, 1e-6);
}

// A shoulder range of [-6.5, 6.5] rad holds two representatives of 1 rad (1 and 1 - 2 pi):
// the answer is the one nearest the seed, from seeds on either side, each outside the range.
TEST_F(Dynamics, InverseKinematicsTakesTheRepresentativeNearestTheSeedInAWideRange) {
  const json robot = Planar2RWithShoulder("revolute", "lower=\"-6.5\" upper=\"6.5\"");
  const json fk = Post("/forward-kinematics", {{"robot", robot}, {"q", {1.0, 0.8}}});
  const json up = Post("/inverse-kinematics",
                       {{"robot", robot}, {"target", fk["transform"]}, {"q0", {0.9 + 2 * M_PI, 0.7}}});
  EXPECT_TRUE(up["success"].get<bool>()) << up.dump();
  EXPECT_NEAR(up["q"][0].get<double>(), 1.0, 1e-6);
  const json down = Post("/inverse-kinematics",
                         {{"robot", robot}, {"target", fk["transform"]}, {"q0", {-11.4, 0.7}}});
  EXPECT_TRUE(down["success"].get<bool>()) << down.dump();
  EXPECT_NEAR(down["q"][0].get<double>(), 1.0 - 2 * M_PI, 1e-6);
}

// The pose needs the elbow at 3.1 rad: outside [-3, 3], and so is 3.1 - 2 pi: success false,
// and the reason names the joint.
TEST_F(Dynamics, InverseKinematicsOutsideTheLimitsIsNoSuccess) {
  const json fk = Post("/forward-kinematics", {{"robot", "planar2r"}, {"q", {0.2, 3.1}}});
  const json ik = Post("/inverse-kinematics", {{"robot", "planar2r"}, {"target", fk["transform"]}, {"q0", {0.2, 3.05}}});
  EXPECT_FALSE(ik["success"].get<bool>()) << ik.dump();
  EXPECT_LT(ik["error_v"].get<double>(), 1e-6);  // the pose itself is reached
  const std::string reason = ik["reason"];
  EXPECT_NE(reason.find("'elbow'"), std::string::npos) << reason;
  EXPECT_NE(reason.find("limits"), std::string::npos) << reason;
  EXPECT_EQ(reason.find("'shoulder'"), std::string::npos) << reason;
  // In a batch, each entry answers for itself.
  const json batch = Post("/inverse-kinematics",
                          {{"robot", "planar2r"},
                           {"states", {{{"target", fk["transform"]}, {"q0", {0.2, 3.05}}},
                                       {{"target", Post("/forward-kinematics", {{"robot", "planar2r"}, {"q", {0.2, 1}}})["transform"]},
                                        {"q0", {0.2, 1.1}}}}}});
  EXPECT_FALSE(batch["results"][0]["success"].get<bool>());
  EXPECT_TRUE(batch["results"][1]["success"].get<bool>());
  EXPECT_FALSE(batch["results"][1].contains("reason"));
}

// A prismatic joint is never wrapped: 2 pi + 0.05 m stays, outside [0, 0.1] m (wrapped it would
// be 0.05 m, inside).
TEST_F(Dynamics, InverseKinematicsNeverWrapsPrismaticJoints) {
  const std::string urdf =
      "<robot name=\"slider\"><link name=\"base\"/><link name=\"carriage\"><inertial><mass value=\"1\"/>"
      "<inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>"
      "<joint name=\"rail\" type=\"prismatic\"><parent link=\"base\"/><child link=\"carriage\"/>"
      "<axis xyz=\"1 0 0\"/><limit lower=\"0\" upper=\"0.1\" effort=\"10\" velocity=\"1\"/></joint></robot>";
  const double x = 2 * M_PI + 0.05;
  const json target = {{1, 0, 0, x}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  const json ik = Post("/inverse-kinematics", {{"robot", {{"urdf", urdf}}}, {"target", target}, {"q0", {0.05}}});
  EXPECT_FALSE(ik["success"].get<bool>()) << ik.dump();
  EXPECT_NEAR(ik["q"][0].get<double>(), x, 1e-9);
  EXPECT_NE(ik["reason"].get<std::string>().find("'rail'"), std::string::npos) << ik.dump();
}

// Not converged: success false, and the reason gives the error left.
TEST_F(Dynamics, InverseKinematicsNotConvergedSaysWhy) {
  const json target = {{1, 0, 0, 5.0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};  // beyond the 1.2 m reach
  const json ik = Post("/inverse-kinematics", {{"robot", "planar2r"}, {"target", target}, {"max_iterations", 5}});
  EXPECT_FALSE(ik["success"].get<bool>()) << ik.dump();
  EXPECT_NE(ik["reason"].get<std::string>().find("error_v"), std::string::npos) << ik.dump();
}

TEST_F(Dynamics, InlineRobotGivesTheSameAnswerAsTheNamedOne) {
  const json body = {{"q", {0.1, 0.2}}, {"qd", {0.3, 0.4}}, {"qdd", {0.5, 0.6}}};
  json named = body, inl = body;
  named["robot"] = "planar2r";
  inl["robot"] = {{"urdf", Planar2R()}};
  EXPECT_EQ(Post("/inverse-dynamics", named)["tau"], Post("/inverse-dynamics", inl)["tau"]);
}

// "method": the seed's n inverse-dynamics calls agree with CRBA / ABA to 1e-10 (Panda, 9 joints).
TEST_F(Dynamics, MethodsAgree) {
  const std::vector<double> q = {0.3, -0.7, 0.2, -2.0, 0.4, 1.3, -0.5, 0.01, 0.03};
  const std::vector<double> qd = {0.5, -0.2, 0.9, 0.1, -0.7, 0.3, 0.6, 0.02, -0.01};
  const std::vector<double> tau = {1, -2, 3, -4, 0.5, -0.6, 0.7, 5, -5};
  json m = {{"robot", "panda"}, {"q", q}};
  const json crba = Post("/mass-matrix", m);
  m["method"] = "newton_euler";
  const json ne = Post("/mass-matrix", m);
  for (std::size_t i = 0; i < 9; ++i)
    for (std::size_t j = 0; j < 9; ++j) {
      const double a = crba["mass_matrix"][i][j], b = ne["mass_matrix"][i][j];
      EXPECT_NEAR(a, b, 1e-10 * (1 + std::abs(a)));
    }
  json f = {{"robot", "panda"}, {"q", q}, {"qd", qd}, {"tau", tau}, {"f_tip", {0.1, 0.2, 0.3, 1, 2, 3}}};
  const json aba = Post("/forward-dynamics", f);
  f["method"] = "newton_euler";
  const json nf = Post("/forward-dynamics", f);
  for (std::size_t i = 0; i < 9; ++i) {
    const double a = aba["qdd"][i], b = nf["qdd"][i];
    EXPECT_NEAR(a, b, 1e-10 * (1 + std::abs(a)));
  }
  f["method"] = "crba";
  EXPECT_EQ(Post("/forward-dynamics", f, 400)["pointer"], "/method");
  m["method"] = "aba";
  EXPECT_EQ(Post("/mass-matrix", m, 400)["pointer"], "/method");
}

Eigen::VectorXd Vec(const json& a) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(a.size()));
  for (std::size_t i = 0; i < a.size(); ++i) v[static_cast<Eigen::Index>(i)] = a[i].get<double>();
  return v;
}
Eigen::MatrixXd Mat(const json& rows) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows[0].size()));
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t c = 0; c < rows[r].size(); ++c) m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c].get<double>();
  return m;
}
json Arr(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

void ExpectClose(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const char* what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  EXPECT_LE((a - b).cwiseAbs().maxCoeff(), 1e-9 * (1 + b.cwiseAbs().maxCoeff())) << what << "\n" << a << "\n\n" << b;
}

// The mimic robot through HTTP (q over its 2 independent joints) against the mimic-free
// robot (3 joints) with q_full = G q + o and G = [1 0; 0 1; 0 -0.7] applied here by hand.
TEST_F(Dynamics, MimicRobotIsTheFreeRobotProjectedByG) {
  const json mimic = {{"urdf", ThreeJointArm(true)}}, free = {{"urdf", ThreeJointArm(false)}};
  Eigen::MatrixXd G(3, 2);
  G << 1, 0, 0, 1, 0, -0.7;
  const Eigen::Vector3d o(0, 0, 0.3);
  const Eigen::Vector2d q(0.4, -0.9), qd(0.7, 1.3), qdd(-0.5, 2.1);
  const Eigen::VectorXd qf = G * q + o, qdf = G * qd, qddf = G * qdd;
  const json id = Post("/inverse-dynamics", {{"robot", mimic}, {"q", Arr(q)}, {"qd", Arr(qd)}, {"qdd", Arr(qdd)}});
  const json idf = Post("/inverse-dynamics", {{"robot", free}, {"q", Arr(qf)}, {"qd", Arr(qdf)}, {"qdd", Arr(qddf)}});
  ExpectClose(Vec(id["tau"]), G.transpose() * Vec(idf["tau"]), "tau = G^T tau_full");
  const json mm = Post("/mass-matrix", {{"robot", mimic}, {"q", Arr(q)}});
  const json mmf = Post("/mass-matrix", {{"robot", free}, {"q", Arr(qf)}});
  ExpectClose(Mat(mm["mass_matrix"]), G.transpose() * Mat(mmf["mass_matrix"]) * G, "M = G^T M_full G");
  const json bias = Post("/bias-forces", {{"robot", mimic}, {"q", Arr(q)}, {"qd", Arr(qd)}});
  const json biasf = Post("/bias-forces", {{"robot", free}, {"q", Arr(qf)}, {"qd", Arr(qdf)}});
  for (const char* k : {"c", "g", "jt_f"}) ExpectClose(Vec(bias[k]), G.transpose() * Vec(biasf[k]), k);
  const json fd = Post("/forward-dynamics", {{"robot", mimic}, {"q", Arr(q)}, {"qd", Arr(qd)}, {"tau", id["tau"]}});
  ExpectClose(Vec(fd["qdd"]), qdd, "FD(ID(qdd)) = qdd");
  for (const char* kind : {"space", "body"}) {
    const json j = Post("/jacobian", {{"robot", mimic}, {"q", Arr(q)}, {"kind", kind}});
    const json jf = Post("/jacobian", {{"robot", free}, {"q", Arr(qf)}, {"kind", kind}});
    ExpectClose(Mat(j["jacobian"]), Mat(jf["jacobian"]) * G, kind);
  }
  for (const char* frame : {"tool", "lc", "lb"}) {
    const json fk = Post("/forward-kinematics", {{"robot", mimic}, {"q", Arr(q)}, {"frame", frame}});
    const json fkf = Post("/forward-kinematics", {{"robot", free}, {"q", Arr(qf)}, {"frame", frame}});
    ExpectClose(Mat(fk["transform"]), Mat(fkf["transform"]), frame);
  }
  // Vectors over the full tree are refused: the coordinates are the independent joints.
  Post("/mass-matrix", {{"robot", mimic}, {"q", Arr(qf)}}, 400);
  Post("/inverse-dynamics", {{"robot", mimic}, {"q", Arr(q)}, {"qd", Arr(qd)}, {"qdd", Arr(qdd)}, {"explain", true}},
       400);
}

// Inverse kinematics of the mimic robot over its 2 independent joints (Newton with J_full G):
// the pose of its tool at q* is reached again from a nearby guess, and the mimic-free robot at
// q_full = G q + o of the answer (G applied here) has that pose.
TEST_F(Dynamics, MimicRobotInverseKinematicsWorksOverTheIndependentJoints) {
  const json mimic = {{"urdf", ThreeJointArm(true)}}, free = {{"urdf", ThreeJointArm(false)}};
  Eigen::MatrixXd G(3, 2);
  G << 1, 0, 0, 1, 0, -0.7;
  const Eigen::Vector3d o(0, 0, 0.3);
  const json fk = Post("/forward-kinematics", {{"robot", mimic}, {"q", {0.4, -0.9}}, {"frame", "tool"}});
  for (const char* kind : {"body", "space"}) {
    const json ik = Post("/inverse-kinematics", {{"robot", mimic}, {"target", fk["transform"]}, {"q0", {0.3, -0.7}},
                                                 {"frame", "tool"}, {"kind", kind}, {"eomg", 1e-9}, {"ev", 1e-9}});
    ASSERT_TRUE(ik["success"].get<bool>()) << ik.dump();
    ASSERT_EQ(ik["q"].size(), 2u);
    const Eigen::VectorXd q = Vec(ik["q"]);
    EXPECT_LT((q - Eigen::Vector2d(0.4, -0.9)).norm(), 1e-8) << kind;
    const json fkf = Post("/forward-kinematics", {{"robot", free}, {"q", Arr(G * q + o)}, {"frame", "tool"}});
    ExpectClose(Mat(fkf["transform"]), Mat(fk["transform"]), kind);
  }
  // a guess over the full tree is refused naming q0
  EXPECT_EQ(Post("/inverse-kinematics", {{"robot", mimic}, {"target", fk["transform"]}, {"q0", {0.3, -0.7, 0.8}}}, 400)["pointer"],
            "/q0");
}

// The data plane's wire forms give the same numbers as JSON: a batch sent as CBOR with RFC
// 8746 typed arrays (tag 86) is answered with typed arrays holding the very doubles of the JSON
// answer (which round-trips exactly), and a gzip-coded JSON body (httplib's client compresses
// it: an independent encoder) is the same request as the plain one.
json RandomPandaStates(int count, unsigned seed, bool typed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-2, 2);
  json states = json::array();
  for (int k = 0; k < count; ++k) {
    json s = json::object();
    for (const char* key : {"q", "qd", "qdd"}) {
      std::vector<double> v(9);
      for (double& x : v) x = U(rng);
      if (!typed) {
        s[key] = v;
        continue;
      }
      std::vector<std::uint8_t> b(72);
      for (int i = 0; i < 9; ++i) {
        std::uint64_t bits;
        std::memcpy(&bits, &v[static_cast<std::size_t>(i)], 8);
        for (int j = 0; j < 8; ++j) b[static_cast<std::size_t>(8 * i + j)] = static_cast<std::uint8_t>(bits >> (8 * j));
      }
      s[key] = json::binary(b, 86);  // nlohmann writes subtype 86 as CBOR tag 86
    }
    states.push_back(s);
  }
  return states;
}

TEST_F(Dynamics, TypedArrayBatchAnswersTheSameDoublesAsJson) {
  const json plain = {{"robot", "panda"}, {"states", RandomPandaStates(300, 11, false)}};
  const json typed = {{"robot", "panda"}, {"states", RandomPandaStates(300, 11, true)}};
  const json as_json = Post("/inverse-dynamics", plain);
  auto c = server_->Client();
  const std::vector<std::uint8_t> body = json::to_cbor(typed);
  auto r = c.Post("/inverse-dynamics", {{"Accept", "application/cbor"}}, std::string(body.begin(), body.end()),
                  "application/cbor");
  ASSERT_TRUE(r && r->status == 200) << (r ? r->body : "");
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/cbor");
  const json got = json::from_cbor(r->body, true, true, json::cbor_tag_handler_t::store);
  ASSERT_EQ(got["results"].size(), 300u);
  for (std::size_t k = 0; k < 300; ++k) {
    const json& tau = got["results"][k]["tau"];
    ASSERT_TRUE(tau.is_binary() && tau.get_binary().subtype() == 86 && tau.get_binary().size() == 72) << k;
    for (std::size_t i = 0; i < 9; ++i) {
      std::uint64_t bits = 0;
      for (int j = 7; j >= 0; --j) bits = bits << 8 | tau.get_binary()[8 * i + static_cast<std::size_t>(j)];
      double d;
      std::memcpy(&d, &bits, 8);
      ASSERT_EQ(d, as_json["results"][k]["tau"][i].get<double>()) << "state " << k << " joint " << i;
    }
  }
  // A typed array one byte short of its length: 400 naming the field.
  std::string cut(body.begin(), body.end());
  cut.resize(cut.size() - 1);
  r = c.Post("/inverse-dynamics", cut, "application/cbor");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_EQ(json::parse(r->body)["pointer"], "/states/299/qdd") << r->body;
}

TEST_F(Dynamics, GzipBodiesAreInflatedUpToTheBodyLimit) {
  const json batch = {{"robot", "panda"}, {"states", RandomPandaStates(200, 5, false)}};
  const json plain = Post("/inverse-dynamics", batch);
  auto c = server_->Client();
  c.set_compress(true);  // httplib gzips the body and says Content-Encoding: gzip
  auto r = c.Post("/inverse-dynamics", batch.dump(), "application/json");
  ASSERT_TRUE(r && r->status == 200) << (r ? r->body : "");
  EXPECT_EQ(json::parse(r->body), plain);

  Limits small;
  small.max_body_bytes = 1 << 20;
  TestServer s(TestRobotsDir(), TempDir("data-gzip"), small);
  auto sc = s.Client();
  // 8 MB of spaces in ~8 KB: refused once 1 MB has been inflated, not after 8 MB.
  const std::string bomb = Gzip("{\"robot\":\"panda\"" + std::string(8u << 20, ' ') + "}", 9);
  ASSERT_LT(bomb.size(), 64u << 10);
  r = sc.Post("/inverse-dynamics", {{"Content-Encoding", "gzip"}}, bomb, "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 413) << r->body;
  EXPECT_EQ(json::parse(r->body)["limit"]["name"], "max-body-bytes");
  // A truncated stream (the first half of a small one) is a 400.
  const std::string small_gz = Gzip(batch.dump());
  r = sc.Post("/inverse-dynamics", {{"Content-Encoding", "gzip"}}, small_gz.substr(0, small_gz.size() / 2),
              "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400) << r->body;
  EXPECT_NE(json::parse(r->body)["detail"].get<std::string>().find("truncated"), std::string::npos);
  r = sc.Post("/inverse-dynamics", {{"Content-Encoding", "br"}}, "{}", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 415) << r->body;
}

}  // namespace
}  // namespace chaindyn::api::test
