#include "core/forward_kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/rigid_body_motions.hpp"
// GCC 12 reports a false -Wrestrict inside std::string's operator+ as inlined into
// test::RandomTree (GCC bug 105329).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrestrict"
#include "test_robots.hpp"
#pragma GCC diagnostic pop

namespace chaindyn {
namespace {

double MaxAbs(const MatrixXd& A) { return A.cwiseAbs().maxCoeff(); }

std::string ArgumentOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.argument();
  }
  return "no throw";
}

// Book code library, FKinBody / FKinSpace example (the 3-joint RRP-like chain of 4.1):
// theta = (pi/2, 3, pi) gives T = [0 1 0 -5; 1 0 0 4; 0 0 -1 1.68584073; 0 0 0 1].
TEST(ForwardKinematics, BookExamples) {
  Matrix4d M;
  M << -1, 0, 0, 0, 0, 1, 0, 6, 0, 0, -1, 2, 0, 0, 0, 1;
  Matrix6Xd Blist(6, 3), Slist(6, 3);
  Blist.col(0) << 0, 0, -1, 2, 0, 0;
  Blist.col(1) << 0, 0, 0, 0, 1, 0;
  Blist.col(2) << 0, 0, 1, 0, 0, 0.1;
  Slist.col(0) << 0, 0, 1, 4, 0, 0;
  Slist.col(1) << 0, 0, 0, 0, 1, 0;
  Slist.col(2) << 0, 0, -1, -6, 0, -0.1;
  const Eigen::Vector3d theta(M_PI / 2, 3, M_PI);
  Matrix4d T;
  T << 0, 1, 0, -5, 1, 0, 0, 4, 0, 0, -1, 1.68584073, 0, 0, 0, 1;
  EXPECT_LT(MaxAbs(FKinBody(M, Blist, theta) - T), 1e-8);
  EXPECT_LT(MaxAbs(FKinSpace(M, Slist, theta) - T), 1e-8);
}

// On the book's UR5-like chain the Model's FramePose equals FKinSpace and FKinBody with
// M = M_01 M_12 M_23 M_34, B_i = [Ad_{M^-1}] S_i.
TEST(ForwardKinematics, ModelMatchesBookChainForms) {
  const Model model = test::BookChain();
  Data data(model);
  Matrix6Xd Slist(6, 3);
  Slist.col(0) << 1, 0, 1, 0, 1, 0;
  Slist.col(1) << 0, 1, 0, -0.089, 0, 0;
  Slist.col(2) << 0, 1, 0, -0.089, 0, 0.425;
  Matrix4d M = Matrix4d::Identity();
  for (int i = 0; i < 3; ++i) M = M * model.M[i].matrix();
  M = M * model.frames[model.tip_frame].placement.matrix();
  EXPECT_LT(MaxAbs(FramePose(model, data, VectorXd::Zero(3), model.tip_frame) - M), 1e-15);
  Matrix6Xd Blist(6, 3);
  for (int i = 0; i < 3; ++i) Blist.col(i) = Adjoint(TransInv(M)) * Slist.col(i);
  std::mt19937 rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const VectorXd q = test::RandomVector(3, rng, M_PI);
    const Matrix4d T = FramePose(model, data, q, model.tip_frame);
    EXPECT_LT(MaxAbs(T - FKinSpace(M, Slist, q)), 1e-13);
    EXPECT_LT(MaxAbs(T - FKinBody(M, Blist, q)), 1e-13);
  }
}

// Planar 2R: tip = (L1 c1 + L2 c12, L1 s1 + L2 s12, 0), rotation about z by q1 + q2.
TEST(ForwardKinematics, PlanarTwoLinkClosedForm) {
  const double L1 = 0.7, L2 = 0.45;
  const Model model = test::PlanarArm({L1, L2}, {1.0, 1.0});
  Data data(model);
  std::mt19937 rng(2);
  for (int trial = 0; trial < 20; ++trial) {
    const VectorXd q = test::RandomVector(2, rng, M_PI);
    const Matrix4d T = FramePose(model, data, q, model.tip_frame);
    const double a = q[0] + q[1];
    EXPECT_NEAR(T(0, 3), L1 * std::cos(q[0]) + L2 * std::cos(a), 1e-15);
    EXPECT_NEAR(T(1, 3), L1 * std::sin(q[0]) + L2 * std::sin(a), 1e-15);
    EXPECT_NEAR(T(2, 3), 0.0, 1e-15);
    EXPECT_NEAR(T(0, 0), std::cos(a), 1e-15);
    EXPECT_NEAR(T(1, 0), std::sin(a), 1e-15);
  }
}

// On trees: T_{0,f} = prod over the path of M_{lambda(i),i} exp([A_i] q_i) (with MatrixExp6),
// and the space form prod exp([S_i] q_i) M_{0,f} with S_i = [Ad_{M_{0,i}}] A_i (book 4.1.1 on the path).
TEST(ForwardKinematics, RandomTreesMatchProductOfExponentials) {
  std::mt19937 rng(3);
  for (unsigned seed = 1; seed <= 8; ++seed) {
    const Model model = test::RandomTree(8, seed);
    Data data(model);
    const int n = model.dof();
    for (int trial = 0; trial < 5; ++trial) {
      const VectorXd q = test::RandomVector(n, rng, 3);
      FramesForwardKinematics(model, data, q);
      for (int f = 0; f < static_cast<int>(model.frames.size()); ++f) {
        std::vector<int> path;  // base to body
        for (int i = model.frames[f].body; i >= 0; i = model.parent[i]) path.insert(path.begin(), i);
        Matrix4d T_body = Matrix4d::Identity(), M0 = Matrix4d::Identity(), T_space = Matrix4d::Identity();
        for (int i : path) {
          T_body = T_body * model.M[i].matrix() * MatrixExp6(VecTose3(model.joints[i].A * q[i]));
          M0 = M0 * model.M[i].matrix();
          T_space = T_space * MatrixExp6(VecTose3(Adjoint(M0) * model.joints[i].A * q[i]));
        }
        const Matrix4d P = model.frames[f].placement.matrix();
        const Matrix4d T = FramePose(model, data, q, f);
        EXPECT_LT(MaxAbs(T - T_body * P), 1e-12) << "frame " << f;
        EXPECT_LT(MaxAbs(T - T_space * M0 * P), 1e-12) << "frame " << f;
        EXPECT_LT(MaxAbs(data.oMf[f].matrix() - T), 1e-15) << "frame " << f;
      }
    }
  }
}

// Every joint-motion kind of core/joint.hpp (axis +-x, +-y, +-z, general, off-origin screw,
// translation, non-unit A) against exp([A] q).
TEST(ForwardKinematics, EveryJointKindMatchesMatrixExp6) {
  ModelBuilder b("kinds");
  std::vector<Vector6d> axes;
  const auto add = [&](JointType type, const Vector6d& A) {
    JointSpec j;
    j.name = "j" + std::to_string(axes.size());
    j.type = type;
    j.parent = static_cast<int>(axes.size()) - 1;
    j.origin = SE3(RpyToRotation(0.1, 0.2, 0.3), Vector3d(0.1, -0.2, 0.3));
    j.A = A;
    b.AddBody(j, SpatialInertia(1.0, Vector3d::Zero(), Matrix3d::Identity()), "b" + std::to_string(axes.size()));
    axes.push_back(A);
  };
  Vector6d A;
  for (int k = 0; k < 3; ++k) {
    A.setZero();
    A[k] = 1;
    add(JointType::kRevolute, A);
    A[k] = -1;
    add(JointType::kContinuous, A);
  }
  A << Vector3d(1, 2, 2) / 3.0, Vector3d::Zero();
  add(JointType::kRevolute, A);
  A = ScrewToAxis(Vector3d(0.3, -0.1, 0.2), Vector3d(0, 0.6, 0.8), 0);  // axis off the origin
  add(JointType::kRevolute, A);
  A << 0, 0, 0, Vector3d(2, -1, 2) / 3.0;
  add(JointType::kPrismatic, A);
  A << 0, 0, 2.0, 0, 0, 0;  // non-unit: rotates 2 rad per unit of q
  add(JointType::kRevolute, A);
  A << 0, 0, 0, 0, 0.5, 0;  // non-unit prismatic
  add(JointType::kPrismatic, A);
  const Model model = b.Build();
  Data data(model);
  std::mt19937 rng(4);
  for (int trial = 0; trial < 10; ++trial) {
    const VectorXd q = test::RandomVector(model.dof(), rng, 3);
    ForwardKinematics(model, data, q);
    Matrix4d T = Matrix4d::Identity();
    for (int i = 0; i < model.dof(); ++i) {
      const Matrix4d Ti = model.M[i].matrix() * MatrixExp6(VecTose3(axes[i] * q[i]));
      EXPECT_LT(MaxAbs(data.T[i].matrix() - Ti), 1e-14) << "joint " << i;
      T = T * Ti;
      EXPECT_LT(MaxAbs(data.oMi[i].matrix() - T), 1e-13) << "joint " << i;
    }
  }
}

TEST(ForwardKinematics, BaseFrameAndZeroConfiguration) {
  const Model model = test::RandomTree(5, 9);
  Data data(model);
  EXPECT_EQ(model.frames[0].body, -1);
  std::mt19937 rng(5);
  EXPECT_EQ(MaxAbs(FramePose(model, data, test::RandomVector(5, rng, 2), 0) - Matrix4d::Identity()), 0.0);
  // q = 0: T_{0,i} = product of the M's
  FramesForwardKinematics(model, data, VectorXd::Zero(5));
  for (int i = 0; i < 5; ++i) {
    const int p = model.parent[i];
    const SE3 expected = p < 0 ? model.M[i] : data.oMi[p] * model.M[i];
    EXPECT_LT(MaxAbs(data.oMi[i].matrix() - expected.matrix()), 1e-15);
  }
}

TEST(ForwardKinematics, BadArguments) {
  const Model model = test::BookChain();
  Data data(model);
  EXPECT_EQ(ArgumentOf([&] { ForwardKinematics(model, data, VectorXd::Zero(4)); }), "q");
  EXPECT_EQ(ArgumentOf([&] { FramesForwardKinematics(model, data, Eigen::Vector3d(0, INFINITY, 0)); }), "q");
  EXPECT_EQ(ArgumentOf([&] { FramePose(model, data, VectorXd::Zero(3), 42); }), "frame");
  EXPECT_EQ(ArgumentOf([&] { FramePose(model, data, VectorXd::Zero(2), 1); }), "q");
  Matrix6Xd S = Matrix6Xd::Zero(6, 2);
  EXPECT_EQ(ArgumentOf([&] { FKinSpace(Matrix4d::Identity(), S, VectorXd::Zero(3)); }), "thetalist");
  EXPECT_EQ(ArgumentOf([&] { FKinBody(Matrix4d::Identity(), S, Eigen::Vector2d(NAN, 0)); }), "thetalist");
}

}  // namespace
}  // namespace chaindyn
