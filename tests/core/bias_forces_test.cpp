#include "core/bias_forces.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/forward_kinematics.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/mass_matrix.hpp"
#include "core/rigid_body_motions.hpp"
#include "dyn_robots.hpp"  // includes test_robots.hpp

namespace chaindyn {
namespace {

double MaxRel(const VectorXd& a, const VectorXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

// Book worked examples (VelQuadraticForces, GravityForces, EndEffectorForces) on the UR5's first
// three links at thetalist = [0.1, 0.1, 0.1]; the book prints 8 decimals.
TEST(BiasForces, BookWorkedExamples) {
  const Model model = test::BookChain();
  Data data(model);
  const Eigen::Vector3d q(0.1, 0.1, 0.1), qd(0.1, 0.2, 0.3);
  const VectorXd c = VelQuadraticForces(model, data, q, qd);
  EXPECT_NEAR(c[0], 0.26453118, 1e-8);
  EXPECT_NEAR(c[1], -0.05505157, 1e-8);
  EXPECT_NEAR(c[2], -0.00689132, 1e-8);
  const VectorXd g = GravityForces(model, data, q, Vector3d(0, 0, -9.8));
  EXPECT_NEAR(g[0], 28.40331262, 1e-8);
  EXPECT_NEAR(g[1], -37.64094817, 1e-8);
  EXPECT_NEAR(g[2], -5.4415892, 1e-8);
  Vector6d F;
  F << 1, 1, 1, 1, 1, 1;
  const VectorXd JtF = EndEffectorForces(model, data, q, F);
  EXPECT_NEAR(JtF[0], 1.40954608, 1e-8);
  EXPECT_NEAR(JtF[1], 1.85771497, 1e-8);
  EXPECT_NEAR(JtF[2], 1.392409, 1e-8);
}

// ID(q, 0, 0) == g(q) and ID(q, qd, 0) with g = 0 == c(q, qd), on random trees.
TEST(BiasForces, MatchInverseDynamicsSpecialCases) {
  std::mt19937 rng(21);
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const Model model = test::AxisTree(3 + static_cast<int>(seed), seed);
    Data data(model);
    const int n = model.dof();
    const VectorXd q = test::RandomVector(n, rng, 3), qd = test::RandomVector(n, rng, 2), z = VectorXd::Zero(n);
    const Vector3d grav(0.3, -1.2, -9.81);
    Loads gl;
    gl.gravity = grav;
    const VectorXd id_g = InverseDynamics(model, data, q, z, z, gl);
    EXPECT_LT(MaxRel(GravityForces(model, data, q, grav), id_g), 1e-12);
    const VectorXd id_c = InverseDynamics(model, data, q, qd, z, Loads::NoGravity());
    EXPECT_LT(MaxRel(VelQuadraticForces(model, data, q, qd), id_c), 1e-12);
    // c is quadratic in qd: c(q, 2 qd) = 4 c(q, qd)
    const VectorXd c2 = VelQuadraticForces(model, data, q, 2 * qd);
    EXPECT_LT(MaxRel(c2, 4 * id_c), 1e-12);
  }
}

// Body Jacobian of a frame by central differences of its pose:
//   [J_b,i] ~ (log(T^-1 T(q + h e_i)) - log(T^-1 T(q - h e_i))) / 2h
Matrix6Xd FiniteDifferenceBodyJacobian(const Model& model, Data& data, const VectorXd& q, int frame) {
  const int n = model.dof();
  const double h = 1e-6;
  const Matrix4d Tinv = TransInv(FramePose(model, data, q, frame));
  Matrix6Xd J(6, n);
  for (int i = 0; i < n; ++i) {
    VectorXd qp = q, qm = q;
    qp[i] += h;
    qm[i] -= h;
    const Vector6d dp = se3ToVec(MatrixLog6(Tinv * FramePose(model, data, qp, frame)));
    const Vector6d dm = se3ToVec(MatrixLog6(Tinv * FramePose(model, data, qm, frame)));
    J.col(i) = (dp - dm) / (2 * h);
  }
  return J;
}

// EndEffectorForces == J_b^T F_tip, J_b the tip frame's body Jacobian from finite differences;
// also for a tip frame other than the model's default.
TEST(BiasForces, EndEffectorForcesIsJacobianTransposeTimesWrench) {
  std::mt19937 rng(8);
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Model model = test::AxisTree(4 + static_cast<int>(seed), seed + 30);
    Data data(model);
    const int n = model.dof();
    const VectorXd q = test::RandomVector(n, rng, 2.5);
    const Vector6d F = test::RandomVector(6, rng, 3.0);
    for (int frame : {model.tip_frame, model.FindFrame("b1")}) {
      const Matrix6Xd J = FiniteDifferenceBodyJacobian(model, data, q, frame);
      const VectorXd expected = J.transpose() * F;
      EXPECT_LT(MaxRel(EndEffectorForces(model, data, q, F, frame), expected), 1e-7) << "seed " << seed;
    }
  }
}

// tau = M(q) qdd + c(q, qd) + g(q) + J^T F_tip   (8.1): the pieces add up to inverse dynamics.
TEST(BiasForces, TermsSumToInverseDynamics) {
  const Model model = test::AxisTree(11, 99, true);
  Data data(model);
  std::mt19937 rng(2);
  const int n = model.dof();
  const VectorXd q = test::RandomVector(n, rng, 3), qd = test::RandomVector(n, rng, 2), qdd = test::RandomVector(n, rng, 4);
  Loads loads;
  loads.gravity = Vector3d(1.0, 2.0, -9.81);
  loads.f_tip = test::RandomVector(6, rng, 5.0);
  const VectorXd tau = InverseDynamics(model, data, q, qd, qdd, loads);
  const VectorXd Mqdd = MassMatrix(model, data, q) * qdd;
  const VectorXd c = VelQuadraticForces(model, data, q, qd);
  const VectorXd g = GravityForces(model, data, q, loads.gravity);
  const VectorXd JtF = EndEffectorForces(model, data, q, loads.f_tip);
  EXPECT_LT(MaxRel(Mqdd + c + g + JtF, tau), 1e-10);
}

TEST(BiasForces, RejectBadArguments) {
  const Model model = test::BookChain();
  Data data(model);
  const Eigen::Vector3d q(0, 0, 0);
  auto expect_arg = [](const std::string& arg, auto&& f) {
    try {
      f();
      ADD_FAILURE() << "no throw for " << arg;
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(e.argument(), arg);
    }
  };
  expect_arg("q", [&] { VelQuadraticForces(model, data, Eigen::Vector2d(0, 0), q); });
  expect_arg("qd", [&] { VelQuadraticForces(model, data, q, Eigen::Vector4d(0, 0, 0, 0)); });
  expect_arg("gravity", [&] { GravityForces(model, data, q, Vector3d(0, NAN, 0)); });
  Vector6d F = Vector6d::Zero();
  expect_arg("tip_frame", [&] { EndEffectorForces(model, data, q, F, 999); });
  F[2] = INFINITY;
  expect_arg("f_tip", [&] { EndEffectorForces(model, data, q, F); });
}

}  // namespace
}  // namespace chaindyn
