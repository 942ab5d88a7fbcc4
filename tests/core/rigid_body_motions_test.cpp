#include "core/rigid_body_motions.hpp"

#include <gtest/gtest.h>

#include <cmath>

// GCC 12 reports a false -Wrestrict inside std::string's operator+ as inlined into
// test::RandomTree (GCC bug 105329).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrestrict"
#include "test_robots.hpp"
#pragma GCC diagnostic pop

namespace chaindyn {
namespace {

template <typename A, typename B>
double MaxDiff(const A& a, const B& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

Vector6d RandomTwist(std::mt19937& rng, double scale = 1) {
  std::uniform_real_distribution<double> U(-scale, scale);
  Vector6d V;
  for (int i = 0; i < 6; ++i) V[i] = U(rng);
  return V;
}

Matrix4d RandomTransform(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-2, 2);
  return RpToTrans(test::RandomRotation(rng), Vector3d(U(rng), U(rng), U(rng)));
}

// ---- the book code library's examples (chapter 3) -----------------------------------------

TEST(RigidBodyMotions, BookExamplesSO3) {
  Matrix3d so3;
  so3 << 0, -3, 2, 3, 0, -1, -2, 1, 0;
  EXPECT_EQ(MaxDiff(VecToso3(Vector3d(1, 2, 3)), so3), 0.0);
  EXPECT_EQ(MaxDiff(so3ToVec(so3), Vector3d(1, 2, 3)), 0.0);

  Vector3d omghat;
  double theta;
  AxisAng3(Vector3d(1, 2, 3), omghat, theta);
  EXPECT_LT(MaxDiff(omghat, Vector3d(0.26726124, 0.53452248, 0.80178373)), 1e-8);
  EXPECT_NEAR(theta, 3.74165739, 1e-8);

  Matrix3d expR;
  expR << -0.69492056, 0.71352099, 0.08929286,  //
      -0.19200697, -0.30378504, 0.93319235,     //
      0.69297817, 0.6313497, 0.34810748;
  EXPECT_LT(MaxDiff(MatrixExp3(so3), expR), 1e-8);

  Matrix3d R;
  R << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  Matrix3d logR;
  const double a = 1.20919958;
  logR << 0, -a, a, a, 0, -a, -a, a, 0;
  EXPECT_LT(MaxDiff(MatrixLog3(R), logR), 1e-8);
}

TEST(RigidBodyMotions, BookExamplesSE3) {
  Matrix4d T;
  T << 1, 0, 0, 0, 0, 0, -1, 0, 0, 1, 0, 3, 0, 0, 0, 1;
  Matrix4d Tinv;
  Tinv << 1, 0, 0, 0, 0, 0, 1, -3, 0, -1, 0, 0, 0, 0, 0, 1;
  EXPECT_LT(MaxDiff(TransInv(T), Tinv), 1e-15);

  Vector6d V;
  V << 1, 2, 3, 4, 5, 6;
  Matrix4d se3;
  se3 << 0, -3, 2, 4, 3, 0, -1, 5, -2, 1, 0, 6, 0, 0, 0, 0;
  EXPECT_EQ(MaxDiff(VecTose3(V), se3), 0.0);
  EXPECT_EQ(MaxDiff(se3ToVec(se3), V), 0.0);

  Matrix6d Ad;
  Ad << 1, 0, 0, 0, 0, 0,  //
      0, 0, -1, 0, 0, 0,   //
      0, 1, 0, 0, 0, 0,    //
      0, 0, 3, 1, 0, 0,    //
      3, 0, 0, 0, 0, -1,   //
      0, 0, 0, 0, 1, 0;
  EXPECT_LT(MaxDiff(Adjoint(T), Ad), 1e-15);

  Vector6d S;
  S << 0, 0, 1, 0, -3, 2;
  EXPECT_LT(MaxDiff(ScrewToAxis(Vector3d(3, 0, 0), Vector3d(0, 0, 1), 2), S), 1e-15);

  Vector6d expc6, S6;
  expc6 << 1, 0, 0, 1, 2, 3;
  double theta;
  AxisAng6(expc6, S6, theta);
  EXPECT_LT(MaxDiff(S6, expc6), 1e-15);
  EXPECT_NEAR(theta, 1.0, 1e-15);

  Matrix4d logT;
  logT << 0, 0, 0, 0, 0, 0, -1.57079633, 2.35619449, 0, 1.57079633, 0, 2.35619449, 0, 0, 0, 0;
  EXPECT_LT(MaxDiff(MatrixLog6(T), logT), 1e-8);
  Matrix4d se3mat;
  se3mat << 0, 0, 0, 0, 0, 0, -1.57079632, 2.35619449, 0, 1.57079632, 0, 2.35619449, 0, 0, 0, 0;
  EXPECT_LT(MaxDiff(MatrixExp6(se3mat), T), 3e-8);  // the input is rounded to 1e-8
}

TEST(RigidBodyMotions, BookExamplesProjectionAndDistance) {
  Matrix3d M;
  M << 0.675, 0.150, 0.720, 0.370, 0.771, -0.511, -0.630, 0.619, 0.472;
  Matrix3d R;
  R << 0.67901136, 0.14894516, 0.71885945,  //
      0.37320708, 0.77319584, -0.51272279,  //
      -0.63218672, 0.61642804, 0.46942137;
  EXPECT_LT(MaxDiff(ProjectToSO3(M), R), 1e-8);
  Matrix4d M4 = Matrix4d::Identity();
  M4.topLeftCorner<3, 3>() = M;
  M4.topRightCorner<3, 1>() << 1.2, 5.4, 3.6;
  Matrix4d T4 = Matrix4d::Identity();
  T4.topLeftCorner<3, 3>() = R;
  T4.topRightCorner<3, 1>() << 1.2, 5.4, 3.6;
  EXPECT_LT(MaxDiff(ProjectToSE3(M4), T4), 1e-8);

  Matrix3d D;
  D << 1.0, 0.0, 0.0, 0.0, 0.1, -0.95, 0.0, 1.0, 0.1;
  EXPECT_NEAR(DistanceToSO3(D), 0.08835, 1e-5);
  Matrix4d DT;
  DT << 1.0, 0.0, 0.0, 1.2, 0.0, 0.1, -0.95, 1.5, 0.0, 1.0, 0.1, -0.9, 0.0, 0.0, 0.1, 0.98;
  EXPECT_NEAR(DistanceToSE3(DT), 0.134931, 1e-6);
}

// Book: DistanceToSE3 = || [R^T R, 0; bottom row of T] - I ||_F. A wrong bottom row counts once.
TEST(RigidBodyMotions, DistanceToSE3CountsTheBottomRowOnce) {
  Matrix4d T = Matrix4d::Identity();
  T.topRightCorner<3, 1>() << 1, 2, 3;
  EXPECT_EQ(DistanceToSE3(T), 0.0);
  T(3, 0) = 0.3;
  T(3, 3) = 1.4;
  EXPECT_NEAR(DistanceToSE3(T), std::sqrt(0.09 + 0.16), 1e-15);
}

// ---- identities ----------------------------------------------------------------------------

TEST(RigidBodyMotions, ExpLogRoundTripRandom) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const Matrix4d T = RandomTransform(rng);
    const Matrix4d logT = MatrixLog6(T);
    EXPECT_LT(MaxDiff(MatrixExp6(logT), T), 1e-12);
    // the logarithm's rotation angle lies in [0, pi]
    EXPECT_LE(so3ToVec(logT.topLeftCorner<3, 3>()).norm(), M_PI + 1e-12);
    const Vector6d V = RandomTwist(rng, 1.0);  // |omega| < sqrt(3) < pi: log(exp) is the identity
    EXPECT_LT(MaxDiff(se3ToVec(MatrixLog6(MatrixExp6(VecTose3(V)))), V), 1e-12);
  }
}

// Rotation angles near 0 and near pi: log(exp([w] theta)) = [w] theta to relative precision.
TEST(RigidBodyMotions, MatrixLog3PreciseNearZeroAndPi) {
  std::mt19937 rng(2);
  for (double theta : {1e-12, 1e-9, 1e-7, 1e-5, 1e-3, 0.5, 2.0, M_PI - 1e-3, M_PI - 1e-5, M_PI - 1e-7, M_PI - 1e-9}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Vector3d w = RandomTwist(rng).head<3>().normalized();
      const Matrix3d R = MatrixExp3(VecToso3(w * theta));
      const Vector3d wt = so3ToVec(MatrixLog3(R));
      EXPECT_LT((wt - w * theta).norm(), 1e-9 * theta) << "theta " << theta;
    }
  }
  // exactly pi: the axis up to sign
  for (const Vector3d& w : {Vector3d(1, 0, 0), Vector3d(0, 1, 0), Vector3d(0, 0, 1), Vector3d(Vector3d(1, 2, -2) / 3.0)}) {
    const Matrix3d R = MatrixExp3(VecToso3(w * M_PI));
    const Vector3d wt = so3ToVec(MatrixLog3(R));
    EXPECT_NEAR(wt.norm(), M_PI, 1e-12);
    EXPECT_NEAR(std::abs(wt.normalized().dot(w)), 1.0, 1e-12);
    EXPECT_LT(MaxDiff(MatrixExp3(VecToso3(wt)), R), 1e-12);
  }
}

TEST(RigidBodyMotions, MatrixLog6PreciseForSmallMotions) {
  std::mt19937 rng(3);
  for (double scale : {1e-10, 1e-7, 1e-4}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Vector6d V = RandomTwist(rng, scale);
      EXPECT_LT((se3ToVec(MatrixLog6(MatrixExp6(VecTose3(V)))) - V).norm(), 1e-9 * V.norm()) << scale;
    }
  }
}

// Rodrigues (3.51) against the power series of exp, and R in SO(3).
TEST(RigidBodyMotions, MatrixExp3MatchesSeries) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 50; ++trial) {
    const Matrix3d W = VecToso3(RandomTwist(rng, 2).head<3>());
    Matrix3d series = Matrix3d::Identity(), term = Matrix3d::Identity();
    for (int k = 1; k < 40; ++k) {
      term = term * W / k;
      series += term;
    }
    const Matrix3d R = MatrixExp3(W);
    EXPECT_LT(MaxDiff(R, series), 1e-13);
    EXPECT_LT(MaxDiff(R.transpose() * R, Matrix3d::Identity()), 1e-14);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
  }
}

TEST(RigidBodyMotions, MatrixExp6MatchesSeries) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    const Matrix4d X = VecTose3(RandomTwist(rng, 2));
    Matrix4d series = Matrix4d::Identity(), term = Matrix4d::Identity();
    for (int k = 1; k < 40; ++k) {
      term = term * X / k;
      series += term;
    }
    EXPECT_LT(MaxDiff(MatrixExp6(X), series), 1e-12);
  }
}

// ExpScrew (the joint helper's form) equals MatrixExp6 for unit revolute and prismatic screws,
// including axes that do not pass through the origin.
TEST(RigidBodyMotions, ExpScrewEqualsMatrixExp6) {
  std::mt19937 rng(6);
  for (int trial = 0; trial < 50; ++trial) {
    const Vector3d w = RandomTwist(rng).head<3>().normalized();
    const Vector3d q = RandomTwist(rng).tail<3>();
    const double h = trial % 3 == 0 ? 0.0 : 0.3;
    const Vector6d S = ScrewToAxis(q, w, h);
    const double theta = 4 * (RandomTwist(rng)[0]);
    const SE3 X = ExpScrew(S, theta);
    EXPECT_LT(MaxDiff(X.matrix(), MatrixExp6(VecTose3(S * theta))), 1e-13);
    Vector6d P;
    P << Vector3d::Zero(), w;
    EXPECT_LT(MaxDiff(ExpScrew(P, theta).matrix(), MatrixExp6(VecTose3(P * theta))), 1e-15);
  }
}

// [Ad_T] is a homomorphism, matches the SE3 fast forms, and [ad_V] W = the Lie bracket
// [V][W] - [W][V]; Ad_T [V] = T [V] T^-1.
TEST(RigidBodyMotions, AdjointIdentities) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Matrix4d T1 = RandomTransform(rng), T2 = RandomTransform(rng);
    const Vector6d V = RandomTwist(rng), W = RandomTwist(rng);
    EXPECT_LT(MaxDiff(Adjoint(T1 * T2), Adjoint(T1) * Adjoint(T2)), 1e-13);
    EXPECT_LT(MaxDiff(Adjoint(TransInv(T1)), Adjoint(T1).inverse()), 1e-12);
    EXPECT_LT(MaxDiff(VecTose3(Adjoint(T1) * V), T1 * VecTose3(V) * TransInv(T1)), 1e-13);
    const SE3 X(T1);
    EXPECT_LT(MaxDiff(X.Ad(V), Adjoint(T1) * V), 1e-14);
    EXPECT_LT(MaxDiff(X.AdInv(V), Adjoint(TransInv(T1)) * V), 1e-13);
    EXPECT_LT(MaxDiff(X.AdT(V), Adjoint(T1).transpose() * V), 1e-13);
    EXPECT_LT(MaxDiff(X.AdInvT(V), Adjoint(TransInv(T1)).transpose() * V), 1e-13);
    EXPECT_LT(MaxDiff(X.inverse().matrix(), T1.inverse()), 1e-13);
    const Matrix4d bracket = VecTose3(V) * VecTose3(W) - VecTose3(W) * VecTose3(V);
    EXPECT_LT(MaxDiff(VecTose3(ad(V) * W), bracket), 1e-14);
    EXPECT_LT(MaxDiff(ad(V, W), ad(V) * W), 1e-15);
    EXPECT_LT(MaxDiff(adT(V, W), ad(V).transpose() * W), 1e-15);
  }
}

TEST(RigidBodyMotions, AxisAngAndScrewToAxis) {
  std::mt19937 rng(8);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector3d w = RandomTwist(rng).head<3>();
    Vector3d omghat;
    double theta;
    AxisAng3(w, omghat, theta);
    EXPECT_LT(MaxDiff(omghat * theta, w), 1e-15);
    EXPECT_NEAR(omghat.norm(), 1.0, 1e-15);
    // a pure translation: theta = |v|
    Vector6d P, S;
    P << 0, 0, 0, w;
    AxisAng6(P, S, theta);
    EXPECT_NEAR(theta, w.norm(), 1e-15);
    EXPECT_NEAR(S.tail<3>().norm(), 1.0, 1e-15);
    // ScrewToAxis: v = -s x q + h s; a point on the axis has zero velocity for h = 0
    const Vector3d s = omghat, q = RandomTwist(rng).tail<3>();
    const Vector6d A = ScrewToAxis(q, s, 0.0);
    EXPECT_LT((A.tail<3>() + A.head<3>().cross(q)).norm(), 1e-15);  // v + w x q = 0
  }
  Vector3d omghat;
  double theta;
  AxisAng3(Vector3d::Zero(), omghat, theta);
  EXPECT_EQ(theta, 0.0);
  EXPECT_EQ(omghat.norm(), 0.0);
}

TEST(RigidBodyMotions, ProjectToSO3IsClosestRotation) {
  std::mt19937 rng(9);
  std::normal_distribution<double> N(0, 0.05);
  for (int trial = 0; trial < 20; ++trial) {
    const Matrix3d R = test::RandomRotation(rng);
    Matrix3d noisy = R;
    for (int k = 0; k < 9; ++k) noisy(k / 3, k % 3) += N(rng);
    const Matrix3d P = ProjectToSO3(noisy);
    EXPECT_LT(DistanceToSO3(P), 1e-14);
    EXPECT_NEAR(P.determinant(), 1.0, 1e-14);
    // closer to the noisy matrix than the original rotation (it is the Frobenius minimiser)
    EXPECT_LE((P - noisy).norm(), (R - noisy).norm() + 1e-15);
  }
  // a reflection projects to a proper rotation
  const Matrix3d reflect = Eigen::Vector3d(1, 1, -1).asDiagonal();
  EXPECT_NEAR(ProjectToSO3(reflect).determinant(), 1.0, 1e-14);
  EXPECT_GT(DistanceToSO3(reflect), 1.0);
}

TEST(RigidBodyMotions, RpyToRotation) {
  // URDF: R = Rz(yaw) Ry(pitch) Rx(roll), each the exponential of a coordinate axis
  const double r = 0.3, p = -1.1, y = 2.5;
  const Matrix3d R = MatrixExp3(VecToso3(Vector3d::UnitZ() * y)) * MatrixExp3(VecToso3(Vector3d::UnitY() * p)) *
                     MatrixExp3(VecToso3(Vector3d::UnitX() * r));
  EXPECT_LT(MaxDiff(RpyToRotation(r, p, y), R), 1e-15);
}

}  // namespace
}  // namespace chaindyn
