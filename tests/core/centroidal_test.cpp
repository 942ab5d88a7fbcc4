#include "core/centroidal.hpp"

#include <gtest/gtest.h>

#include "core/forward_kinematics.hpp"
#include "core/mass_matrix.hpp"
#include "core/rigid_body_motions.hpp"
#include "floating_models.hpp"

namespace chaindyn {
namespace {

double Rel(const MatrixXd& a, const MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

// Every link's centre of mass in {s} and mass, the root link's included (at rest at the identity
// when fixed), from the frames' poses.
struct Points {
  std::vector<double> m;
  std::vector<Vector3d> c;
  std::vector<Matrix3d> R, Ic;
};
Points Bodies(const Model& model, Data& data, const VectorXd& q) {
  FramesForwardKinematics(model, data, q);
  Points P;
  const SE3 root = model.floating ? data.oMb : SE3();
  P.m.push_back(model.base_inertia.mass);
  P.c.push_back(root.transformPoint(model.base_inertia.com));
  P.R.push_back(root.R);
  P.Ic.push_back(model.base_inertia.inertia_com);
  for (int i = 0; i < model.dof(); ++i) {
    P.m.push_back(model.inertia[i].mass);
    P.c.push_back(data.oMi[i].transformPoint(model.inertia[i].com));
    P.R.push_back(data.oMi[i].R);
    P.Ic.push_back(model.inertia[i].inertia_com);
  }
  return P;
}

// h_G from the bodies' motion by central differences of FK along q (+) qd t:
//   l = sum m_i cdot_i,  k = sum (c_i - p_G) x m_i cdot_i + R_i I_c R_i^T omega_i,  [omega_i] = Rdot R^T
Vector6d MomentumByDifferences(const Model& model, Data& data, const VectorXd& q, const VectorXd& qd, Vector3d& pG) {
  const double h = 1e-6;
  VectorXd qp(model.nq()), qm(model.nq());
  IntegrateConfiguration(model, q, h * qd, qp);
  IntegrateConfiguration(model, q, -h * qd, qm);
  const Points P = Bodies(model, data, q), Pp = Bodies(model, data, qp), Pm = Bodies(model, data, qm);
  double m = 0;
  pG.setZero();
  for (size_t i = 0; i < P.m.size(); ++i) m += P.m[i], pG += P.m[i] * P.c[i];
  pG /= m;
  Vector6d hG = Vector6d::Zero();
  for (size_t i = 0; i < P.m.size(); ++i) {
    const Vector3d cd = (Pp.c[i] - Pm.c[i]) / (2 * h);
    const Vector3d w = so3ToVec((Pp.R[i] - Pm.R[i]) / (2 * h) * P.R[i].transpose());
    hG.tail<3>() += P.m[i] * cd;
    hG.head<3>() += (P.c[i] - pG).cross(P.m[i] * cd) + P.R[i] * P.Ic[i] * P.R[i].transpose() * w;
  }
  return hG;
}

std::vector<Model> Models() {
  Model fixed = WithBase(test::FloatingTree(8, 21), false);
  return {test::FloatingTree(8, 21), test::Quadruped(), fixed, WithBase(test::Quadruped(), false)};
}

TEST(Centroidal, MomentumIsTheBodiesMotion) {
  std::mt19937 rng(1);
  for (const Model& model : Models()) {
    Data data(model);
    const VectorXd q = test::RandomConfiguration(model, rng), qd = test::RandomVector(model.nv(), rng);
    Vector3d pG;
    const Vector6d hG = MomentumByDifferences(model, data, q, qd, pG);
    const CentroidalState& c = Centroidal(model, data, q, qd);
    EXPECT_NEAR(c.mass, model.RobotMass(), 1e-12);
    EXPECT_LT(Rel(c.com, pG), 1e-14);
    EXPECT_LT(Rel(c.momentum, hG), 1e-8) << model.name << (model.floating ? " floating" : " fixed");
    EXPECT_LT(Rel(c.matrix * qd, c.momentum), 1e-14);
    EXPECT_LT(Rel(c.com_velocity, hG.tail<3>() / c.mass), 1e-8);
    ASSERT_EQ(c.matrix.cols(), model.nv());
  }
}

// A_G column k is the momentum of the unit velocity e_k (the rows of the differences of h_G),
// and the bias is dh_G/dt along the motion with qdd = 0 (V_b and the joint rates constant:
// q(t) = q (+) qd t exactly).
TEST(Centroidal, MatrixAndBiasAreDifferencesOfTheMomentum) {
  std::mt19937 rng(2);
  for (const Model& model : Models()) {
    Data data(model);
    const VectorXd q = test::RandomConfiguration(model, rng), qd = test::RandomVector(model.nv(), rng);
    const MatrixXd A = Centroidal(model, data, q, qd).matrix;
    const Vector6d bias = data.centroidal.bias;
    Vector3d pG;
    for (int k = 0; k < model.nv(); ++k) {
      const VectorXd e = VectorXd::Unit(model.nv(), k);
      EXPECT_LT(Rel(A.col(k), MomentumByDifferences(model, data, q, e, pG)), 1e-8) << k;
    }
    const double h = 1e-5;
    VectorXd qp(model.nq()), qm(model.nq());
    IntegrateConfiguration(model, q, h * qd, qp);
    IntegrateConfiguration(model, q, -h * qd, qm);
    const Vector6d hp = Centroidal(model, data, qp, qd).momentum, hm = Centroidal(model, data, qm, qd).momentum;
    EXPECT_LT(Rel((hp - hm) / (2 * h), bias), 1e-8) << model.name << (model.floating ? " floating" : " fixed");
  }
}

// A floating robot's A_G is the root rows of M moved to {G}; its mass block is m 1.
TEST(Centroidal, FloatingMatrixIsTheRootRowsOfM) {
  std::mt19937 rng(3);
  const Model model = test::Quadruped();
  Data data(model);
  const VectorXd q = test::RandomConfiguration(model, rng), qd = test::RandomVector(model.nv(), rng);
  const CentroidalState c = Centroidal(model, data, q, qd);
  const MatrixXd M = MassMatrix(model, data, q);
  const SE3 Tsb = BasePose(q);
  const SE3 T_bG(Tsb.R.transpose(), Tsb.inverse().transformPoint(c.com));
  for (int k = 0; k < model.nv(); ++k)
    EXPECT_LT(Rel(c.matrix.col(k), T_bG.AdT(Vector6d(M.col(k).head<6>()))), 1e-13) << k;
  // the linear rows of the root columns: l_G = m R_sb v_b-part, i.e. A_G(3:6, 3:6) = m R_sb
  EXPECT_LT(Rel(c.matrix.block<3, 3>(3, 3), c.mass * Tsb.R), 1e-13);
}

}  // namespace
}  // namespace chaindyn
