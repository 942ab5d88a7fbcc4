#include "core/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "core/rigid_body_motions.hpp"

namespace chaindyn {
namespace {

std::string ArgumentOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidArgument& e) { return e.argument(); }
  return "no throw";
}

// Book code library examples.
TEST(TimeScaling, BookExamples) {
  EXPECT_NEAR(CubicTimeScaling(2, 0.6), 0.216, 1e-15);
  EXPECT_NEAR(QuinticTimeScaling(2, 0.6), 0.16308, 1e-15);
}

TEST(TimeScaling, BoundaryConditions) {
  for (double Tf : {0.1, 1.0, 7.5}) {
    for (int method : {3, 5}) {
      const TimeScalingSample a = TimeScaling(method, Tf, 0.0), b = TimeScaling(method, Tf, Tf);
      EXPECT_EQ(a.s, 0.0);
      EXPECT_EQ(b.s, 1.0);
      EXPECT_EQ(a.sd, 0.0);
      EXPECT_EQ(b.sd, 0.0);
      // the limits from inside the interval
      const double e = 1e-9 * Tf;
      EXPECT_NEAR(TimeScaling(method, Tf, e).sd, 0.0, 1e-8 / Tf);
      EXPECT_NEAR(TimeScaling(method, Tf, Tf - e).sd, 0.0, 1e-8 / Tf);
      if (method == 5) {
        EXPECT_NEAR(TimeScaling(5, Tf, e).sdd, 0.0, 1e-7 / (Tf * Tf));
        EXPECT_NEAR(TimeScaling(5, Tf, Tf - e).sdd, 0.0, 1e-7 / (Tf * Tf));
      } else {
        // the cubic starts and stops with a jump in acceleration: +-6 / Tf^2
        EXPECT_NEAR(TimeScaling(3, Tf, e).sdd, 6 / (Tf * Tf), 1e-6 / (Tf * Tf));
        EXPECT_NEAR(TimeScaling(3, Tf, Tf - e).sdd, -6 / (Tf * Tf), 1e-6 / (Tf * Tf));
      }
      // symmetric: s(Tf - t) = 1 - s(t), and s(Tf / 2) = 1/2 with the peak velocity there
      EXPECT_NEAR(TimeScaling(method, Tf, 0.3 * Tf).s + TimeScaling(method, Tf, 0.7 * Tf).s, 1.0, 1e-15);
      EXPECT_NEAR(TimeScaling(method, Tf, Tf / 2).s, 0.5, 1e-15);
      EXPECT_NEAR(TimeScaling(method, Tf, Tf / 2).sd, (method == 3 ? 1.5 : 1.875) / Tf, 1e-14 / Tf);  // 9.2.2.1
      // clamped outside [0, Tf]
      EXPECT_EQ(TimeScaling(method, Tf, -1.0).s, 0.0);
      EXPECT_EQ(TimeScaling(method, Tf, 2 * Tf).s, 1.0);
      EXPECT_EQ(TimeScaling(method, Tf, 2 * Tf).sd, 0.0);
      EXPECT_EQ(TimeScaling(method, Tf, -1.0).sdd, 0.0);
    }
  }
}

// sdot and sddot against central differences of s and sdot.
TEST(TimeScaling, DerivativesMatchFiniteDifferences) {
  const double Tf = 2.3, h = 1e-6;
  for (int method : {3, 5}) {
    for (double t = 0.05; t < Tf - 0.05; t += 0.1) {
      const TimeScalingSample x = TimeScaling(method, Tf, t);
      const TimeScalingSample p = TimeScaling(method, Tf, t + h), m = TimeScaling(method, Tf, t - h);
      EXPECT_NEAR(x.sd, (p.s - m.s) / (2 * h), 1e-9);
      EXPECT_NEAR(x.sdd, (p.sd - m.sd) / (2 * h), 1e-8);
      EXPECT_GE(x.s, 0.0);
      EXPECT_LE(x.s, 1.0);
      EXPECT_GE(x.sd, 0.0);  // monotone
    }
  }
  EXPECT_NEAR(CubicTimeScaling(2.3, 0.7), TimeScaling(3, 2.3, 0.7).s, 0.0);
  EXPECT_NEAR(QuinticTimeScaling(2.3, 0.7), TimeScaling(5, 2.3, 0.7).s, 0.0);
}

TEST(JointTrajectory, BookExample) {
  VectorXd start(8), end(8);
  start << 1, 0, 0, 1, 1, 0.2, 0, 1;
  end << 1.2, 0.5, 0.6, 1.1, 2, 2, 0.9, 1;
  MatrixXd expected(6, 8);
  expected << 1, 0, 0, 1, 1, 0.2, 0, 1,                         //
      1.0208, 0.052, 0.0624, 1.0104, 1.104, 0.3872, 0.0936, 1,  //
      1.0704, 0.176, 0.2112, 1.0352, 1.352, 0.8336, 0.3168, 1,  //
      1.1296, 0.324, 0.3888, 1.0648, 1.648, 1.3664, 0.5832, 1,  //
      1.1792, 0.448, 0.5376, 1.0896, 1.896, 1.8128, 0.8064, 1,  //
      1.2, 0.5, 0.6, 1.1, 2, 2, 0.9, 1;
  const MatrixXd traj = JointTrajectory(start, end, 4, 6, 3);
  ASSERT_EQ(traj.rows(), 6);
  ASSERT_EQ(traj.cols(), 8);
  EXPECT_LT((traj - expected).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(JointTrajectory, QuinticRowsAndEndpoints) {
  const Eigen::Vector3d a(0.1, -2, 3), b(1.5, 0.5, -1);
  const MatrixXd traj = JointTrajectory(a, b, 3.0, 31, 5);
  EXPECT_EQ((traj.row(0).transpose() - a).norm(), 0.0);
  EXPECT_LT((traj.row(30).transpose() - b).norm(), 1e-15);
  for (int i = 0; i < 31; ++i) {
    const double s = QuinticTimeScaling(3.0, 0.1 * i);
    EXPECT_LT((traj.row(i).transpose() - (a + s * (b - a))).norm(), 1e-14);
  }
  // N = 2: just the endpoints
  const MatrixXd two = JointTrajectory(a, b, 1.0, 2, 3);
  EXPECT_EQ(two.rows(), 2);
  EXPECT_LT((two.row(1).transpose() - b).norm(), 1e-15);
}

Matrix4d BookXstart() {
  Matrix4d X;
  X << 1, 0, 0, 1, 0, 1, 0, 0, 0, 0, 1, 1, 0, 0, 0, 1;
  return X;
}
Matrix4d BookXend() {
  Matrix4d X;
  X << 0, 0, 1, 0.1, 1, 0, 0, 0, 0, 1, 0, 4.1, 0, 0, 0, 1;
  return X;
}

// Book code library ScrewTrajectory example (printed to 3 decimals).
TEST(ScrewTrajectory, BookExample) {
  const std::vector<Matrix4d> traj = ScrewTrajectory(BookXstart(), BookXend(), 5, 4, 3);
  ASSERT_EQ(traj.size(), 4u);
  Matrix4d x1, x2;
  x1 << 0.904, -0.25, 0.346, 0.441, 0.346, 0.904, -0.25, 0.529, -0.25, 0.346, 0.904, 1.601, 0, 0, 0, 1;
  x2 << 0.346, -0.25, 0.904, -0.117, 0.904, 0.346, -0.25, 0.473, -0.25, 0.904, 0.346, 3.274, 0, 0, 0, 1;
  EXPECT_LT((traj[0] - BookXstart()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((traj[1] - x1).cwiseAbs().maxCoeff(), 5e-4);
  EXPECT_LT((traj[2] - x2).cwiseAbs().maxCoeff(), 5e-4);
  EXPECT_LT((traj[3] - BookXend()).cwiseAbs().maxCoeff(), 1e-14);
}

// Book code library CartesianTrajectory example (method 5, printed to 3 decimals).
TEST(CartesianTrajectory, BookExample) {
  const std::vector<Matrix4d> traj = CartesianTrajectory(BookXstart(), BookXend(), 5, 4, 5);
  ASSERT_EQ(traj.size(), 4u);
  Matrix4d x1, x2;
  x1 << 0.937, -0.214, 0.277, 0.811, 0.277, 0.937, -0.214, 0, -0.214, 0.277, 0.937, 1.651, 0, 0, 0, 1;
  x2 << 0.277, -0.214, 0.937, 0.289, 0.937, 0.277, -0.214, 0, -0.214, 0.937, 0.277, 3.449, 0, 0, 0, 1;
  EXPECT_LT((traj[0] - BookXstart()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((traj[1] - x1).cwiseAbs().maxCoeff(), 5e-4);
  EXPECT_LT((traj[2] - x2).cwiseAbs().maxCoeff(), 5e-4);
  EXPECT_LT((traj[3] - BookXend()).cwiseAbs().maxCoeff(), 1e-14);
}

// The book's examples at every sample against closed forms derived by hand, to 1e-12.
// R_end = [0 0 1; 1 0 0; 0 1 0] is the rotation by 2 pi / 3 about w = (1, 1, 1) / sqrt(3), and
// R_start = I, so both paths turn by phi(s) = 2 pi s / 3 about w (Rodrigues, book 3.51):
//   R(s) = I + sin(phi) [w] + (1 - cos(phi)) [w]^2.
// Cartesian (9.6-9.7): p(s) = p_start + s (p_end - p_start).
// Screw (9.5): a screw motion about the axis through a point q0 along w with pitch h (book
// 3.3.2.2): p(s) = p_start + (I - R(s)) q0 + h phi(s) w, where h (2 pi / 3) = w . dp takes the
// component of dp = p_end - p_start along w, and q0 (perpendicular to w) solves
// (I - R_end) q0 = dp - (w . dp) w.
Matrix3d BookRotation(double s) {
  const Vector3d w = Vector3d::Ones().normalized();
  Matrix3d W;
  W << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  const double phi = 2 * M_PI / 3 * s;
  return Matrix3d::Identity() + std::sin(phi) * W + (1 - std::cos(phi)) * W * W;
}

TEST(ScrewTrajectory, BookExampleClosedFormAtEverySample) {
  const Vector3d w = Vector3d::Ones().normalized();
  const Vector3d ps(1, 0, 1), pe(0.1, 0, 4.1), dp = pe - ps;
  ASSERT_LT((BookRotation(1) - BookXend().topLeftCorner<3, 3>()).norm(), 1e-15);
  const double along = w.dot(dp);  // h phi(1)
  const Matrix3d A = Matrix3d::Identity() - BookRotation(1);
  const Vector3d rhs = dp - along * w;
  // q0 = the least-norm solution (the perpendicular foot): A is singular along w only
  const Vector3d q0 = A.completeOrthogonalDecomposition().solve(rhs);
  ASSERT_LT((A * q0 - rhs).norm(), 1e-14);
  for (int method : {3, 5}) {
    for (int N : {4, 11}) {
      const double Tf = 5;
      const std::vector<Matrix4d> traj = ScrewTrajectory(BookXstart(), BookXend(), Tf, N, method);
      ASSERT_EQ(traj.size(), static_cast<size_t>(N));
      for (int i = 0; i < N; ++i) {
        const double tau = static_cast<double>(i) / (N - 1);
        const double s = method == 3 ? 3 * tau * tau - 2 * tau * tau * tau
                                     : 10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5);
        Matrix4d X = Matrix4d::Identity();
        X.topLeftCorner<3, 3>() = BookRotation(s);
        X.topRightCorner<3, 1>() = ps + (Matrix3d::Identity() - BookRotation(s)) * q0 + s * along * w;
        EXPECT_LT((traj[i] - X).cwiseAbs().maxCoeff(), 1e-12) << "method " << method << " N " << N << " i " << i;
      }
    }
  }
}

TEST(CartesianTrajectory, BookExampleClosedFormAtEverySample) {
  const Vector3d ps(1, 0, 1), pe(0.1, 0, 4.1);
  for (int method : {3, 5}) {
    for (int N : {4, 11}) {
      const double Tf = 5;
      const std::vector<Matrix4d> traj = CartesianTrajectory(BookXstart(), BookXend(), Tf, N, method);
      ASSERT_EQ(traj.size(), static_cast<size_t>(N));
      for (int i = 0; i < N; ++i) {
        const double tau = static_cast<double>(i) / (N - 1);
        const double s = method == 3 ? 3 * tau * tau - 2 * tau * tau * tau
                                     : 10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5);
        Matrix4d X = Matrix4d::Identity();
        X.topLeftCorner<3, 3>() = BookRotation(s);
        X.topRightCorner<3, 1>() = ps + s * (pe - ps);
        EXPECT_LT((traj[i] - X).cwiseAbs().maxCoeff(), 1e-12) << "method " << method << " N " << N << " i " << i;
      }
    }
  }
}

// The one-s paths are the trajectories' samples.
TEST(ScrewPath, SamplesOfTheTrajectories) {
  for (int method : {3, 5}) {
    const std::vector<Matrix4d> screw = ScrewTrajectory(BookXstart(), BookXend(), 5, 7, method);
    const std::vector<Matrix4d> cart = CartesianTrajectory(BookXstart(), BookXend(), 5, 7, method);
    for (int i = 0; i < 7; ++i) {
      const double s = TimeScaling(method, 5, 5.0 * i / 6).s;
      EXPECT_LT((ScrewPath(BookXstart(), BookXend(), s) - screw[i]).cwiseAbs().maxCoeff(), 1e-15);
      EXPECT_LT((CartesianPath(BookXstart(), BookXend(), s) - cart[i]).cwiseAbs().maxCoeff(), 1e-15);
    }
  }
  EXPECT_EQ(ArgumentOf([] { ScrewPath(BookXstart(), BookXend(), NAN); }), "s");
  Matrix4d bad = BookXend();
  bad(3, 3) = 2;
  EXPECT_EQ(ArgumentOf([&] { CartesianPath(BookXstart(), bad, 0.5); }), "Xend");
}

// Properties with independent truths: the screw path has X_start^-1 X_i = exp(s_i [S theta]) with a
// fixed screw (so log(X_start^-1 X_i) is s_i times the full log); the Cartesian path moves the origin
// on the straight line and turns about the fixed axis of R_start^T R_end.
TEST(ScrewAndCartesianTrajectory, PathProperties) {
  const Matrix4d Xs = BookXstart(), Xe = BookXend();
  const int N = 11;
  const double Tf = 2;
  const std::vector<Matrix4d> screw = ScrewTrajectory(Xs, Xe, Tf, N, 5);
  const std::vector<Matrix4d> cart = CartesianTrajectory(Xs, Xe, Tf, N, 5);
  const Vector6d full = se3ToVec(MatrixLog6(TransInv(Xs) * Xe));
  const Vector3d wfull = so3ToVec(MatrixLog3(Xs.topLeftCorner<3, 3>().transpose() * Xe.topLeftCorner<3, 3>()));
  for (int i = 0; i < N; ++i) {
    const double s = QuinticTimeScaling(Tf, Tf * i / (N - 1));
    EXPECT_LT((se3ToVec(MatrixLog6(TransInv(Xs) * screw[i])) - s * full).norm(), 1e-12) << i;
    EXPECT_LT(DistanceToSE3(screw[i]), 1e-14);
    const Vector3d p = cart[i].topRightCorner<3, 1>();
    const Vector3d p_line = Xs.topRightCorner<3, 1>() + s * (Xe.topRightCorner<3, 1>() - Xs.topRightCorner<3, 1>());
    EXPECT_LT((p - p_line).norm(), 1e-14) << i;
    const Matrix3d Rrel = Xs.topLeftCorner<3, 3>().transpose() * cart[i].topLeftCorner<3, 3>();
    EXPECT_LT((so3ToVec(MatrixLog3(Rrel)) - s * wfull).norm(), 1e-12) << i;
    // same rotations on both paths; different origins in between (the screw path is not straight)
    EXPECT_LT((cart[i].topLeftCorner<3, 3>() - screw[i].topLeftCorner<3, 3>()).norm(), 1e-12);
  }
  EXPECT_GT((cart[5].topRightCorner<3, 1>() - screw[5].topRightCorner<3, 1>()).norm(), 0.1);
}

TEST(QuinticJointTrajectory, MatchesJointTrajectoryAndDerivatives) {
  const Eigen::Vector4d a(0.1, -2, 3, 0), b(1.5, 0.5, -1, 0);
  const double Tf = 1.7;
  const QuinticJointTrajectory traj(a, b, Tf);
  EXPECT_EQ(traj.dof(), 4);
  const MatrixXd rows = JointTrajectory(a, b, Tf, 18, 5);
  VectorXd q(4), qd(4), qdd(4), qp(4), qdp(4), qddp(4), qm(4), qdm(4), qddm(4);
  for (int i = 0; i < 18; ++i) {
    traj.Evaluate(Tf * i / 17, q, qd, qdd);
    EXPECT_LT((q - rows.row(i).transpose()).norm(), 1e-14);
  }
  const double h = 1e-6;
  for (double t = 0.05; t < Tf; t += 0.1) {
    traj.Evaluate(t, q, qd, qdd);
    traj.Evaluate(t + h, qp, qdp, qddp);
    traj.Evaluate(t - h, qm, qdm, qddm);
    EXPECT_LT((qd - (qp - qm) / (2 * h)).cwiseAbs().maxCoeff(), 1e-8);
    EXPECT_LT((qdd - (qdp - qdm) / (2 * h)).cwiseAbs().maxCoeff(), 1e-7);
  }
  // rest to rest, clamped outside [0, Tf]
  for (double t : {-5.0, 0.0}) {
    traj.Evaluate(t, q, qd, qdd);
    EXPECT_EQ((q - a).norm(), 0.0);
    EXPECT_EQ(qd.norm() + qdd.norm(), 0.0);
  }
  for (double t : {Tf, Tf + 3, static_cast<double>(INFINITY)}) {
    traj.Evaluate(t, q, qd, qdd);
    EXPECT_EQ((q - b).norm(), 0.0);
    EXPECT_EQ(qd.norm() + qdd.norm(), 0.0);
  }
}

// Cubic Hermite interpolation reproduces a cubic motion exactly (q, qd, qdd), whatever the sample
// times; it holds the ends outside them.
TEST(SampledJointTrajectory, ReproducesACubicMotion) {
  auto cubic = [](double t, int j) { return 0.3 * j - 1.1 * t + 0.7 * t * t - (0.2 + j) * t * t * t; };
  auto dcubic = [](double t, int j) { return -1.1 + 1.4 * t - 3 * (0.2 + j) * t * t; };
  auto ddcubic = [](double t, int j) { return 1.4 - 6 * (0.2 + j) * t; };
  const Eigen::Vector4d t(0, 0.3, 0.35, 1.2);
  MatrixXd q(4, 2), qd(4, 2);
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 2; ++j) {
      q(k, j) = cubic(t[k], j);
      qd(k, j) = dcubic(t[k], j);
    }
  const SampledJointTrajectory traj(t, q, qd);
  VectorXd a(2), b(2), c(2);
  for (double s = 0.01; s < 1.2; s += 0.037) {
    traj.Evaluate(s, a, b, c);
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(a[j], cubic(s, j), 1e-14);
      EXPECT_NEAR(b[j], dcubic(s, j), 1e-13);
      EXPECT_NEAR(c[j], ddcubic(s, j), 1e-11);
    }
  }
  traj.Evaluate(-1, a, b, c);
  EXPECT_EQ((a - q.row(0).transpose()).norm() + b.norm() + c.norm(), 0.0);
  traj.Evaluate(5, a, b, c);
  EXPECT_EQ((a - q.row(3).transpose()).norm() + b.norm() + c.norm(), 0.0);
  // velocities estimated from q alone: exact for a straight line
  MatrixXd line(4, 1);
  for (int k = 0; k < 4; ++k) line(k, 0) = 2 - 3 * t[k];
  const SampledJointTrajectory est(t, line);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(est.qd(k, 0), -3, 1e-13);
  EXPECT_EQ(ArgumentOf([&] { SampledJointTrajectory(Eigen::Vector4d(0, 1, 1, 2), q, qd); }), "t");
  EXPECT_EQ(ArgumentOf([&] { SampledJointTrajectory(t, q, qd.leftCols(1)); }), "qd");
  EXPECT_EQ(ArgumentOf([&] { SampledJointTrajectory(t, q.topRows(3)); }), "q");
}

TEST(Trajectory, BadArguments) {
  const Eigen::Vector2d a(0, 0), b(1, 1);
  EXPECT_EQ(ArgumentOf([] { CubicTimeScaling(0, 0.5); }), "Tf");
  EXPECT_EQ(ArgumentOf([] { QuinticTimeScaling(-1, 0.5); }), "Tf");
  EXPECT_EQ(ArgumentOf([] { QuinticTimeScaling(NAN, 0.5); }), "Tf");
  EXPECT_EQ(ArgumentOf([] { CubicTimeScaling(1, NAN); }), "t");
  EXPECT_EQ(ArgumentOf([] { TimeScaling(4, 1, 0.5); }), "method");
  EXPECT_EQ(ArgumentOf([&] { JointTrajectory(a, b, 0, 5, 3); }), "Tf");
  EXPECT_EQ(ArgumentOf([&] { JointTrajectory(a, b, 1, 1, 3); }), "N");
  EXPECT_EQ(ArgumentOf([&] { JointTrajectory(a, b, 1, 5, 4); }), "method");
  EXPECT_EQ(ArgumentOf([&] { JointTrajectory(a, Eigen::Vector3d(1, 1, 1), 1, 5, 3); }), "thetaend");
  EXPECT_EQ(ArgumentOf([&] { JointTrajectory(Eigen::Vector2d(NAN, 0), b, 1, 5, 3); }), "thetastart");
  EXPECT_EQ(ArgumentOf([&] { ScrewTrajectory(BookXstart(), BookXend(), 5, 0, 3); }), "N");
  EXPECT_EQ(ArgumentOf([&] { ScrewTrajectory(BookXstart(), BookXend(), 5, 4, 1); }), "method");
  EXPECT_EQ(ArgumentOf([&] { CartesianTrajectory(BookXstart(), BookXend(), -5, 4, 3); }), "Tf");
  Matrix4d bad = BookXend();
  bad(0, 0) = 0.5;
  EXPECT_EQ(ArgumentOf([&] { ScrewTrajectory(BookXstart(), bad, 5, 4, 3); }), "Xend");
  EXPECT_EQ(ArgumentOf([&] { CartesianTrajectory(bad, BookXend(), 5, 4, 3); }), "Xstart");
  EXPECT_EQ(ArgumentOf([&] { QuinticJointTrajectory(a, b, 0); }), "Tf");
  EXPECT_EQ(ArgumentOf([&] { QuinticJointTrajectory(a, Eigen::Vector3d(1, 1, 1), 1); }), "q_end");
}

}  // namespace
}  // namespace chaindyn
