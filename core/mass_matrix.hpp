// chaindyn/core/mass_matrix.hpp — the joint-space mass matrix M(q) of a kinematic tree
// (Modern Robotics 8.3.3 and 8.2; Featherstone's composite rigid body algorithm).
//
//   tau = M(q) qdd + c(q, qd) + g(q) + J^T(q) F_tip                                 (8.1)
//   M(q) (n x n) is symmetric positive definite when every moving subtree has mass.
//   Units: M_ij in kg m^2 (revolute-revolute), kg m (mixed), kg (prismatic-prismatic).
//
// MassMatrixNaive — the book's way (8.3.3): column i of M is the inverse dynamics with
//   qdd = e_i, qd = 0, g = 0, F_tip = 0. n recursions, O(n^2). Kept as the oracle.
// MassMatrix — composite rigid body algorithm (CRBA), here in the base frame {0}:
//   S_i   = [Ad_{T_{0,i}}] A_i                 screw axis of joint i in {0}
//   Yc_i  = G_i^{0} + sum_{children j} Yc_j    composite inertia of the subtree of i in {0}
//                                              (a rigid-body inertia: 10 parameters)
//   F_i   = Yc_i S_i                           wrench to accelerate the subtree along S_i
//   M_ji  = M_ij = S_j^T F_i  for j = i and every ancestor j of i; M_ji = 0 otherwise.
//   For coordinate-axis rotations (A_i = (+-s e_a, 0), what URDF joints give) the forward pass is
//   scalar code (two columns of R_{0,i} mixed by one sin/cos, S_i a column of R_{0,i}), with
//   sin/cos of eight joint angles per vector call (core/sin_cos.hpp); other joints take the
//   general path of core/world_frame.hpp. Equal to MassMatrixNaive to ~1e-15 relative.
// Both leave the full symmetric matrix in data.Mq and return it. q: (n x 1).
// MassMatrix does not allocate.
//
// Floating base (q: nq, M: nv x nv, core/floating_base.hpp): the algorithm runs in {b}, taken
// as the inertial frame at the instant; the root is a 6-dof joint with motion subspace I_6, so
//   M = [ Yc_root        Yc_i S_i ... ]    Yc_root = G_root + sum_{children of the root} Yc_c:
//       [ (Yc_i S_i)^T   M_joints     ]    the whole robot's composite inertia in {b}
// with M_joints the fixed robot's M(q). M depends on the joints only (not on T_sb).
// MassMatrixNaive: column i = ID(q, 0, e_i) with g = 0, nv calls.
#pragma once

#include "core/data.hpp"

namespace chaindyn {

const MatrixXd& MassMatrixNaive(const Model& model, Data& data, VecIn q);
const MatrixXd& MassMatrix(const Model& model, Data& data, VecIn q);

namespace detail {
// CRBA, unchecked (q must have n finite entries). Fills data.oMi, data.S0 (S_i in {0}),
// data.Yc (composite inertias in {0}) and data.Mq.
void Crba(const Model& model, Data& data, VecIn q);
// Floating CRBA, unchecked: qj the n joint entries; fills data.Mq (nv x nv), data.Yc_root.
void CrbaFloating(const Model& model, Data& data, VecIn qj);
}  // namespace detail

}  // namespace chaindyn
