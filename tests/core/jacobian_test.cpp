#include "core/jacobian.hpp"

#include <gtest/gtest.h>

#include "core/forward_kinematics.hpp"
#include "core/rigid_body_motions.hpp"
// GCC 12 reports a false -Wrestrict inside std::string's operator+ as inlined into
// test::RandomTree (GCC bug 105329); the strings there are short literals plus numbers.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrestrict"
#include "test_robots.hpp"
#pragma GCC diagnostic pop

namespace chaindyn {
namespace {

double MaxAbs(const MatrixXd& A) { return A.cwiseAbs().maxCoeff(); }

// The book chain's home pose M = M_01 M_12 M_23 M_34 and its Slist (test_robots.hpp).
Matrix6Xd BookSlist() {
  Matrix6Xd S(6, 3);
  S.col(0) << 1, 0, 1, 0, 1, 0;
  S.col(1) << 0, 1, 0, -0.089, 0, 0;
  S.col(2) << 0, 1, 0, -0.089, 0, 0.425;
  return S;
}

// Book code library, JacobianSpace example.
TEST(JacobianSpace, BookExample) {
  Matrix6Xd Slist(6, 4);
  Slist.col(0) << 0, 0, 1, 0, 0.2, 0.2;
  Slist.col(1) << 1, 0, 0, 2, 0, 3;
  Slist.col(2) << 0, 1, 0, 0, 2, 1;
  Slist.col(3) << 1, 0, 0, 0.2, 0.3, 0.4;
  const Eigen::Vector4d theta(0.2, 1.1, 0.1, 1.2);
  Matrix6Xd expected(6, 4);
  expected << 0, 0.98006658, -0.09011564, 0.95749426,  //
      0, 0.19866933, 0.4445544, 0.28487557,             //
      1, 0, 0.89120736, -0.04528405,                    //
      0, 1.95218638, -2.21635216, -0.51161537,          //
      0.2, 0.43654132, -2.43712573, 2.77535713,         //
      0.2, 2.96026613, 3.23573065, 2.22512443;
  EXPECT_LT(MaxAbs(JacobianSpace(Slist, theta) - expected), 1e-8);
}

// Book code library, JacobianBody example.
TEST(JacobianBody, BookExample) {
  Matrix6Xd Blist(6, 4);
  Blist.col(0) << 0, 0, 1, 0, 0.2, 0.2;
  Blist.col(1) << 1, 0, 0, 2, 0, 3;
  Blist.col(2) << 0, 1, 0, 0, 2, 1;
  Blist.col(3) << 1, 0, 0, 0.2, 0.3, 0.4;
  const Eigen::Vector4d theta(0.2, 1.1, 0.1, 1.2);
  Matrix6Xd expected(6, 4);
  expected << -0.04528405, 0.99500417, 0, 1,  //
      0.74359313, 0.09304865, 0.36235775, 0,   //
      -0.66709716, 0.03617541, -0.93203909, 0, //
      2.32586047, 1.66809, 0.56410831, 0.2,    //
      -1.44321167, 2.94561275, 1.43306521, 0.3,//
      -2.06639565, 1.82881722, -1.58868628, 0.4;
  EXPECT_LT(MaxAbs(JacobianBody(Blist, theta) - expected), 1e-8);
}

// J_b = [Ad_{T_bs}] J_s for the same chain, with B_i = [Ad_{M^-1}] S_i (book 5.1.3).
TEST(JacobianBody, IsAdjointOfSpaceJacobian) {
  std::mt19937 rng(3);
  const Model model = test::BookChain();
  Data data(model);
  const Matrix6Xd Slist = BookSlist();
  const Matrix4d M = FramePose(model, data, VectorXd::Zero(3), model.tip_frame);
  Matrix6Xd Blist(6, 3);
  for (int i = 0; i < 3; ++i) Blist.col(i) = Adjoint(TransInv(M)) * Slist.col(i);
  for (int trial = 0; trial < 10; ++trial) {
    const VectorXd q = test::RandomVector(3, rng, 3);
    const Matrix4d T = FKinSpace(M, Slist, q);
    const Matrix6Xd Js = JacobianSpace(Slist, q), Jb = JacobianBody(Blist, q);
    EXPECT_LT(MaxAbs(Jb - Adjoint(TransInv(T)) * Js), 1e-12);
  }
}

// The book's chain functions and the Model function agree on the book chain.
TEST(FrameJacobian, AgreesWithBookFunctionsOnBookChain) {
  std::mt19937 rng(5);
  const Model model = test::BookChain();
  Data data(model);
  const Matrix6Xd Slist = BookSlist();
  const Matrix4d M = FramePose(model, data, VectorXd::Zero(3), model.tip_frame);
  Matrix6Xd Blist(6, 3);
  for (int i = 0; i < 3; ++i) Blist.col(i) = Adjoint(TransInv(M)) * Slist.col(i);
  for (int trial = 0; trial < 10; ++trial) {
    const VectorXd q = test::RandomVector(3, rng, 3);
    const Matrix6Xd Js = JacobianSpace(Slist, q), Jb = JacobianBody(Blist, q);
    EXPECT_LT(MaxAbs(FrameJacobian(model, data, q, model.tip_frame, JacobianKind::kSpace) - Js), 1e-12);
    EXPECT_LT(MaxAbs(FrameJacobian(model, data, q, model.tip_frame, JacobianKind::kBody) - Jb), 1e-12);
  }
}

// Column i by a central difference of the pose: T(q + h e_i) T(q - h e_i)^-1 = exp([S_i] 2h)
// (space) and T(q - h e_i)^-1 T(q + h e_i) = exp([B_i] 2h) (body); and the full twist V = J qd by a
// central difference along qd (second-order error).
void CheckAgainstFiniteDifferences(const Model& model, int frame, std::mt19937& rng) {
  Data data(model);
  const int n = model.dof();
  for (int trial = 0; trial < 5; ++trial) {
    const VectorXd q = test::RandomVector(n, rng, 2);
    const Matrix6Xd Js = FrameJacobian(model, data, q, frame, JacobianKind::kSpace);
    const Matrix6Xd Jb = FrameJacobian(model, data, q, frame, JacobianKind::kBody);
    const double h = 1e-4;
    for (int i = 0; i < n; ++i) {
      VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const Matrix4d Tp = FramePose(model, data, qp, frame), Tm = FramePose(model, data, qm, frame);
      const Vector6d Si = se3ToVec(MatrixLog6(Tp * TransInv(Tm))) / (2 * h);
      const Vector6d Bi = se3ToVec(MatrixLog6(TransInv(Tm) * Tp)) / (2 * h);
      EXPECT_LT((Js.col(i) - Si).cwiseAbs().maxCoeff(), 1e-8) << "space column " << i;
      EXPECT_LT((Jb.col(i) - Bi).cwiseAbs().maxCoeff(), 1e-8) << "body column " << i;
    }
    const VectorXd qd = test::RandomVector(n, rng, 1);
    const double s = 1e-5;
    const Matrix4d Tp = FramePose(model, data, q + s * qd, frame), Tm = FramePose(model, data, q - s * qd, frame);
    const Vector6d Vs = se3ToVec(MatrixLog6(Tp * TransInv(Tm))) / (2 * s);
    const Vector6d Vb = se3ToVec(MatrixLog6(TransInv(Tm) * Tp)) / (2 * s);
    EXPECT_LT((Js * qd - Vs).cwiseAbs().maxCoeff(), 1e-7);
    EXPECT_LT((Jb * qd - Vb).cwiseAbs().maxCoeff(), 1e-7);
  }
}

TEST(FrameJacobian, FiniteDifferencesBookChain) {
  std::mt19937 rng(11);
  const Model model = test::BookChain();
  CheckAgainstFiniteDifferences(model, model.tip_frame, rng);
}

TEST(FrameJacobian, FiniteDifferencesRandomTrees) {
  std::mt19937 rng(13);
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const Model model = test::RandomTree(7, seed);
    for (int frame = 0; frame < static_cast<int>(model.frames.size()); ++frame)
      CheckAgainstFiniteDifferences(model, frame, rng);
  }
}

// Columns of joints off the frame's path to the base are zero; on the path they are not.
TEST(FrameJacobian, ZeroColumnsOffThePath) {
  std::mt19937 rng(17);
  const Model model = test::RandomTree(9, 4);
  Data data(model);
  const VectorXd q = test::RandomVector(model.dof(), rng, 2);
  for (int frame = 0; frame < static_cast<int>(model.frames.size()); ++frame) {
    const int b = model.frames[frame].body;
    for (JacobianKind kind : {JacobianKind::kSpace, JacobianKind::kBody}) {
      const Matrix6Xd& J = FrameJacobian(model, data, q, frame, kind);
      for (int i = 0; i < model.dof(); ++i) {
        const bool on_path = b >= 0 && model.InSubtree(i, b);
        if (on_path)
          EXPECT_GT(J.col(i).norm(), 0.5) << "frame " << frame << " joint " << i;
        else
          EXPECT_EQ(J.col(i).norm(), 0.0) << "frame " << frame << " joint " << i;
      }
    }
  }
}

// A revolute joint's space column is (omega, -omega x p) for its axis through p (book 5.1.1);
// a prismatic joint's is (0, v). Planar 2R: J_s = [[0,0,1,0,0,0], [0,0,1, L1 s1, -L1 c1, 0]].
TEST(FrameJacobian, PlanarTwoLinkClosedForm) {
  const double L1 = 0.7, L2 = 0.45;
  const Model model = test::PlanarArm({L1, L2}, {1.0, 1.0});
  Data data(model);
  const Eigen::Vector2d q(0.4, -1.1);
  const Matrix6Xd& Js = FrameJacobian(model, data, q, model.tip_frame, JacobianKind::kSpace);
  Matrix6Xd expected(6, 2);
  expected.col(0) << 0, 0, 1, 0, 0, 0;
  expected.col(1) << 0, 0, 1, L1 * std::sin(q[0]), -L1 * std::cos(q[0]), 0;
  EXPECT_LT(MaxAbs(Js - expected), 1e-15);
  // Linear velocity of the tip point in the base: pdot = v_s + omega_s x p (5.1.1).
  const Eigen::Vector2d qd(0.3, 0.8);
  const Vector6d Vs = Js * qd;
  const Vector3d p = FramePose(model, data, q, model.tip_frame).topRightCorner<3, 1>();
  const Vector3d pdot = Vs.tail<3>() + Vs.head<3>().cross(p);
  const double c1 = std::cos(q[0]), s1 = std::sin(q[0]), c12 = std::cos(q[0] + q[1]), s12 = std::sin(q[0] + q[1]);
  EXPECT_NEAR(pdot.x(), -L1 * s1 * qd[0] - L2 * s12 * (qd[0] + qd[1]), 1e-14);
  EXPECT_NEAR(pdot.y(), L1 * c1 * qd[0] + L2 * c12 * (qd[0] + qd[1]), 1e-14);
  EXPECT_NEAR(pdot.z(), 0.0, 1e-15);
}

TEST(FrameJacobian, ParseKind) {
  EXPECT_EQ(ParseJacobianKind("space"), JacobianKind::kSpace);
  EXPECT_EQ(ParseJacobianKind("body"), JacobianKind::kBody);
  EXPECT_STREQ(JacobianKindName(JacobianKind::kBody), "body");
  try {
    ParseJacobianKind("world");
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "kind");
  }
}

TEST(FrameJacobian, BadArguments) {
  const Model model = test::BookChain();
  Data data(model);
  const auto arg = [&](auto f) -> std::string {
    try {
      f();
    } catch (const InvalidArgument& e) {
      return e.argument();
    }
    return "no throw";
  };
  EXPECT_EQ(arg([&] { FrameJacobian(model, data, VectorXd::Zero(2), 1, JacobianKind::kSpace); }), "q");
  EXPECT_EQ(arg([&] { FrameJacobian(model, data, Eigen::Vector3d(0, NAN, 0), 1, JacobianKind::kSpace); }), "q");
  EXPECT_EQ(arg([&] { FrameJacobian(model, data, VectorXd::Zero(3), 99, JacobianKind::kBody); }), "frame");
  EXPECT_EQ(arg([&] { FrameJacobian(model, data, VectorXd::Zero(3), -1, JacobianKind::kBody); }), "frame");
  EXPECT_EQ(arg([&] { JacobianSpace(BookSlist(), VectorXd::Zero(4)); }), "thetalist");
  EXPECT_EQ(arg([&] { JacobianBody(BookSlist(), VectorXd::Zero(2)); }), "thetalist");
}

}  // namespace
}  // namespace chaindyn
