#include "core/floating_base.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/bias_forces.hpp"
#include "core/energy.hpp"
#include "core/forward_dynamics.hpp"
#include "core/forward_kinematics.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/inverse_kinematics.hpp"
#include "core/jacobian.hpp"
#include "core/mass_matrix.hpp"
#include "core/rigid_body_motions.hpp"
#include "floating_models.hpp"

namespace chaindyn {
namespace {

double Rel(const MatrixXd& a, const MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

std::vector<Model> Models() { return {test::FloatingTree(7, 11), test::FloatingTree(12, 5), test::Quadruped()}; }

// One free rigid body against its own Newton-Euler equations written about the centre of mass:
//   a_c = vdot + wdot x c + w x (v + w x c)        (the CoM's acceleration, in {b})
//   f   = m (a_c - g_b),  n_c = I_c wdot + w x I_c w,  m_b = n_c + c x f
TEST(FloatingBase, FreeBodyIsItsOwnNewtonEuler) {
  std::mt19937 rng(7);
  ModelBuilder b("brick", "body");
  const SpatialInertia I = test::RandomInertia(rng);
  b.SetBaseInertia(I);
  b.SetFloating(true);
  const Model model = b.Build();
  ASSERT_EQ(model.nq(), 7);
  ASSERT_EQ(model.nv(), 6);
  Data data(model);
  for (int trial = 0; trial < 5; ++trial) {
    const VectorXd q = test::RandomConfiguration(model, rng);
    const Vector6d V = test::RandomVector(6, rng, 2), Vd = test::RandomVector(6, rng, 3);
    const Vector3d g(0.3, -1.0, -9.81);
    Loads loads;
    loads.gravity = g;
    const VectorXd F = InverseDynamics(model, data, q, V, Vd, loads);
    const Matrix3d R = BasePose(q).R;
    const Vector3d w = V.head<3>(), v = V.tail<3>(), wd = Vd.head<3>(), vd = Vd.tail<3>(), c = I.com;
    const Vector3d a_c = vd + wd.cross(c) + w.cross(v + w.cross(c));
    const Vector3d f = I.mass * (a_c - R.transpose() * g);
    const Vector3d n_c = I.inertia_com * wd + w.cross(I.inertia_com * w);
    Vector6d expected;
    expected << n_c + c.cross(f), f;
    EXPECT_LT(Rel(F, expected), 1e-13) << F.transpose() << "\n" << expected.transpose();
    // and forward dynamics inverts it, both ways
    EXPECT_LT(Rel(ForwardDynamics(model, data, q, V, F, loads), Vd), 1e-12);
    EXPECT_LT(Rel(ForwardDynamicsNaive(model, data, q, V, F, loads), Vd), 1e-12);
  }
}

TEST(FloatingBase, CrbaIsNvInverseDynamicsCalls) {
  std::mt19937 rng(3);
  for (const Model& model : Models()) {
    Data data(model);
    for (int trial = 0; trial < 3; ++trial) {
      const VectorXd q = test::RandomConfiguration(model, rng);
      const MatrixXd M = MassMatrix(model, data, q);
      const MatrixXd Mn = MassMatrixNaive(model, data, q);
      ASSERT_EQ(M.rows(), model.nv());
      EXPECT_LT(Rel(M, Mn), 1e-13) << model.name;
      EXPECT_LT(Rel(M, M.transpose()), 1e-15);
      // the root block: the whole robot's mass
      EXPECT_NEAR(M(3, 3), model.RobotMass(), 1e-12);
    }
  }
}

TEST(FloatingBase, AbaIsTheBooksNvPlusOneCallsAndCholesky) {
  std::mt19937 rng(4);
  for (const Model& model : Models()) {
    Data data(model);
    for (int trial = 0; trial < 3; ++trial) {
      const VectorXd q = test::RandomConfiguration(model, rng);
      const VectorXd qd = test::RandomVector(model.nv(), rng);
      const VectorXd tau = test::RandomVector(model.nv(), rng, 5);
      Loads loads = Loads::Of(model);
      loads.f_tip = test::RandomVector(6, rng);
      const VectorXd a = ForwardDynamics(model, data, q, qd, tau, loads);
      const VectorXd an = ForwardDynamicsNaive(model, data, q, qd, tau, loads);
      EXPECT_LT(Rel(a, an), 1e-10) << model.name;
      // ID(FD(tau)) = tau
      EXPECT_LT(Rel(InverseDynamics(model, data, q, qd, a, loads), tau), 1e-10);
      // tau of n entries: a zero root wrench
      VectorXd full = tau;
      full.head<6>().setZero();
      EXPECT_LT(Rel(ForwardDynamics(model, data, q, qd, tau.tail(model.dof()), loads),
                    ForwardDynamicsNaive(model, data, q, qd, full, loads)),
                1e-10);
    }
  }
}

// M qdd + b = tau, b = c + g + J^T F_tip, and the three bias terms add up.
TEST(FloatingBase, BiasTermsAddUp) {
  std::mt19937 rng(5);
  const Model model = test::FloatingTree(9, 2);
  Data data(model);
  const VectorXd q = test::RandomConfiguration(model, rng);
  const VectorXd qd = test::RandomVector(model.nv(), rng), qdd = test::RandomVector(model.nv(), rng);
  Loads loads = Loads::Of(model);
  loads.f_tip = test::RandomVector(6, rng);
  const VectorXd tau = InverseDynamics(model, data, q, qd, qdd, loads);
  const MatrixXd M = MassMatrix(model, data, q);
  const VectorXd c = VelQuadraticForces(model, data, q, qd);
  const VectorXd g = GravityForces(model, data, q, loads.gravity);
  const VectorXd JtF = EndEffectorForces(model, data, q, loads.f_tip);
  EXPECT_LT(Rel(M * qdd + c + g + JtF, tau), 1e-12);
  // J^T F_tip with the body Jacobian of the tip (6 x nv)
  const MatrixXd J = FrameJacobian(model, data, q, model.tip_frame, JacobianKind::kBody);
  EXPECT_LT(Rel(J.transpose() * loads.f_tip, JtF), 1e-12);
  // K = 1/2 qd^T M qd; the root link counts
  EXPECT_NEAR(KineticEnergy(model, data, q, qd), 0.5 * qd.dot(M * qd), 1e-12 * (1 + qd.dot(M * qd)));
}

// With the root at rest at the identity, the fixed robot's answers are the floating ones with
// the root's rows and columns removed.
TEST(FloatingBase, FixedIsFloatingAtRestAtTheIdentity) {
  std::mt19937 rng(6);
  for (const Model& floating : Models()) {
    const Model fixed = WithBase(floating, false);
    Data df(floating), dx(fixed);
    const int n = fixed.dof();
    const VectorXd qj = test::RandomVector(n, rng), qdj = test::RandomVector(n, rng), qddj = test::RandomVector(n, rng);
    VectorXd q = NeutralConfiguration(floating), qd = VectorXd::Zero(n + 6), qdd = VectorXd::Zero(n + 6);
    q.tail(n) = qj;
    qd.tail(n) = qdj;
    qdd.tail(n) = qddj;
    Loads loads = Loads::Of(fixed);
    loads.f_tip = test::RandomVector(6, rng);
    EXPECT_LT(Rel(InverseDynamics(floating, df, q, qd, qdd, loads).tail(n),
                  InverseDynamics(fixed, dx, qj, qdj, qddj, loads)),
              1e-13);
    EXPECT_LT(Rel(MassMatrix(floating, df, q).bottomRightCorner(n, n), MassMatrix(fixed, dx, qj)), 1e-13);
    EXPECT_LT(Rel(GravityForces(floating, df, q, loads.gravity).tail(n), GravityForces(fixed, dx, qj, loads.gravity)),
              1e-13);
    EXPECT_LT(Rel(VelQuadraticForces(floating, df, q, qd).tail(n), VelQuadraticForces(fixed, dx, qj, qdj)), 1e-13);
    for (JacobianKind kind : {JacobianKind::kSpace, JacobianKind::kBody}) {
      const MatrixXd Jf = FrameJacobian(floating, df, q, floating.tip_frame, kind);
      EXPECT_LT(Rel(Jf.rightCols(n), FrameJacobian(fixed, dx, qj, fixed.tip_frame, kind)), 1e-14);
    }
    FramesForwardKinematics(floating, df, q);
    FramesForwardKinematics(fixed, dx, qj);
    for (size_t f = 0; f < floating.frames.size(); ++f)
      EXPECT_LT(Rel(df.oMf[f].matrix(), dx.oMf[f].matrix()), 1e-15);
  }
}

// Poses in {s} are T_sb times the fixed robot's; a frame on the root link moves with it.
TEST(FloatingBase, ForwardKinematicsIsTheRootPoseTimesTheFixedOne) {
  std::mt19937 rng(8);
  const Model floating = test::Quadruped();
  const Model fixed = WithBase(floating, false);
  Data df(floating), dx(fixed);
  const VectorXd q = test::RandomConfiguration(floating, rng);
  FramesForwardKinematics(floating, df, q);
  FramesForwardKinematics(fixed, dx, q.tail(fixed.dof()));
  const SE3 Tsb = BasePose(q);
  for (size_t f = 0; f < floating.frames.size(); ++f)
    EXPECT_LT(Rel(df.oMf[f].matrix(), (Tsb * dx.oMf[f]).matrix()), 1e-14);
  const int imu = floating.FindFrame("imu");
  EXPECT_LT(Rel(FramePose(floating, df, q, imu), (Tsb * floating.frames[imu].placement).matrix()), 1e-15);
}

// J qd is the twist of the frame: finite differences of FK along q (+) qd t on the group.
TEST(FloatingBase, JacobiansAreFiniteDifferencesOfKinematicsOnTheGroup) {
  std::mt19937 rng(9);
  for (const Model& model : Models()) {
    Data data(model);
    const VectorXd q = test::RandomConfiguration(model, rng);
    const VectorXd qd = test::RandomVector(model.nv(), rng);
    const double h = 1e-6;
    VectorXd qp(model.nq()), qm(model.nq());
    IntegrateConfiguration(model, q, h * qd, qp);
    IntegrateConfiguration(model, q, -h * qd, qm);
    for (int f : {model.tip_frame, 0, 1}) {
      const SE3 Tp(FramePose(model, data, qp, f)), Tm(FramePose(model, data, qm, f)), T(FramePose(model, data, q, f));
      // body twist: log(T^-1 T(t)) / t; space twist: [Ad_T] of it (central differences)
      const Vector6d Vb = (se3ToVec(MatrixLog6((T.inverse() * Tp).matrix())) -
                           se3ToVec(MatrixLog6((T.inverse() * Tm).matrix()))) / (2 * h);
      const VectorXd Jb = FrameJacobian(model, data, q, f, JacobianKind::kBody) * qd;
      const VectorXd Js = FrameJacobian(model, data, q, f, JacobianKind::kSpace) * qd;
      EXPECT_LT(Rel(Jb, Vb), 1e-8) << model.name << " frame " << f;
      EXPECT_LT(Rel(Js, T.Ad(Vb)), 1e-8) << model.name << " frame " << f;
    }
  }
}

// The potential energy's gradient along any motion is the gravity forces' work:
//   dP/dt = g(q)^T qd  (finite differences on the group).
TEST(FloatingBase, GravityForcesAreThePotentialsGradient) {
  std::mt19937 rng(10);
  const Model model = test::FloatingTree(6, 9);
  Data data(model);
  const VectorXd q = test::RandomConfiguration(model, rng), qd = test::RandomVector(model.nv(), rng);
  const double h = 1e-6;
  VectorXd qp(model.nq()), qm(model.nq());
  IntegrateConfiguration(model, q, h * qd, qp);
  IntegrateConfiguration(model, q, -h * qd, qm);
  const double dP = (PotentialEnergy(model, data, qp, model.gravity) - PotentialEnergy(model, data, qm, model.gravity)) /
                    (2 * h);
  EXPECT_NEAR(GravityForces(model, data, q, model.gravity).dot(qd), dP, 1e-7 * (1 + std::abs(dP)));
}

TEST(FloatingBase, SizeErrorsNameTheArgumentAndTheLayout) {
  const Model model = test::Quadruped();
  Data data(model);
  const VectorXd q12 = VectorXd::Zero(12), q18 = VectorXd::Zero(18);
  try {
    InverseDynamics(model, data, q12, VectorXd::Zero(18), VectorXd::Zero(18));
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "q");
    EXPECT_STREQ(e.what(), "q has 12 entries; a floating solo12 takes 19: [p_x, p_y, p_z, q_w, q_x, q_y, q_z, 12 joints]");
  }
  VectorXd q = NeutralConfiguration(model);
  try {
    MassMatrix(model, data, q18);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "q");
  }
  try {
    ForwardDynamics(model, data, q, q12, q12);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "qd");
    EXPECT_STREQ(e.what(), "qd has 12 entries; a floating solo12 takes 18: [omega_x, omega_y, omega_z, v_x, v_y, v_z, "
                           "12 joint rates]");
  }
  try {
    ForwardDynamics(model, data, q, q18, VectorXd::Zero(13));
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "tau");
  }
  // a zero or non-finite quaternion: "q/3"
  q.segment<4>(3).setZero();
  for (double bad : {0.0, std::nan("")}) {
    q[3] = bad;
    try {
      FrameJacobian(model, data, q, 1, JacobianKind::kSpace);
      FAIL();
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(e.argument(), bad == 0 ? "q/3" : "q");
    }
    EXPECT_THROW(NormaliseBaseQuaternion(model, q), InvalidArgument);
  }
  // fixed models keep their messages
  const Model fixed = WithBase(model, false);
  Data dx(fixed);
  EXPECT_THROW(MassMatrix(fixed, dx, VectorXd::Zero(19)), InvalidArgument);
}

// An off-unit quaternion is used normalised, and reported.
TEST(FloatingBase, QuaternionIsNormalised) {
  std::mt19937 rng(12);
  const Model model = test::Quadruped();
  Data data(model);
  const VectorXd q = test::RandomConfiguration(model, rng), qd = test::RandomVector(18, rng);
  VectorXd q2 = q;
  q2.segment<4>(3) *= 1.3;
  EXPECT_FALSE(QuaternionOffUnit(model, q));
  EXPECT_TRUE(QuaternionOffUnit(model, q2));
  VectorXd q3 = q;
  q3.segment<4>(3) *= 1 + 5e-7;
  EXPECT_FALSE(QuaternionOffUnit(model, q3));
  const VectorXd tau = InverseDynamics(model, data, q, qd, qd);
  EXPECT_LT(Rel(InverseDynamics(model, data, q2, qd, qd), tau), 1e-14);
  EXPECT_TRUE(NormaliseBaseQuaternion(model, q2));
  EXPECT_NEAR(q2.segment<4>(3).norm(), 1, 1e-15);
  EXPECT_LT(Rel(q2, q), 1e-15);
  EXPECT_FALSE(NormaliseBaseQuaternion(model, q2));
}

TEST(FloatingBase, IntegrateAndDifferenceAreInverse) {
  std::mt19937 rng(13);
  const Model model = test::FloatingTree(4, 1);
  const VectorXd q = test::RandomConfiguration(model, rng), dq = test::RandomVector(model.nv(), rng);
  VectorXd q1(model.nq());
  IntegrateConfiguration(model, q, dq, q1);
  EXPECT_NEAR(q1.segment<4>(3).norm(), 1, 1e-15);
  EXPECT_LT(Rel(DifferenceConfiguration(model, q, q1), dq), 1e-12);
  // exp of a small rotation keeps it (no threshold below which it is dropped)
  Vector6d xi = Vector6d::Zero();
  xi[2] = 1e-9;
  EXPECT_NEAR(detail::ExpTwist(xi).R(1, 0), 1e-9, 1e-24);
  xi << 0.3, -0.2, 0.5, 0.1, 0.2, -0.4;
  EXPECT_LT(Rel(detail::ExpTwist(xi).matrix(), MatrixExp6(VecTose3(xi))), 1e-15);
}

// IK keeps the root where q0 puts it, or moves it with move_base.
TEST(FloatingBase, InverseKinematicsHoldsOrMovesTheRoot) {
  std::mt19937 rng(14);
  const Model model = test::Quadruped();
  Data data(model);
  const VectorXd q0 = test::RandomConfiguration(model, rng);
  VectorXd goal = q0;
  goal.tail(12) += 0.2 * test::RandomVector(12, rng);
  const int foot = model.FindFrame("foot0");
  const Matrix4d T = FramePose(model, data, goal, foot);
  IKOptions opt;
  opt.damping = 1e-6;
  const IKResult held = InverseKinematics(model, data, foot, T, q0, opt);
  ASSERT_TRUE(held.success);
  EXPECT_EQ(held.q.size(), 19);
  EXPECT_LT((held.q.head<7>() - q0.head<7>()).norm(), 1e-15);
  EXPECT_LT((FramePose(model, data, held.q, foot) - T).norm(), 1e-5);
  // a frame on the root link reaches a pose only if the root moves
  const int imu = model.FindFrame("imu");
  VectorXd moved = q0;
  IntegrateConfiguration(model, q0, 0.3 * test::RandomVector(18, rng), moved);
  const Matrix4d Ti = FramePose(model, data, moved, imu);
  EXPECT_FALSE(InverseKinematics(model, data, imu, Ti, q0, opt).success);
  opt.move_base = true;
  const IKResult free = InverseKinematics(model, data, imu, Ti, q0, opt);
  ASSERT_TRUE(free.success);
  EXPECT_NEAR(free.q.segment<4>(3).norm(), 1, 1e-12);
  EXPECT_LT((FramePose(model, data, free.q, imu) - Ti).norm(), 1e-5);
  // move_base on a fixed robot names the option
  const Model fixed = WithBase(model, false);
  Data dx(fixed);
  try {
    InverseKinematics(fixed, dx, foot, T, q0.tail(12), opt);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "move_base");
  }
}

}  // namespace
}  // namespace chaindyn
