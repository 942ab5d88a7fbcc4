// chaindyn/core/coupled_dynamics.hpp — the dynamics of a tree whose mimic joints follow
// independent coordinates (core/joint_coupling.hpp): q_full = G q + o, qd_full = G qd,
// qdd_full = G qdd, G (N x n).
//
// Lagrange's equations on q (Modern Robotics 8.1) with L(q, qd) = L_full(G q + o, G qd):
// dL/dqd = G^T dL_full/dqd_full and dL/dq = G^T dL_full/dq_full, so every term of (8.1) is the
// full tree's projected by G^T, the coupling's constraint wrench doing no work:
//
//   tau = G^T tau_full(G q + o, G qd, G qdd)                 inverse dynamics      (C.2)
//   M(q) = G^T M_full(q_full) G                              mass matrix           (C.3)
//   c(q, qd) = G^T c_full,   g(q) = G^T g_full,   J^T F_tip = G^T J_full^T F_tip   (C.4)
//   J(q) = J_full(q_full) G                                  Jacobians             (C.5)
//   qdd = M(q)^-1 (tau - G^T b_full),  b_full = tau_full(q_full, qd_full, 0)      (C.6)
//
// tau_a is the generalised force on independent coordinate a (the sum of m_k tau_full_k over
// the joints k it drives: the actuator of a gripper drives both fingers). (C.6) factorises
// M = L L^T (Cholesky); with an identity coupling it is the articulated body algorithm
// (core/forward_dynamics.hpp) instead. FK of every frame is the full tree's at q_full.
//
// Sizes: q, qd, qdd, tau (n x 1) over the independent coordinates; the results are (n x 1),
// (n x n) or (6 x n) and live in the CoupledData (overwritten by the next call). Units as in
// core/NOTATION.md. Bad sizes or values throw InvalidArgument naming the argument; a singular
// M(q) throws NumericalError naming the joint. None of them allocates.
#pragma once

#include <Eigen/Cholesky>

#include "core/data.hpp"
#include "core/jacobian.hpp"
#include "core/joint_coupling.hpp"
#include "core/loads.hpp"

namespace chaindyn {

// The workspace of the coupled algorithms: the full tree's Data plus the projected results.
struct CoupledData {
  CoupledData(const Model& model, const JointCoupling& coupling);

  int n = 0;                  // independent coordinates
  Data full;                  // workspace of the full tree (full.oMf: every frame after FK)
  VectorXd q_full, qd_full, qdd_full;  // (N x 1)
  VectorXd tau;               // (n x 1) generalised forces
  MatrixXd M;                 // (n x n) mass matrix G^T M_full G
  VectorXd bias;              // (n x 1) G^T b_full
  VectorXd qdd;               // (n x 1) forward dynamics result
  Matrix6Xd J;                // (6 x n) coupled Jacobian
  Eigen::LLT<MatrixXd> llt;   // Cholesky factor of M, preallocated
};

// (C.2): tau (n x 1). Returns data.tau.
const VectorXd& CoupledInverseDynamics(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q,
                                       VecIn qd, VecIn qdd, const Loads& loads);
// (C.3): M (n x n), symmetric. Returns data.M.
const MatrixXd& CoupledMassMatrix(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q);
// (C.4), each (n x 1) in data.tau: c(q, qd), g(q) for `gravity`, J^T F_tip (tip_frame -1: the model's).
const VectorXd& CoupledVelQuadraticForces(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q,
                                          VecIn qd);
const VectorXd& CoupledGravityForces(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q,
                                     const Vector3d& gravity);
const VectorXd& CoupledEndEffectorForces(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q,
                                         const Vector6d& f_tip, int tip_frame = -1);
// (C.6): qdd (n x 1). Returns data.qdd.
const VectorXd& CoupledForwardDynamics(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q,
                                       VecIn qd, VecIn tau, const Loads& loads);
// (C.5): the Jacobian of frame `frame` (space or body, core/jacobian.hpp). Returns data.J.
const Matrix6Xd& CoupledFrameJacobian(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q,
                                      int frame, JacobianKind kind);
// FK of every frame at q_full = G q + o: data.full.oMf (and data.full.oMi, data.q_full).
void CoupledFramesForwardKinematics(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q);
// K = 1/2 qd^T M(q) qd (J), the full tree's at (q_full, qd_full).
double CoupledKineticEnergy(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q, VecIn qd);

}  // namespace chaindyn
