#include "core/mass_matrix.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>

#include "core/forward_kinematics.hpp"
#include "core/inverse_dynamics.hpp"
#include "dyn_robots.hpp"  // includes test_robots.hpp

namespace chaindyn {
namespace {

double MaxRelDiff(const MatrixXd& a, const MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

// Book (MassMatrix example, the UR5's first three links) at thetalist = [0.1, 0.1, 0.1].
TEST(MassMatrix, BookWorkedExample) {
  const Model model = test::BookChain();
  Data data(model);
  Matrix3d expected;
  expected << 2.25433380e+01, -3.07146754e-01, -7.18426391e-03,  //
      -3.07146754e-01, 1.96850717e+00, 4.32157368e-01,             //
      -7.18426391e-03, 4.32157368e-01, 1.91630858e-01;
  const Eigen::Vector3d q(0.1, 0.1, 0.1);
  const MatrixXd M = MassMatrix(model, data, q);
  const MatrixXd Mn = MassMatrixNaive(model, data, q);
  // the book prints 9 significant digits: agree to half a unit of the last one
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      const double tol = 5e-9 * std::abs(expected(r, c));
      EXPECT_NEAR(M(r, c), expected(r, c), tol) << r << "," << c;
      EXPECT_NEAR(Mn(r, c), expected(r, c), tol) << r << "," << c;
    }
}

// CRBA against the book's n inverse-dynamics calls, on trees and chains with every joint kind.
TEST(MassMatrix, CrbaMatchesNaiveOnRandomTreesAndChains) {
  std::mt19937 rng(11);
  for (unsigned seed = 1; seed <= 12; ++seed) {
    for (bool chain : {false, true}) {
      const int n = 1 + static_cast<int>(seed % 12);
      for (const Model& model : {test::RandomTree(n, seed, chain), test::AxisTree(n + 2, seed, chain)}) {
        Data data(model);
        for (int trial = 0; trial < 3; ++trial) {
          const VectorXd q = test::RandomVector(model.dof(), rng, 3.0);
          const MatrixXd Mn = MassMatrixNaive(model, data, q);
          const MatrixXd& M = MassMatrix(model, data, q);
          EXPECT_LT(MaxRelDiff(M, Mn), 1e-10) << "seed " << seed << " chain " << chain << " n " << model.dof();
        }
      }
    }
  }
}

// A tree's branches do not couple: M_ij = 0 unless one of i, j is an ancestor of the other.
TEST(MassMatrix, BranchesDoNotCouple) {
  const Model model = test::AxisTree(9, 5);
  Data data(model);
  std::mt19937 rng(3);
  const MatrixXd& M = MassMatrix(model, data, test::RandomVector(model.dof(), rng, 2.0));
  int zeros = 0;
  for (int i = 0; i < model.dof(); ++i)
    for (int j = 0; j < model.dof(); ++j)
      if (!model.InSubtree(i, j) && !model.InSubtree(j, i)) {
        EXPECT_EQ(M(i, j), 0.0);
        ++zeros;
      }
  EXPECT_GT(zeros, 0);  // the seed really gives a branching tree
}

TEST(MassMatrix, SymmetricPositiveDefinite) {
  std::mt19937 rng(5);
  for (unsigned seed = 20; seed < 30; ++seed) {
    const Model model = test::AxisTree(8, seed);
    Data data(model);
    const MatrixXd M = MassMatrix(model, data, test::RandomVector(model.dof(), rng, 3.0));
    EXPECT_EQ((M - M.transpose()).cwiseAbs().maxCoeff(), 0.0);
    // positive definite <=> the Cholesky factorisation exists with a positive diagonal
    Eigen::LLT<MatrixXd> llt(M);
    ASSERT_EQ(llt.info(), Eigen::Success);
    EXPECT_GT(MatrixXd(llt.matrixL()).diagonal().minCoeff(), 0.0);
  }
}

// Book 8.1.1: the 2R planar arm with point masses at the link ends,
//   M = [m1 L1^2 + m2 (L1^2 + 2 L1 L2 c2 + L2^2)   m2 (L1 L2 c2 + L2^2)]
//       [m2 (L1 L2 c2 + L2^2)                       m2 L2^2            ]
TEST(MassMatrix, PlanarTwoLinkClosedForm) {
  const double L1 = 0.9, L2 = 0.35, m1 = 2.1, m2 = 0.7;
  const Model model = test::PlanarArm({L1, L2}, {m1, m2});
  Data data(model);
  for (double q2 : {-2.5, -0.4, 0.0, 1.1, 3.0}) {
    const Eigen::Vector2d q(0.3 * q2 + 0.2, q2);
    const double c2 = std::cos(q2);
    Eigen::Matrix2d expected;
    expected << m1 * L1 * L1 + m2 * (L1 * L1 + 2 * L1 * L2 * c2 + L2 * L2), m2 * (L1 * L2 * c2 + L2 * L2),
        m2 * (L1 * L2 * c2 + L2 * L2), m2 * L2 * L2;
    const MatrixXd& M = MassMatrix(model, data, q);
    EXPECT_LT(MaxRelDiff(M, expected), 1e-12);
  }
}

// tau = M(q) qdd + (ID with qdd = 0): the mass matrix is the qdd-linear part of ID.
TEST(MassMatrix, IsTheAccelerationPartOfInverseDynamics) {
  const Model model = test::AxisTree(10, 77, true);
  Data data(model);
  std::mt19937 rng(9);
  const int n = model.dof();
  const VectorXd q = test::RandomVector(n, rng, 3), qd = test::RandomVector(n, rng, 2), qdd = test::RandomVector(n, rng, 4);
  const MatrixXd M = MassMatrix(model, data, q);
  const VectorXd tau = InverseDynamics(model, data, q, qd, qdd);
  const VectorXd tau0 = InverseDynamics(model, data, q, qd, VectorXd::Zero(n));
  const VectorXd Mqdd = M * qdd;
  EXPECT_LT((tau - tau0 - Mqdd).cwiseAbs().maxCoeff() / std::max(1.0, Mqdd.cwiseAbs().maxCoeff()), 1e-10);
}

// A chain of coordinate-axis rotations only (what URDF joints give: the scalar forward pass of
// the CRBA), +-x, +-y, +-z with |omega| != 1 on some, long enough for three groups of the
// eight-angle sin/cos: CRBA = naive to 1e-12, and the poses it leaves in data.oMi are T_{0,i}.
TEST(MassMatrix, CoordinateAxisChainMatchesNaiveAndForwardKinematics) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> U(-0.4, 0.4);
  ModelBuilder b("axis_chain", "base");
  const int n = 19;
  for (int i = 0; i < n; ++i) {
    JointSpec j;
    j.name = test::Numbered("j", i);
    j.parent = i - 1;
    j.origin = SE3(test::RandomRotation(rng), Vector3d(U(rng), U(rng), U(rng)));
    const double sign = i % 2 == 0 ? 1.0 : -1.0, scale = i % 5 == 4 ? 1.7 : 1.0;
    j.A.setZero();
    j.A[i % 3] = sign * scale;
    b.AddBody(j, test::RandomInertia(rng), test::Numbered("b", i));
  }
  const Model model = b.Build();
  for (int i = 0; i < n; ++i) ASSERT_LE(static_cast<int>(model.joints[i].kind), 2) << i;  // kRotationX/Y/Z
  Data data(model), fk(model);
  for (int trial = 0; trial < 5; ++trial) {
    const VectorXd q = test::RandomVector(n, rng, 4.0);
    const MatrixXd Mn = MassMatrixNaive(model, data, q);
    const MatrixXd& M = MassMatrix(model, data, q);
    EXPECT_LT(MaxRelDiff(M, Mn), 1e-12) << "trial " << trial;
    ForwardKinematics(model, fk, q);
    for (int i = 0; i < n; ++i) {
      EXPECT_LT((data.oMi[i].R - fk.oMi[i].R).cwiseAbs().maxCoeff(), 1e-13) << i;
      EXPECT_LT((data.oMi[i].p - fk.oMi[i].p).cwiseAbs().maxCoeff(), 1e-12) << i;
    }
  }
}

TEST(MassMatrix, RejectsBadQ) {
  const Model model = test::BookChain();
  Data data(model);
  try {
    MassMatrix(model, data, Eigen::Vector2d(0, 0));
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "q");
  }
  try {
    MassMatrixNaive(model, data, Eigen::Vector3d(0, NAN, 0));
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "q");
  }
}

}  // namespace
}  // namespace chaindyn
