#include "core/inverse_dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/checks.hpp"
#include "test_robots.hpp"

namespace chaindyn {
namespace {

// Book, InverseDynamics example: tau = [74.69616155, -33.06766016, -3.23057314].
TEST(InverseDynamics, BookWorkedExample) {
  const Model model = test::BookChain();
  Data data(model);
  Loads loads;
  loads.gravity = Vector3d(0, 0, -9.8);
  loads.f_tip << 1, 1, 1, 1, 1, 1;
  const Eigen::Vector3d q(0.1, 0.1, 0.1), qd(0.1, 0.2, 0.3), qdd(2, 1.5, 1);
  const VectorXd& tau = InverseDynamics(model, data, q, qd, qdd, loads);
  EXPECT_NEAR(tau[0], 74.69616155, 1e-8);
  EXPECT_NEAR(tau[1], -33.06766016, 1e-8);
  EXPECT_NEAR(tau[2], -3.23057314, 1e-8);
}

// Book 8.1.1: 2R planar arm with point masses at the link ends, gravity -y.
//  tau1 = (m1 L1^2 + m2 (L1^2 + 2 L1 L2 c2 + L2^2)) qdd1 + m2 (L1 L2 c2 + L2^2) qdd2
//         - m2 L1 L2 s2 (2 qd1 qd2 + qd2^2) + (m1 + m2) L1 g c1 + m2 g L2 c12
//  tau2 = m2 (L1 L2 c2 + L2^2) qdd1 + m2 L2^2 qdd2 + m2 L1 L2 qd1^2 s2 + m2 g L2 c12
TEST(InverseDynamics, PlanarTwoLinkClosedForm) {
  const double L1 = 0.7, L2 = 0.45, m1 = 1.3, m2 = 0.8, g = 9.81;
  const Model model = test::PlanarArm({L1, L2}, {m1, m2});
  Data data(model);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const VectorXd q = test::RandomVector(2, rng, 3), qd = test::RandomVector(2, rng, 2),
                   qdd = test::RandomVector(2, rng, 5);
    const double c1 = std::cos(q[0]), c2 = std::cos(q[1]), s2 = std::sin(q[1]), c12 = std::cos(q[0] + q[1]);
    const double tau1 = (m1 * L1 * L1 + m2 * (L1 * L1 + 2 * L1 * L2 * c2 + L2 * L2)) * qdd[0] +
                        m2 * (L1 * L2 * c2 + L2 * L2) * qdd[1] - m2 * L1 * L2 * s2 * (2 * qd[0] * qd[1] + qd[1] * qd[1]) +
                        (m1 + m2) * L1 * g * c1 + m2 * g * L2 * c12;
    const double tau2 = m2 * (L1 * L2 * c2 + L2 * L2) * qdd[0] + m2 * L2 * L2 * qdd[1] +
                        m2 * L1 * L2 * qd[0] * qd[0] * s2 + m2 * g * L2 * c12;
    const VectorXd& tau = InverseDynamics(model, data, q, qd, qdd);
    EXPECT_NEAR(tau[0], tau1, 1e-11 * std::max(1.0, std::abs(tau1)));
    EXPECT_NEAR(tau[1], tau2, 1e-11 * std::max(1.0, std::abs(tau2)));
  }
}

// 1R pendulum with a rod-like body: tau = (I_c + m r^2) qdd + m g r cos(q) (gravity -y).
TEST(InverseDynamics, PendulumClosedForm) {
  ModelBuilder b("pendulum");
  JointSpec j;
  j.name = "hinge";
  j.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
  const double m = 2.0, r = 0.4, Izz = 0.03;
  Matrix3d Ic = Matrix3d::Identity() * 0.01;
  Ic(2, 2) = Izz;
  b.AddBody(j, SpatialInertia(m, Vector3d(r, 0, 0), Ic), "rod");
  b.SetGravity(Vector3d(0, -9.81, 0));
  const Model model = b.Build();
  Data data(model);
  for (double q : {-2.0, -0.3, 0.0, 0.9, 3.0}) {
    const double qdd = 1.7;
    const VectorXd& tau = InverseDynamics(model, data, Eigen::Matrix<double, 1, 1>(q), Eigen::Matrix<double, 1, 1>(0.8),
                                          Eigen::Matrix<double, 1, 1>(qdd));
    EXPECT_NEAR(tau[0], (Izz + m * r * r) * qdd + m * 9.81 * r * std::cos(q), 1e-12);
  }
}

// A prismatic joint lifting a mass against gravity: tau = m (qdd + g).
TEST(InverseDynamics, PrismaticLift) {
  ModelBuilder b("lift");
  JointSpec j;
  j.name = "slide";
  j.type = JointType::kPrismatic;
  j.A = JointSpec::PrismaticAxis(Vector3d::UnitZ());
  b.AddBody(j, SpatialInertia(5.0, Vector3d(0.1, 0.2, 0.0), Matrix3d::Identity() * 0.02), "carriage");
  const Model model = b.Build();
  Data data(model);
  const VectorXd& tau = InverseDynamics(model, data, Eigen::Matrix<double, 1, 1>(0.3), Eigen::Matrix<double, 1, 1>(1.0),
                                        Eigen::Matrix<double, 1, 1>(2.0));
  EXPECT_NEAR(tau[0], 5.0 * (2.0 + 9.81), 1e-12);
}

// The tip wrench is what the end-effector applies to the environment, in the tip frame: a 2R
// arm stretched along x pushing with force f_y = 1 N at its tip needs tau = (L1 + L2, L2).
TEST(InverseDynamics, TipWrenchSignAndFrame) {
  const Model model = test::PlanarArm({0.5, 0.3}, {1.0, 1.0});
  Data data(model);
  Loads loads = Loads::NoGravity();
  loads.f_tip << 0, 0, 0, 0, 1, 0;
  const VectorXd zero = VectorXd::Zero(2);
  VectorXd tau = InverseDynamics(model, data, zero, zero, zero, loads);
  EXPECT_NEAR(tau[0], 0.8, 1e-14);
  EXPECT_NEAR(tau[1], 0.3, 1e-14);
  // Same force expressed in the tip frame after the elbow is bent by 90 degrees: the tip frame's
  // y axis now points along -x of the base; the arm pushes along -x, tau1 = 0.5 * 1... about base:
  // tip at (0.5, 0.3); force (-1, 0): moment z = x fy - y fx = 0.3; elbow at (0.5, 0): 0.3.
  tau = InverseDynamics(model, data, Eigen::Vector2d(0, M_PI / 2), zero, zero, loads);
  EXPECT_NEAR(tau[0], 0.3, 1e-14);
  EXPECT_NEAR(tau[1], 0.3, 1e-14);
  // A pure moment about z of the tip frame: every revolute-z joint feels it fully.
  loads.f_tip << 0, 0, 2.0, 0, 0, 0;
  tau = InverseDynamics(model, data, Eigen::Vector2d(0.4, -1.1), zero, zero, loads);
  EXPECT_NEAR(tau[0], 2.0, 1e-14);
  EXPECT_NEAR(tau[1], 2.0, 1e-14);
}

TEST(InverseDynamics, ExplainTermsAddUp) {
  const Model model = test::RandomTree(9, 3);
  Data data(model);
  std::mt19937 rng(11);
  Loads loads;
  loads.f_tip = test::RandomVector(6, rng);
  const VectorXd q = test::RandomVector(9, rng, 3), qd = test::RandomVector(9, rng, 2),
                 qdd = test::RandomVector(9, rng, 2);
  const VectorXd tau_plain = InverseDynamics(model, data, q, qd, qdd, loads);
  InverseDynamicsTerms terms;
  const VectorXd tau = InverseDynamics(model, data, q, qd, qdd, loads, &terms);
  ASSERT_EQ(terms.links.size(), 9u);
  EXPECT_EQ((tau - tau_plain).cwiseAbs().maxCoeff(), 0.0);
  for (int i = 0; i < 9; ++i) {
    const LinkTerms& t = terms.links[i];
    EXPECT_LT((t.twist_from_parent + t.twist_added - t.V).norm(), 1e-12);
    EXPECT_LT((t.accel_from_parent + t.velocity_product + t.accel_added - t.Vd).norm(), 1e-12);
    EXPECT_LT((t.inertial + t.gyroscopic - t.rigid_body).norm(), 1e-12);
    EXPECT_LT((t.wrench_outboard + t.wrench_tip + t.rigid_body - t.F).norm(), 1e-11);
    EXPECT_NEAR(t.F.dot(model.joints[i].A), tau[i], 1e-12);
    EXPECT_NEAR(t.tau, tau[i], 0);
    EXPECT_LT((t.inertial - model.inertia[i].matrix() * t.Vd).norm(), 1e-12);
  }
  // Only the body holding the tip frame sees the tip wrench.
  const int tip_body = model.frames[model.tip_frame].body;
  for (int i = 0; i < 9; ++i) {
    if (i != tip_body) {
      EXPECT_EQ(terms.links[i].wrench_tip.norm(), 0.0);
    }
  }
  EXPECT_GT(terms.links[tip_body].wrench_tip.norm(), 0.0);
}

TEST(InverseDynamics, BadSizesAndNonFiniteInputsNameTheArgument) {
  const Model model = test::BookChain();
  Data data(model);
  const VectorXd ok = VectorXd::Zero(3), short_v = VectorXd::Zero(2);
  VectorXd nan = ok;
  nan[1] = std::nan("");
  auto expect_arg = [&](auto fn, const std::string& arg, const std::string& fragment) {
    try {
      fn();
      FAIL() << "no exception for " << arg;
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(e.argument(), arg);
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_arg([&] { InverseDynamics(model, data, short_v, ok, ok); }, "q", "q has 2 entries, the robot has 3 joints");
  expect_arg([&] { InverseDynamics(model, data, ok, short_v, ok); }, "qd", "qd has 2 entries");
  expect_arg([&] { InverseDynamics(model, data, ok, ok, nan); }, "qdd", "qdd[1] is not finite");
  Loads loads;
  loads.gravity.x() = INFINITY;
  expect_arg([&] { InverseDynamics(model, data, ok, ok, ok, loads); }, "gravity", "gravity");
  loads = Loads();
  loads.f_tip[2] = NAN;
  expect_arg([&] { InverseDynamics(model, data, ok, ok, ok, loads); }, "f_tip", "f_tip");
  loads = Loads();
  loads.tip_frame = 99;
  expect_arg([&] { InverseDynamics(model, data, ok, ok, ok, loads); }, "tip_frame", "out of range");
}

}  // namespace
}  // namespace chaindyn
