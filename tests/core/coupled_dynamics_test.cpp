// The constrained dynamics on the independent coordinates (core/coupled_dynamics.hpp) against
// independent truths: the full tree's algorithms with G applied by hand, the kinetic energy's
// Hessian in qd, the Euler-Lagrange equations by finite differences, the Jacobian by
// differences of the frame pose, and the identity coupling against the plain algorithms.
#include "core/coupled_dynamics.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "core/bias_forces.hpp"
#include "core/energy.hpp"
#include "core/forward_dynamics.hpp"
#include "core/forward_kinematics.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/mass_matrix.hpp"
#include "core/rigid_body_motions.hpp"
#include "mimic_models.hpp"

namespace chaindyn {
namespace {

struct CoupledTree : ::testing::Test {
  Model model = test::RandomTree(7, 11);
  JointCoupling coupling{model, test::TreeMimics()};
  MatrixXd G = test::TreeMimicG();
  VectorXd o = test::TreeMimicOffset();
  CoupledData cd{model, coupling};
  Data full{model};
  std::mt19937 rng{21};
  VectorXd q = test::RandomVector(3, rng, 1.5), qd = test::RandomVector(3, rng, 1.0), qdd = test::RandomVector(3, rng, 2.0);
  Loads loads = [this] {
    Loads l = Loads::Of(model);
    l.f_tip << 0.3, -0.2, 0.1, 2.0, -1.0, 0.5;
    return l;
  }();
};

double RelErr(const MatrixXd& a, const MatrixXd& b) { return (a - b).norm() / std::max(1.0, b.norm()); }

TEST_F(CoupledTree, InverseDynamicsIsGTransposeOfTheFullTree) {
  const VectorXd tau = CoupledInverseDynamics(model, coupling, cd, q, qd, qdd, loads);
  const VectorXd by_hand = G.transpose() * InverseDynamics(model, full, G * q + o, G * qd, G * qdd, loads);
  EXPECT_LT(RelErr(tau, by_hand), 1e-12);
}

TEST_F(CoupledTree, MassMatrixIsGTMGAndTheKineticEnergyHessian) {
  const MatrixXd M = CoupledMassMatrix(model, coupling, cd, q);
  const MatrixXd by_hand = G.transpose() * MassMatrix(model, full, G * q + o) * G;
  EXPECT_LT(RelErr(M, by_hand), 1e-12);
  // K = 1/2 qd^T M qd is quadratic in qd: M_ab = K(e_a + e_b) - K(e_a) - K(e_b), M_aa = 2 K(e_a).
  const auto K = [&](const VectorXd& v) { return CoupledKineticEnergy(model, coupling, cd, q, v); };
  MatrixXd H(3, 3);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      const VectorXd ea = VectorXd::Unit(3, a), eb = VectorXd::Unit(3, b);
      H(a, b) = a == b ? 2 * K(ea) : K(ea + eb) - K(ea) - K(eb);
    }
  EXPECT_LT(RelErr(H, M), 1e-9);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(M).eigenvalues().minCoeff(), 0);
}

// tau = d/dt dL/dqd - dL/dq (+ J^T F_tip, absent here), L = K - P on the coupled coordinates,
// by central differences along q(t) = q + qd t + qdd t^2 / 2.
TEST_F(CoupledTree, InverseDynamicsSatisfiesEulerLagrange) {
  Loads gravity_only = Loads::Of(model);
  const auto L = [&](const VectorXd& qq, const VectorXd& vv) {
    const double K = CoupledKineticEnergy(model, coupling, cd, qq, vv);
    return K - PotentialEnergy(model, full, G * qq + o, gravity_only.gravity);
  };
  const auto p = [&](double t) {  // dL/dqd = M(q(t)) qd(t)
    const VectorXd qt = q + qd * t + 0.5 * qdd * t * t, vt = qd + qdd * t;
    return VectorXd(CoupledMassMatrix(model, coupling, cd, qt) * vt);
  };
  const double h = 1e-5;
  const VectorXd dpdt = (p(h) - p(-h)) / (2 * h);
  VectorXd dLdq(3);
  for (int a = 0; a < 3; ++a) {
    const VectorXd e = VectorXd::Unit(3, a) * h;
    dLdq[a] = (L(q + e, qd) - L(q - e, qd)) / (2 * h);
  }
  const VectorXd tau = CoupledInverseDynamics(model, coupling, cd, q, qd, qdd, gravity_only);
  EXPECT_LT(RelErr(dpdt - dLdq, tau), 1e-6) << (dpdt - dLdq).transpose() << " vs " << tau.transpose();
}

TEST_F(CoupledTree, BiasTermsSumToTheInverseDynamicsAtRest) {
  const VectorXd zero = VectorXd::Zero(3);
  const VectorXd c = CoupledVelQuadraticForces(model, coupling, cd, q, qd);
  const VectorXd g = CoupledGravityForces(model, coupling, cd, q, loads.gravity);
  const VectorXd jf = CoupledEndEffectorForces(model, coupling, cd, q, loads.f_tip);
  const VectorXd M_qdd = CoupledMassMatrix(model, coupling, cd, q) * qdd;
  const VectorXd tau = CoupledInverseDynamics(model, coupling, cd, q, qd, qdd, loads);
  EXPECT_LT(RelErr(M_qdd + c + g + jf, tau), 1e-12);
  // J^T F_tip = (J_body G)^T F_tip with the coupled body Jacobian of the tip frame
  const Matrix6Xd Jb = CoupledFrameJacobian(model, coupling, cd, q, model.tip_frame, JacobianKind::kBody);
  EXPECT_LT(RelErr(Jb.transpose() * loads.f_tip, jf), 1e-12);
}

TEST_F(CoupledTree, ForwardDynamicsInvertsInverseDynamics) {
  const VectorXd tau = test::RandomVector(3, rng, 5);
  const VectorXd acc = CoupledForwardDynamics(model, coupling, cd, q, qd, tau, loads);
  const VectorXd back = CoupledInverseDynamics(model, coupling, cd, q, qd, acc, loads);
  EXPECT_LT(RelErr(back, tau), 1e-10);
}

// Space Jacobian column a: [V_s] = (d/dq_a T_{0,f}) T_{0,f}^-1, the derivative by differences.
TEST_F(CoupledTree, JacobianMatchesDifferencesOfTheFramePose) {
  const int f = model.tip_frame;
  const Matrix6Xd Js = CoupledFrameJacobian(model, coupling, cd, q, f, JacobianKind::kSpace);
  const auto T = [&](const VectorXd& qq) {
    CoupledFramesForwardKinematics(model, coupling, cd, qq);
    return cd.full.oMf[f].matrix();
  };
  const double h = 1e-6;
  const Matrix4d Tinv = T(q).inverse();
  for (int a = 0; a < 3; ++a) {
    const VectorXd e = VectorXd::Unit(3, a) * h;
    const Matrix4d Vs = (T(q + e) - T(q - e)) / (2 * h) * Tinv;
    Vector6d col;
    col << Vs(2, 1), Vs(0, 2), Vs(1, 0), Vs(0, 3), Vs(1, 3), Vs(2, 3);
    EXPECT_LT((col - Js.col(a)).norm(), 1e-7) << "column " << a;
  }
}

TEST_F(CoupledTree, FramesFollowTheFullJointValues) {
  CoupledFramesForwardKinematics(model, coupling, cd, q);
  const VectorXd qf = G * q + o;
  EXPECT_LT((cd.q_full - qf).norm(), 1e-15);
  FramesForwardKinematics(model, full, qf);
  for (size_t k = 0; k < model.frames.size(); ++k)
    EXPECT_TRUE(cd.full.oMf[k].matrix().isApprox(full.oMf[k].matrix(), 1e-15));
}

TEST_F(CoupledTree, SizesAreTheIndependentCoordinates) {
  const VectorXd seven = VectorXd::Zero(7);
  try {
    CoupledInverseDynamics(model, coupling, cd, seven, qd, qdd, loads);
    FAIL() << "q of the full size accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "q");
    EXPECT_NE(std::string(e.what()).find("3 joints"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CoupledData(test::RandomTree(6, 1), coupling), InvalidArgument);
}

// The identity coupling answers exactly what the plain algorithms answer (ABA for FD).
TEST(CoupledDynamics, IdentityCouplingIsThePlainAlgorithms) {
  const Model model = test::RandomTree(6, 4);
  const JointCoupling id(model.dof());
  CoupledData cd(model, id);
  Data data(model);
  std::mt19937 rng(8);
  const VectorXd q = test::RandomVector(6, rng, 2), qd = test::RandomVector(6, rng, 1), v = test::RandomVector(6, rng, 3);
  const Loads loads = Loads::Of(model);
  EXPECT_EQ(CoupledInverseDynamics(model, id, cd, q, qd, v, loads), InverseDynamics(model, data, q, qd, v, loads));
  EXPECT_EQ(CoupledMassMatrix(model, id, cd, q), MassMatrix(model, data, q));
  EXPECT_EQ(CoupledForwardDynamics(model, id, cd, q, qd, v, loads), ForwardDynamics(model, data, q, qd, v, loads));
  EXPECT_EQ(CoupledFrameJacobian(model, id, cd, q, 1, JacobianKind::kBody),
            FrameJacobian(model, data, q, 1, JacobianKind::kBody));
}

// A mimic coupling over a massless follower stays regular (the leader carries mass); a
// massless independent coordinate is refused with the joint's name.
TEST(CoupledDynamics, SingularCoupledMassMatrixNamesTheJoint) {
  ModelBuilder b("massless", "base");
  JointSpec j;
  j.A = JointSpec::RevoluteAxis(Vector3d::UnitZ());
  j.name = "a";
  b.AddBody(j, SpatialInertia(1.0, Vector3d(0.5, 0, 0), Matrix3d::Identity() * 0.01), "A");
  j.name = "b";
  j.parent = 0;
  j.origin = SE3(Matrix3d::Identity(), Vector3d(1, 0, 0));
  b.AddBody(j, SpatialInertia(), "B");  // massless
  j.name = "c";
  j.parent = -1;
  b.AddBody(j, SpatialInertia(), "C");  // massless
  const Model model = b.Build();
  const VectorXd z2 = VectorXd::Zero(2), z1 = VectorXd::Zero(1);
  const JointCoupling ok(model, {{1, 0, 1.0, 0.0}, {2, 0, -1.0, 0.0}});  // b, c follow a
  CoupledData cd(model, ok);
  EXPECT_NO_THROW(CoupledForwardDynamics(model, ok, cd, z1, z1, z1, Loads::Of(model)));
  const JointCoupling bad(model, {{1, 0, 1.0, 0.0}});  // c independent and massless
  CoupledData cd2(model, bad);
  try {
    CoupledForwardDynamics(model, bad, cd2, z2, z2, z2, Loads::Of(model));
    FAIL() << "singular M accepted";
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("joint 'c'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace chaindyn
