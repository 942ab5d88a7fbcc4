// chaindyn/core/data.hpp — the per-thread workspace of the algorithms.
//
// One Data per thread (or per request) and Model. Every buffer is sized by the constructor,
// so the algorithms never allocate. Results are left here and also returned by reference.
#pragma once

#include <vector>

#include <Eigen/Cholesky>

#include "core/model.hpp"

namespace chaindyn {

struct Data {
  explicit Data(const Model& model);

  int n = 0;

  // --- kinematics: filled by the forward pass of every dynamics algorithm ---------------
  std::vector<SE3> T;         // T_{lambda(i),i}(q) = M_{lambda(i),i} exp([A_i] q_i)  (the book's T_{i,i-1}^-1)
  std::vector<SE3> oMi;       // T_{0,i}(q): pose of body i in the base (ForwardKinematics)
  std::vector<SE3> oMf;       // pose of every frame in the base (FramesForwardKinematics)

  // --- Newton-Euler ----------------------------------------------------------------------
  std::vector<Vector6d> V;    // V_i: twist of body i in {i}
  std::vector<Vector6d> Vd;   // Vdot_i (includes the -g of Vdot_0)
  std::vector<Vector6d> F;    // F_i: wrench from body lambda(i) on body i through joint i, in {i}
  VectorXd tau;               // (n x 1)

  // --- mass matrix and forward dynamics --------------------------------------------------
  MatrixXd Mq;                // M(q) (n x n)
  std::vector<Vector6d> S0;   // S_i = [Ad_{T_{0,i}}] A_i: screw axis of joint i in {0} (CRBA, ABA)
  std::vector<BodyInertia> Yc;  // Yc_i: composite inertia of the subtree rooted at body i, in {0} (CRBA)
  std::vector<BodyInertia> G0;  // G_i^0: body i's own spatial inertia, in {0} (ABA; read by Energy)
  std::vector<Matrix6d> IA;   // articulated-body inertias (ABA)
  std::vector<Vector6d> pA;   // articulated bias wrenches (ABA)
  std::vector<Vector6d> c;    // velocity-product accelerations ad_{V_i} A_i qd_i (ABA)
  std::vector<Vector6d> oV;   // twist of body i expressed in the base frame {0} (ABA)
  std::vector<Vector6d> oA;   // acceleration of body i in {0}, including the -g of the base (ABA)
  std::vector<Vector6d> U;    // IA_i A_i (ABA)
  VectorXd D;                 // A_i^T U_i (ABA)
  VectorXd u;                 // tau_i - A_i^T pA_i (ABA)
  VectorXd qdd;               // (n x 1) result of forward dynamics
  VectorXd bias;              // (n x 1) c + g + J^T F scratch
  VectorXd zeros;             // (n x 1) zeros for the naive algorithms
  VectorXd ei;                // (n x 1) unit vector scratch
  Eigen::LDLT<MatrixXd> ldlt; // factorisation of M(q), preallocated

  // --- Jacobians -------------------------------------------------------------------------
  Matrix6Xd J;                // (6 x n)

  // --- integrators scratch (state vectors of size n) -------------------------------------
  VectorXd k1q, k1v, k2q, k2v, k3q, k3v, k4q, k4v, qtmp, vtmp, tau_total;
  VectorXd sim_q, sim_qd, sim_tau;  // Simulate: current state (q, qd) and the torque function's tau

  // --- control (core/control.hpp) --------------------------------------------------------
  VectorXd ctrl_a;            // (n x 1) commanded acceleration of ComputedTorque
};

}  // namespace chaindyn
