#include "core/coupled_dynamics.hpp"

#include <string>

#include "core/bias_forces.hpp"
#include "core/checks.hpp"
#include "core/energy.hpp"
#include "core/forward_dynamics.hpp"
#include "core/forward_kinematics.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/mass_matrix.hpp"

namespace chaindyn {

CoupledData::CoupledData(const Model& model, const JointCoupling& coupling)
    : n(coupling.dof()),
      full(model),
      q_full(VectorXd::Zero(model.dof())),
      qd_full(VectorXd::Zero(model.dof())),
      qdd_full(VectorXd::Zero(model.dof())),
      tau(VectorXd::Zero(n)),
      M(MatrixXd::Zero(n, n)),
      bias(VectorXd::Zero(n)),
      qdd(VectorXd::Zero(n)),
      J(Matrix6Xd::Zero(6, n)),
      llt(n) {
  if (coupling.full_dof() != model.dof())
    throw InvalidArgument("coupling", "the joint coupling has " + std::to_string(coupling.full_dof()) +
                                          " joints, the model " + std::to_string(model.dof()));
}

namespace {

void CheckSizes(const Model& model, const JointCoupling& coupling, const CoupledData& data) {
  if (coupling.full_dof() != model.dof() || data.n != coupling.dof() || data.full.n != model.dof())
    throw InvalidArgument("coupling", "the joint coupling, the model and the workspace do not belong together");
}

// q_full = G q + o (and checks q: n finite entries).
void FullPositions(const JointCoupling& coupling, CoupledData& data, VecIn q) {
  CheckJointVector("q", q, coupling.dof());
  coupling.ToFull(q, data.q_full);
}

// qd_full = G qd.
void FullRates(const JointCoupling& coupling, const char* argument, VecIn v, VectorXd& out) {
  CheckJointVector(argument, v, coupling.dof());
  coupling.VelocityToFull(v, out);
}

}  // namespace

const VectorXd& CoupledInverseDynamics(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q,
                                       VecIn qd, VecIn qdd, const Loads& loads) {
  CheckSizes(model, coupling, data);
  if (coupling.identity()) return data.tau = InverseDynamics(model, data.full, q, qd, qdd, loads);
  FullPositions(coupling, data, q);
  FullRates(coupling, "qd", qd, data.qd_full);
  FullRates(coupling, "qdd", qdd, data.qdd_full);
  // tau = G^T tau_full(G q + o, G qd, G qdd)
  coupling.ProjectForces(InverseDynamics(model, data.full, data.q_full, data.qd_full, data.qdd_full, loads), data.tau);
  return data.tau;
}

const MatrixXd& CoupledMassMatrix(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q) {
  CheckSizes(model, coupling, data);
  if (coupling.identity()) return data.M = MassMatrix(model, data.full, q);
  FullPositions(coupling, data, q);
  // M = G^T M_full G
  coupling.ProjectMatrix(MassMatrix(model, data.full, data.q_full), data.M);
  return data.M;
}

const VectorXd& CoupledVelQuadraticForces(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q,
                                          VecIn qd) {
  CheckSizes(model, coupling, data);
  if (coupling.identity()) return data.tau = VelQuadraticForces(model, data.full, q, qd);
  FullPositions(coupling, data, q);
  FullRates(coupling, "qd", qd, data.qd_full);
  // c = G^T c_full(q_full, qd_full)
  coupling.ProjectForces(VelQuadraticForces(model, data.full, data.q_full, data.qd_full), data.tau);
  return data.tau;
}

const VectorXd& CoupledGravityForces(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q,
                                     const Vector3d& gravity) {
  CheckSizes(model, coupling, data);
  if (coupling.identity()) return data.tau = GravityForces(model, data.full, q, gravity);
  FullPositions(coupling, data, q);
  // g = G^T g_full(q_full)
  coupling.ProjectForces(GravityForces(model, data.full, data.q_full, gravity), data.tau);
  return data.tau;
}

const VectorXd& CoupledEndEffectorForces(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q,
                                         const Vector6d& f_tip, int tip_frame) {
  CheckSizes(model, coupling, data);
  if (coupling.identity()) return data.tau = EndEffectorForces(model, data.full, q, f_tip, tip_frame);
  FullPositions(coupling, data, q);
  // J^T F_tip = G^T J_full^T F_tip
  coupling.ProjectForces(EndEffectorForces(model, data.full, data.q_full, f_tip, tip_frame), data.tau);
  return data.tau;
}

const VectorXd& CoupledForwardDynamics(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q,
                                       VecIn qd, VecIn tau, const Loads& loads) {
  CheckSizes(model, coupling, data);
  if (coupling.identity()) return data.qdd = ForwardDynamics(model, data.full, q, qd, tau, loads);
  FullPositions(coupling, data, q);
  FullRates(coupling, "qd", qd, data.qd_full);
  CheckJointVector("tau", tau, coupling.dof());
  // b = G^T tau_full(q_full, qd_full, 0): c + g + J^T F_tip on the independent coordinates
  data.qdd_full.setZero();
  coupling.ProjectForces(InverseDynamics(model, data.full, data.q_full, data.qd_full, data.qdd_full, loads), data.bias);
  // M = G^T M_full G = L L^T
  coupling.ProjectMatrix(MassMatrix(model, data.full, data.q_full), data.M);
  data.llt.compute(data.M);
  // Singular when the factorisation fails or a pivot L_aa^2 is not above 1e-12 of the largest
  // diagonal entry of M (the threshold of the load-time check and of the ABA's D_i). The joint
  // named is the coordinate without inertia (M_aa ~ 0) if there is one, else the first bad pivot.
  const double scale = data.M.diagonal().cwiseAbs().maxCoeff();
  const double tiny = 1e-12 * scale;
  const auto L = data.llt.matrixLLT().diagonal();
  int bad = -1;
  for (int a = 0; a < data.n && bad < 0; ++a)
    if (!(data.M(a, a) > tiny)) bad = a;
  for (int a = 0; a < data.n && bad < 0; ++a)
    if (!(L[a] * L[a] > tiny)) bad = a;
  if (bad < 0 && data.llt.info() != Eigen::Success) bad = 0;
  if (bad >= 0)
    throw NumericalError("forward dynamics: the mass matrix of the coupled joints is singular at joint '" +
                         model.joints[coupling.independent_joints()[bad]].name +
                         "': the bodies it moves have no mass or inertia along their joints");
  // qdd = M^-1 (tau - b)
  data.bias = tau - data.bias;
  data.qdd = data.llt.solve(data.bias);
  return data.qdd;
}

const Matrix6Xd& CoupledFrameJacobian(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q,
                                      int frame, JacobianKind kind) {
  CheckSizes(model, coupling, data);
  if (coupling.identity()) return data.J = FrameJacobian(model, data.full, q, frame, kind);
  FullPositions(coupling, data, q);
  // J = J_full G
  coupling.ProjectColumns(FrameJacobian(model, data.full, data.q_full, frame, kind), data.J);
  return data.J;
}

void CoupledFramesForwardKinematics(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q) {
  CheckSizes(model, coupling, data);
  FullPositions(coupling, data, q);
  FramesForwardKinematics(model, data.full, data.q_full);
}

double CoupledKineticEnergy(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q, VecIn qd) {
  CheckSizes(model, coupling, data);
  FullPositions(coupling, data, q);
  FullRates(coupling, "qd", qd, data.qd_full);
  return KineticEnergy(model, data.full, data.q_full, data.qd_full);
}

}  // namespace chaindyn
