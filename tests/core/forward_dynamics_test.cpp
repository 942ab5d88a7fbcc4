#include "core/forward_dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/inverse_dynamics.hpp"
#include "core/mass_matrix.hpp"
#include "dyn_robots.hpp"  // includes test_robots.hpp

namespace chaindyn {
namespace {

double MaxRel(const VectorXd& a, const VectorXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

// Book, ForwardDynamics example: ddthetalist = [-0.97392907, 25.58466784, -32.91499212].
TEST(ForwardDynamics, BookWorkedExample) {
  const Model model = test::BookChain();
  Data data(model);
  Loads loads;
  loads.gravity = Vector3d(0, 0, -9.8);
  loads.f_tip << 1, 1, 1, 1, 1, 1;
  const Eigen::Vector3d q(0.1, 0.1, 0.1), qd(0.1, 0.2, 0.3), tau(0.5, 0.6, 0.7);
  const VectorXd aba = ForwardDynamics(model, data, q, qd, tau, loads);
  const VectorXd naive = ForwardDynamicsNaive(model, data, q, qd, tau, loads);
  const double expected[3] = {-0.97392907, 25.58466784, -32.91499212};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(aba[i], expected[i], 1e-8);
    EXPECT_NEAR(naive[i], expected[i], 1e-8);
  }
}

// ABA against the book's M^-1 (tau - c - g - J^T F), on trees and chains with every joint kind.
TEST(ForwardDynamics, AbaMatchesNaive) {
  std::mt19937 rng(13);
  for (unsigned seed = 1; seed <= 12; ++seed) {
    for (bool chain : {false, true}) {
      const int n = 1 + static_cast<int>(seed % 11);
      for (const Model& model : {test::RandomTree(n, seed, chain), test::AxisTree(n + 2, seed + 50, chain)}) {
        Data data(model);
        const int nd = model.dof();
        Loads loads;
        loads.gravity = Vector3d(test::RandomVector(3, rng, 10.0));
        loads.f_tip = test::RandomVector(6, rng, 5.0);
        const VectorXd q = test::RandomVector(nd, rng, 3), qd = test::RandomVector(nd, rng, 2),
                       tau = test::RandomVector(nd, rng, 10);
        const VectorXd naive = ForwardDynamicsNaive(model, data, q, qd, tau, loads);
        const VectorXd& aba = ForwardDynamics(model, data, q, qd, tau, loads);
        EXPECT_LT(MaxRel(aba, naive), 1e-10) << "seed " << seed << " chain " << chain << " n " << nd;
      }
    }
  }
}

// FD(q, qd, ID(q, qd, qdd)) == qdd, with gravity and a tip wrench on a non-default frame.
TEST(ForwardDynamics, InvertsInverseDynamics) {
  std::mt19937 rng(17);
  for (unsigned seed = 1; seed <= 8; ++seed) {
    const Model model = test::AxisTree(6 + static_cast<int>(seed), seed + 70);
    Data data(model);
    const int n = model.dof();
    Loads loads;
    loads.gravity = Vector3d(0.5, -0.2, -9.81);
    loads.f_tip = test::RandomVector(6, rng, 4.0);
    loads.tip_frame = model.FindFrame("b2");
    const VectorXd q = test::RandomVector(n, rng, 3), qd = test::RandomVector(n, rng, 2),
                   qdd = test::RandomVector(n, rng, 5);
    const VectorXd tau = InverseDynamics(model, data, q, qd, qdd, loads);
    EXPECT_LT(MaxRel(ForwardDynamics(model, data, q, qd, tau, loads), qdd), 1e-9) << seed;
    EXPECT_LT(MaxRel(ForwardDynamicsNaive(model, data, q, qd, tau, loads), qdd), 1e-9) << seed;
  }
}

// Without Loads: the model's gravity and no tip wrench.
TEST(ForwardDynamics, DefaultLoadsUseModelGravity) {
  const Model model = test::PandaLike();
  Data data(model);
  std::mt19937 rng(1);
  const VectorXd q = test::RandomVector(7, rng, 2), qd = test::RandomVector(7, rng, 1), tau = test::RandomVector(7, rng, 5);
  const VectorXd a = ForwardDynamics(model, data, q, qd, tau);
  const VectorXd b = ForwardDynamics(model, data, q, qd, tau, Loads::Of(model));
  EXPECT_EQ((a - b).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LT(MaxRel(ForwardDynamicsNaive(model, data, q, qd, tau), a), 1e-10);
}

// 2R arm at rest, g = 0: qdd = M^-1 tau with the closed-form M of book 8.1.1.
TEST(ForwardDynamics, PlanarTwoLinkClosedForm) {
  const double L1 = 0.8, L2 = 0.5, m1 = 1.5, m2 = 0.9;
  const Model model = test::PlanarArm({L1, L2}, {m1, m2});
  Data data(model);
  const Eigen::Vector2d q(0.4, -1.1), qd(0, 0), tau(2.0, -0.7);
  const double c2 = std::cos(q[1]);
  Eigen::Matrix2d M;
  M << m1 * L1 * L1 + m2 * (L1 * L1 + 2 * L1 * L2 * c2 + L2 * L2), m2 * (L1 * L2 * c2 + L2 * L2),
      m2 * (L1 * L2 * c2 + L2 * L2), m2 * L2 * L2;
  const Eigen::Vector2d expected = M.inverse() * tau;
  EXPECT_LT(MaxRel(ForwardDynamics(model, data, q, qd, tau, Loads::NoGravity()), expected), 1e-12);
}

// A moving subtree without mass makes M(q) singular: a NumericalError, never NaNs.
TEST(ForwardDynamics, MasslessSubtreeIsANumericalError) {
  ModelBuilder b("massless_leaf");
  JointSpec j1;
  j1.name = "j1";
  j1.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
  b.AddBody(j1, SpatialInertia(1.0, Vector3d(0.3, 0, 0), Matrix3d::Identity() * 0.01), "heavy");
  JointSpec j2;
  j2.name = "j2";
  j2.parent = 0;
  j2.origin = SE3(Matrix3d::Identity(), Vector3d(0.5, 0, 0));
  j2.A = JointSpec::RevoluteAxis(Vector3d::UnitY());
  b.AddBody(j2, SpatialInertia(0.0, Vector3d::Zero(), Matrix3d::Zero()), "ghost");
  const Model model = b.Build();
  Data data(model);
  const Eigen::Vector2d q(0.1, 0.2), qd(0.3, 0.4), tau(1, 1);
  try {
    ForwardDynamics(model, data, q, qd, tau);
    FAIL() << "no throw";
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("'j2'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ForwardDynamicsNaive(model, data, q, qd, tau), NumericalError);
}

// A massless link whose only child turns about the same axis through the same point: the
// link's own axis then has zero articulated inertia (D = 0 up to rounding).
TEST(ForwardDynamics, MasslessLinkWithCoaxialChildIsANumericalError) {
  ModelBuilder b("coaxial");
  JointSpec j1;
  j1.name = "j1";
  j1.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
  b.AddBody(j1, SpatialInertia(0.0, Vector3d::Zero(), Matrix3d::Zero()), "ghost");
  JointSpec j2;
  j2.name = "j2";
  j2.parent = 0;
  j2.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
  b.AddBody(j2, SpatialInertia(2.0, Vector3d(0.4, 0.1, 0), Matrix3d::Identity() * 0.02), "heavy");
  const Model model = b.Build();
  Data data(model);
  const Eigen::Vector2d q(0.1, 0.2), qd(0.3, 0.4), tau(1, 1);
  EXPECT_THROW(ForwardDynamics(model, data, q, qd, tau), NumericalError);
  EXPECT_THROW(ForwardDynamicsNaive(model, data, q, qd, tau), NumericalError);
}

TEST(ForwardDynamics, RejectsBadArguments) {
  const Model model = test::BookChain();
  Data data(model);
  const Eigen::Vector3d v(0, 0, 0);
  auto expect_arg = [](const std::string& arg, auto&& f) {
    try {
      f();
      ADD_FAILURE() << "no throw for " << arg;
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(e.argument(), arg);
    }
  };
  expect_arg("q", [&] { ForwardDynamics(model, data, Eigen::Vector2d(0, 0), v, v); });
  expect_arg("qd", [&] { ForwardDynamics(model, data, v, Eigen::Vector2d(0, 0), v); });
  expect_arg("tau", [&] { ForwardDynamics(model, data, v, v, Eigen::Vector4d(0, 0, 0, 0)); });
  expect_arg("tau", [&] { ForwardDynamicsNaive(model, data, v, v, Eigen::Vector3d(0, NAN, 0)); });
  Loads loads;
  loads.f_tip[0] = NAN;
  expect_arg("f_tip", [&] { ForwardDynamics(model, data, v, v, v, loads); });
  loads = Loads();
  loads.gravity[2] = INFINITY;
  expect_arg("gravity", [&] { ForwardDynamics(model, data, v, v, v, loads); });
  loads = Loads();
  loads.tip_frame = 42;
  expect_arg("tip_frame", [&] { ForwardDynamicsNaive(model, data, v, v, v, loads); });
}

}  // namespace
}  // namespace chaindyn
