// The bundled robots (robots/): each loads with every mesh resolved, has the documented DOF,
// joint names, limits and tip frame, and a symmetric positive definite mass matrix; the 2R arm
// and the book's 3-link chain match hand computations and the book's worked example.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>

#include "core/coupled_dynamics.hpp"
#include "core/energy.hpp"
#include "core/mass_matrix.hpp"
#include "tests/core/test_robots.hpp"
#include "tests/urdf/urdf_test_util.hpp"

namespace chaindyn::test {
namespace {

struct Expected {
  std::string name;
  int dof;
  std::vector<std::string> joints;
  std::string tip;
};

const std::vector<Expected>& Bundled() {
  static const std::vector<Expected> list = {
      {"planar_2r", 2, {"joint1", "joint2"}, "tip"},
      {"mr_example", 3, {"joint1", "joint2", "joint3"}, "tip"},
      {"ur5", 6, {"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"}, "tool0"},
      {"panda", 9, {"panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4", "panda_joint5", "panda_joint6",
                    "panda_joint7", "panda_finger_joint1", "panda_finger_joint2"}, "panda_hand_tcp"},
      {"iiwa14", 7, {"iiwa_joint_1", "iiwa_joint_2", "iiwa_joint_3", "iiwa_joint_4", "iiwa_joint_5", "iiwa_joint_6", "iiwa_joint_7"}, "iiwa_link_ee"},
      {"scara", 4, {"shoulder", "elbow", "quill", "wrist"}, "tool0"},
      // the full tree's joints (Model::joints): the 7 arm joints, finger_joint and its 5 mimics
      {"gen3_robotiq_2f_85", 13, {"joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6", "joint_7",
                                  "finger_joint", "left_inner_finger_joint", "left_inner_knuckle_joint",
                                  "right_outer_knuckle_joint", "right_inner_finger_joint", "right_inner_knuckle_joint"},
       "left_inner_finger_pad"},
  };
  return list;
}

class BundledRobot : public ::testing::TestWithParam<Expected> {};

TEST_P(BundledRobot, LoadsWithDocumentedJointsAndTip) {
  const Expected& e = GetParam();
  const urdf::Robot r = LoadBundled(e.name);
  EXPECT_EQ(r.model.name, e.name);
  ASSERT_EQ(r.model.dof(), e.dof);
  for (int i = 0; i < e.dof; ++i) EXPECT_EQ(r.model.joints[i].name, e.joints[i]) << i;
  EXPECT_EQ(r.model.frames[r.model.tip_frame].name, e.tip);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
  EXPECT_FALSE(r.mass_matrix_singular);
  // Every URDF link is a frame; every mesh visual resolved to an existing file.
  const auto doc = r.urdf;
  size_t links = 0;
  for (size_t p = doc.find("<link name=\""); p != std::string::npos; p = doc.find("<link name=\"", p + 1)) {
    const size_t b = p + 12, q = doc.find('"', b);
    EXPECT_GE(r.model.FindFrame(doc.substr(b, q - b)), 0) << doc.substr(b, q - b);
    ++links;
  }
  EXPECT_EQ(r.model.frames.size(), links);
  EXPECT_FALSE(r.meshes.empty());
  for (const auto& v : r.visuals) {
    EXPECT_GE(v.frame, 0);
    EXPECT_EQ(r.model.frames[v.frame].name, v.link);
    if (v.type == urdf::GeometryType::kMesh) {
      EXPECT_TRUE(std::filesystem::is_regular_file(v.mesh_path)) << v.mesh_uri;
    }
  }
}

TEST_P(BundledRobot, MassMatrixSymmetricPositiveDefiniteAtRandomStates) {
  const urdf::Robot r = LoadBundled(GetParam().name);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const VectorXd q = RandomQ(r.model, rng);
    const MatrixXd M = MassMatrixById(r.model, q);
    EXPECT_LT((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-12 * M.cwiseAbs().maxCoeff());
    const Eigen::SelfAdjointEigenSolver<MatrixXd> es(M);
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.0) << "q = " << q.transpose();
    EXPECT_EQ(Eigen::LLT<MatrixXd>(M).info(), Eigen::Success);
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, BundledRobot, ::testing::ValuesIn(Bundled()),
                         [](const auto& info) { return info.param.name; });

TEST(BundledRobots, DocumentedLimits) {
  const urdf::Robot panda = LoadBundled("panda");
  const auto& j4 = panda.model.joints[3].limits;
  EXPECT_DOUBLE_EQ(j4.lower, -3.0718);
  EXPECT_DOUBLE_EQ(j4.upper, -0.0698);
  EXPECT_DOUBLE_EQ(j4.effort, 87);
  EXPECT_DOUBLE_EQ(j4.velocity, 2.175);
  const auto& f2 = panda.model.joints[8];
  EXPECT_EQ(f2.type, JointType::kPrismatic);
  EXPECT_DOUBLE_EQ(f2.limits.upper, 0.04);
  EXPECT_DOUBLE_EQ(f2.damping, 0.3);
  // the right finger opens along -y of the hand
  Vector6d A;
  A << 0, 0, 0, 0, -1, 0;
  EXPECT_LT((f2.A - A).norm(), 1e-15);

  const urdf::Robot iiwa = LoadBundled("iiwa14");
  EXPECT_NEAR(iiwa.model.joints[0].limits.upper, 170 * M_PI / 180, 1e-6);
  EXPECT_NEAR(iiwa.model.joints[6].limits.upper, 175 * M_PI / 180, 1e-6);
  EXPECT_NEAR(iiwa.model.joints[3].limits.velocity, 75 * M_PI / 180, 1e-6);
  EXPECT_DOUBLE_EQ(iiwa.model.joints[0].limits.effort, 320);
  EXPECT_DOUBLE_EQ(iiwa.model.joints[6].limits.effort, 40);
  EXPECT_DOUBLE_EQ(iiwa.model.joints[2].damping, 0.5);

  const urdf::Robot scara = LoadBundled("scara");
  EXPECT_EQ(scara.model.joints[2].type, JointType::kPrismatic);
  EXPECT_DOUBLE_EQ(scara.model.joints[2].limits.lower, 0);
  EXPECT_DOUBLE_EQ(scara.model.joints[2].limits.upper, 0.15);
  EXPECT_DOUBLE_EQ(scara.model.joints[2].friction, 2.0);
  EXPECT_DOUBLE_EQ(scara.model.joints[0].damping, 0.2);

  const urdf::Robot mr = LoadBundled("mr_example");
  for (const auto& j : mr.model.joints) {
    EXPECT_EQ(j.type, JointType::kContinuous);
    EXPECT_TRUE(std::isinf(j.limits.lower) && std::isinf(j.limits.upper));
  }
}

TEST(BundledRobots, MeshFormatsCovered) {
  std::set<std::string> ext;
  for (const auto& e : Bundled())
    for (const auto& m : LoadBundled(e.name).meshes) {
      std::string x = m.extension().string();  // the Gen3's vendor meshes are ".STL"
      for (char& c : x) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      ext.insert(x);
    }
  EXPECT_EQ(ext, (std::set<std::string>{".dae", ".obj", ".stl"}));
}

// ---- planar_2r against the closed forms of Modern Robotics 8.1.1 ------------------------------
// q measured from the +x axis towards +z (joint axes -y), gravity g = 9.81 along -z, point
// masses m1 at L1 and m2 at the end of link 2:
//   g1 = g (m1 L1 c1 + m2 (L1 c1 + L2 c12)),  g2 = g m2 L2 c12
//   M11 = m1 L1^2 + m2 (L1^2 + 2 L1 L2 c2 + L2^2), M12 = m2 (L1 L2 c2 + L2^2), M22 = m2 L2^2
TEST(BundledRobots, Planar2RGravityAndMassMatrixClosedForm) {
  const urdf::Robot r = LoadBundled("planar_2r");
  const double L1 = 0.5, L2 = 0.4, m1 = 1.5, m2 = 1.0, g = 9.81;
  const Loads loads = Loads::Of(r.model);
  // zero pose: both links horizontal
  const VectorXd tau0 = Tau(r.model, VectorXd::Zero(2), VectorXd::Zero(2), VectorXd::Zero(2), loads);
  EXPECT_NEAR(tau0[0], g * (m1 * L1 + m2 * (L1 + L2)), 1e-12);
  EXPECT_NEAR(tau0[1], g * m2 * L2, 1e-12);
  std::mt19937 rng(3);
  for (int trial = 0; trial < 10; ++trial) {
    const VectorXd q = RandomQ(r.model, rng);
    const double c1 = std::cos(q[0]), c2 = std::cos(q[1]), c12 = std::cos(q[0] + q[1]);
    const VectorXd tau = Tau(r.model, q, VectorXd::Zero(2), VectorXd::Zero(2), loads);
    EXPECT_NEAR(tau[0], g * (m1 * L1 * c1 + m2 * (L1 * c1 + L2 * c12)), 1e-12);
    EXPECT_NEAR(tau[1], g * m2 * L2 * c12, 1e-12);
    const MatrixXd M = MassMatrixById(r.model, q);
    EXPECT_NEAR(M(0, 0), m1 * L1 * L1 + m2 * (L1 * L1 + 2 * L1 * L2 * c2 + L2 * L2), 1e-12);
    EXPECT_NEAR(M(0, 1), m2 * (L1 * L2 * c2 + L2 * L2), 1e-12);
    EXPECT_NEAR(M(1, 1), m2 * L2 * L2, 1e-12);
  }
}

// ---- mr_example: the book's 3-link chain ----------------------------------------------------
// URDF joint 1 keeps the book's S1 = (1,0,1, 0,1,0) as written (<axis normalize="false">,
// |omega| = sqrt 2), so q = theta and tau, M are the book's directly.

TEST(BundledRobots, MrExampleMatchesTheBooksInverseDynamicsExample) {
  const urdf::Robot r = LoadBundled("mr_example");
  const Vector3d theta(0.1, 0.1, 0.1), dtheta(0.1, 0.2, 0.3), ddtheta(2, 1.5, 1);
  Loads loads;
  loads.gravity = Vector3d(0, 0, -9.8);
  loads.f_tip << 1, 1, 1, 1, 1, 1;
  loads.tip_frame = r.model.FrameIndex("tip");
  const VectorXd tau_book = Tau(r.model, theta, dtheta, ddtheta, loads);
  // Book, InverseDynamics example: [74.69616155, -33.06766016, -3.23057314]
  EXPECT_NEAR(tau_book[0], 74.69616155, 1e-7);
  EXPECT_NEAR(tau_book[1], -33.06766016, 1e-7);
  EXPECT_NEAR(tau_book[2], -3.23057314, 1e-7);
}

TEST(BundledRobots, MrExampleEqualsTheBookListsModelEverywhere) {
  const urdf::Robot r = LoadBundled("mr_example");
  const Model book = BookChain();  // built from the book's Mlist/Glist/Slist (tests/core)
  std::mt19937 rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    const VectorXd th = RandomVector(3, rng, 2), dth = RandomVector(3, rng, 2), ddth = RandomVector(3, rng, 2);
    Loads lb;
    lb.gravity = Vector3d(0.3, -1.2, -9.8);
    lb.f_tip = RandomVector(6, rng, 3);
    lb.tip_frame = book.FrameIndex("tip");
    Loads lu = lb;
    lu.tip_frame = r.model.FrameIndex("tip");
    const VectorXd tb = Tau(book, th, dth, ddth, lb);
    const VectorXd tu = Tau(r.model, th, dth, ddth, lu);
    EXPECT_LT(RelErr(tu, tb), 1e-10);
    EXPECT_LT(RelErr(MassMatrixById(r.model, th), MassMatrixById(book, th)), 1e-10);
  }
}

// Gravity torques at the zero pose by hand: tau_i = -w_i . sum_{j >= i} (c_j - a_i) x (m_j g),
// with the book's centres of mass c_j (the origins of its M_{0j}) and the axes of its Slist.
TEST(BundledRobots, MrExampleGravityAtZeroByHand) {
  const urdf::Robot r = LoadBundled("mr_example");
  const Vector3d g(0, 0, -9.8);
  const double m[3] = {3.7, 8.393, 2.275};
  const Vector3d c[3] = {{0, 0, 0.089159}, {0.28, 0.13585, 0.089159}, {0.675, 0.01615, 0.089159}};
  const Vector3d a[3] = {{-0.5, 0, 0.5}, {0, 0, 0.089}, {0.425, 0, 0.089}};
  const Vector3d w[3] = {Vector3d(1, 0, 1), {0, 1, 0}, {0, 1, 0}};  // the book's omega_i, S1 not unit
  Loads loads;
  loads.gravity = g;
  const VectorXd tau = Tau(r.model, VectorXd::Zero(3), VectorXd::Zero(3), VectorXd::Zero(3), loads);
  for (int i = 0; i < 3; ++i) {
    double expect = 0;
    for (int j = i; j < 3; ++j) expect -= w[i].dot((c[j] - a[i]).cross(m[j] * g));
    EXPECT_NEAR(tau[i], expect, 1e-12) << i;
  }
}

// The Gen3 + Robotiq 2F-85 as published (mimic fingers) against independent truths: the same
// URDF with its <mimic> elements removed (13 free joints) and the coupling G written here by
// hand from the five multipliers: tau = G^T tau_free(G q, G qd, G qdd), M = G^T M_free(G q) G;
// and the gravity torques g(q) = dP/dq of the coupled robot by central differences of the full
// tree's potential energy at G q.
TEST(BundledRobots, Gen3Robotiq2F85IsTheMimicFreeRobotWithGByHand) {
  const urdf::Robot r = LoadBundled("gen3_robotiq_2f_85");
  ASSERT_EQ(r.coupling.dof(), 8);
  EXPECT_EQ(r.joints.back(), "finger_joint");
  std::string text = r.urdf;
  for (std::size_t p; (p = text.find("<mimic ")) != std::string::npos;) text.erase(p, text.find("/>", p) + 2 - p);
  urdf::LoadOptions opt;
  opt.package_paths = {RobotsDir()};
  const urdf::Robot free = urdf::LoadUrdfString(text, RobotsDir() / "gen3_robotiq_2f_85", opt);
  ASSERT_EQ(free.model.dof(), 13);
  ASSERT_TRUE(free.coupling.identity());
  // G (13 x 8): the arm and finger_joint are coordinates 0..7; the mimics follow finger_joint
  const std::map<std::string, double> follows = {{"left_inner_finger_joint", -1}, {"left_inner_knuckle_joint", 1},
                                                 {"right_outer_knuckle_joint", 1}, {"right_inner_finger_joint", -1},
                                                 {"right_inner_knuckle_joint", 1}};
  MatrixXd G = MatrixXd::Zero(13, 8);
  for (int k = 0; k < 13; ++k) {
    const std::string& name = free.model.joints[k].name;
    if (follows.count(name)) G(k, 7) = follows.at(name);
    else G(k, std::find(r.joints.begin(), r.joints.end(), name) - r.joints.begin()) = 1;
  }
  CoupledData cd(r.model, r.coupling);
  Data fd(free.model);
  const Loads loads = Loads::Of(r.model);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1, 1), F(0, 0.8);
  for (int trial = 0; trial < 10; ++trial) {
    VectorXd q(8), qd(8), qdd(8);
    for (int a = 0; a < 8; ++a) q[a] = a == 7 ? F(rng) : 1.5 * U(rng);
    for (int a = 0; a < 8; ++a) qd[a] = U(rng), qdd[a] = 2 * U(rng);
    const VectorXd tau = CoupledInverseDynamics(r.model, r.coupling, cd, q, qd, qdd, loads);
    const VectorXd tau_hand = G.transpose() * InverseDynamics(free.model, fd, G * q, G * qd, G * qdd, loads);
    EXPECT_LT((tau - tau_hand).norm(), 1e-12 * tau_hand.norm()) << trial;
    const MatrixXd M = CoupledMassMatrix(r.model, r.coupling, cd, q);
    const MatrixXd M_hand = G.transpose() * MassMatrix(free.model, fd, G * q) * G;
    EXPECT_LT((M - M_hand).norm(), 1e-12 * M_hand.norm()) << trial;
    // g_a = dP/dq_a, P = P_full(G q), by central differences (step 1e-6: error ~1e-10 of g)
    const VectorXd g = CoupledGravityForces(r.model, r.coupling, cd, q, loads.gravity);
    VectorXd g_fd(8);
    for (int a = 0; a < 8; ++a) {
      const double h = 1e-6;
      VectorXd qp = q, qm = q;
      qp[a] += h;
      qm[a] -= h;
      g_fd[a] = (PotentialEnergy(free.model, fd, G * qp, loads.gravity) -
                 PotentialEnergy(free.model, fd, G * qm, loads.gravity)) / (2 * h);
    }
    EXPECT_LT((g - g_fd).norm(), 1e-7 * std::max(1.0, g.norm())) << trial << "\n" << g.transpose() << "\n" << g_fd.transpose();
  }
}

}  // namespace
}  // namespace chaindyn::test
