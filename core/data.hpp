// chaindyn/core/data.hpp — the per-thread workspace of the algorithms.
//
// One Data per thread (or per request) and Model. Every buffer is sized by the constructor,
// so the algorithms never allocate. Results are left here and also returned by reference.
// Vectors over the velocities (tau, qdd, Mq, J, ...) have nv entries: n for a fixed model,
// n + 6 for a floating one (core/floating_base.hpp), the root's six first.
#pragma once

#include <vector>

#include <Eigen/Cholesky>

#include "core/model.hpp"

namespace chaindyn {

// The centroidal quantities (core/centroidal.hpp), in {s} about the centre of mass p_G.
struct CentroidalState {
  double mass = 0;                         // m (kg), every link
  Vector3d com = Vector3d::Zero();         // p_G in {s}
  Vector3d com_velocity = Vector3d::Zero();  // pdot_G = l_G / m
  Vector6d momentum = Vector6d::Zero();    // h_G = (k_G, l_G)
  Matrix6Xd matrix;                        // A_G (6 x nv)
  Vector6d bias = Vector6d::Zero();        // Adot_G qd
};

struct Data {
  explicit Data(const Model& model);

  int n = 0;                  // joints
  int nv = 0;                 // velocities: n, or n + 6 when floating

  // --- the free root (floating models) ----------------------------------------------------
  // T_sb of the last call. ForwardKinematics leaves data.oMi / data.oMf in {s}; the base-frame
  // algorithms (CRBA, ABA, Centroidal) leave data.oMi, S0, Yc, G0, oV, oA in {b}.
  SE3 oMb;
  Vector6d V_root = Vector6d::Zero();   // V_b (Newton-Euler)
  Vector6d Vd_root = Vector6d::Zero();  // Vdot_b + (0, -g_b): the root's acceleration with gravity
  Vector6d F_root = Vector6d::Zero();   // the wrench on the root link, in {b} (= tau.head(6))
  BodyInertia Yc_root;                  // the whole robot's composite inertia (CRBA; in {b}, or {0} when fixed)
  Matrix6d IA_root = Matrix6d::Zero();  // the root's articulated inertia (floating ABA, in {b})
  Vector6d pA_root = Vector6d::Zero();  // the root's articulated bias wrench (floating ABA)
  Vector6d oA_root = Vector6d::Zero();  // Vdot_b - (0, g_b) (floating ABA)
  CentroidalState centroidal;           // core/centroidal.hpp

  // --- kinematics: filled by the forward pass of every dynamics algorithm ---------------
  std::vector<SE3> T;         // T_{lambda(i),i}(q) = M_{lambda(i),i} exp([A_i] q_i)  (the book's T_{i,i-1}^-1)
  std::vector<SE3> oMi;       // T_{0,i}(q): pose of body i in the base (ForwardKinematics)
  std::vector<SE3> oMf;       // pose of every frame in the base (FramesForwardKinematics)

  // --- Newton-Euler ----------------------------------------------------------------------
  std::vector<Vector6d> V;    // V_i: twist of body i in {i}
  std::vector<Vector6d> Vd;   // Vdot_i (includes the -g of Vdot_0)
  std::vector<Vector6d> F;    // F_i: wrench from body lambda(i) on body i through joint i, in {i}
  VectorXd tau;               // (nv x 1)

  // --- mass matrix and forward dynamics --------------------------------------------------
  MatrixXd Mq;                // M(q) (nv x nv)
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
  VectorXd qdd;               // (nv x 1) result of forward dynamics
  VectorXd bias;              // (nv x 1) c + g + J^T F scratch
  VectorXd zeros;             // (nv x 1) zeros for the naive algorithms
  VectorXd ei;                // (nv x 1) unit vector scratch
  Eigen::LDLT<MatrixXd> ldlt; // factorisation of M(q), preallocated

  // --- Jacobians -------------------------------------------------------------------------
  Matrix6Xd J;                // (6 x nv)

  // --- integrators scratch (state vectors of size n) -------------------------------------
  VectorXd k1q, k1v, k2q, k2v, k3q, k3v, k4q, k4v, qtmp, vtmp, tau_total;
  VectorXd sim_q, sim_qd, sim_tau;  // Simulate: current state (q, qd) and the torque function's tau

  // --- control (core/control.hpp) --------------------------------------------------------
  VectorXd ctrl_a;            // (n x 1) commanded acceleration of ComputedTorque
};

}  // namespace chaindyn
