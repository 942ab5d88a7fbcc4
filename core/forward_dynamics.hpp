// chaindyn/core/forward_dynamics.hpp — forward dynamics qdd = FD(q, qd, tau) of a kinematic
// tree (Modern Robotics 8.5; Featherstone's articulated body algorithm).
//
//   M(q) qdd = tau - c(q, qd) - g(q) - J^T(q) F_tip                                 (8.1)
//
// ForwardDynamicsNaive — the book's way (8.5): M(q) by n inverse-dynamics calls
//   (MassMatrixNaive), the bias b = c + g + J^T F_tip by one more call with qdd = 0, then
//   qdd = M^-1 (tau - b) by an LDL^T factorisation. O(n^3). Kept as the oracle.
// ForwardDynamics — articulated body algorithm (ABA), O(n). It runs in the fixed base frame {0}
// (as Pinocchio does), so the articulated inertias of children add to their parent's without a
// change of frame; every quantity below is expressed in {0} (S_i = [Ad_{T_{0,i}}] A_i,
// G_i^0 = G_i seen from {0}, see core/world_frame.hpp):
//   pass 1, base to tip:
//     V_i  = V_lambda(i) + S_i qd_i                        twist of body i (V_root = S qd)
//     c_i  = [ad_{V_i}] S_i qd_i                           velocity-product acceleration
//     IA_i = G_i^0,   pA_i = -[ad_{V_i}]^T G_i^0 V_i  (+ F_tip carried to {0} on the tip body)
//   pass 2, tip to base:
//     U_i = IA_i S_i,   D_i = S_i^T U_i,   u_i = tau_i - S_i^T pA_i
//     IA_lambda(i) += IA_i - U_i U_i^T / D_i
//     pA_lambda(i) += pA_i + (IA_i - U_i U_i^T / D_i) c_i + U_i u_i / D_i
//   pass 3, base to tip (Vdot_base = (0, -g) carries gravity):
//     a'_i   = Vdot_lambda(i) + c_i
//     qdd_i  = (u_i - U_i^T a'_i) / D_i
//     Vdot_i = a'_i + S_i qdd_i
// Each step is the book's body-frame recursion (8.5, Featherstone's ABA) with every spatial
// vector mapped to {0} by [Ad_{T_{0,i}}] (twists) or [Ad_{T_{i,0}}]^T (wrenches); the equations
// F = G Vdot - [ad_V]^T G V and tau = S^T F keep their form in any frame.
// Both return data.qdd (n x 1, rad/s^2 | m/s^2). q (rad | m), qd (rad/s | m/s), tau (N m | N).
// A singular M(q) (a moving subtree without mass or inertia about its joint axis: D_i <= 1e-12
// relative to the subtree's articulated inertia) throws NumericalError naming the joint.
// ForwardDynamics does not allocate.
//
// Floating base (q: nq, qd: nv, tau: nv, or n meaning a zero root wrench; qdd: nv): Featherstone's
// floating-base ABA in {b} (taken as the inertial frame at the instant): the root is body 0 with
//   V_root = V_b,  IA_root = G_root + sum_c (Ia_c),  pA_root = -[ad_{V_b}]^T G_root V_b + sum_c (pa_c)
// (passes 1 and 2 as above, the root's children with c_i = [ad_{V_i}] S_i qd_i too); then
//   a_root = IA_root^-1 (tau_root - pA_root)     (the root's acceleration with the fake gravity)
//   Vdot_b = a_root + (0, R_sb^T g)
// and pass 3 from a_root. ForwardDynamicsNaive: M by nv ID calls, b by one more, LDL^T.
#pragma once

#include "core/data.hpp"
#include "core/loads.hpp"

namespace chaindyn {

const VectorXd& ForwardDynamicsNaive(const Model& model, Data& data, VecIn q, VecIn qd, VecIn tau,
                                     const Loads& loads);
const VectorXd& ForwardDynamicsNaive(const Model& model, Data& data, VecIn q, VecIn qd, VecIn tau);
const VectorXd& ForwardDynamics(const Model& model, Data& data, VecIn q, VecIn qd, VecIn tau, const Loads& loads);
const VectorXd& ForwardDynamics(const Model& model, Data& data, VecIn q, VecIn qd, VecIn tau);

namespace detail {
// ABA, unchecked (sizes/finiteness are the caller's; tip_frame a valid frame index).
// Fills data.oMi, data.S0, data.G0 (G_i^0), data.oV, data.oA, data.qdd and the
// scratch data.IA, pA, c, U, D, u (all in {0}); throws NumericalError if a D_i is not positive.
void Aba(const Model& model, Data& data, VecIn q, VecIn qd, VecIn tau, const Vector3d& gravity,
         const Vector6d& f_tip, int tip_frame);
// Floating ABA, unchecked: q (nq), qd (nv), tau (nv); data.qdd (nv). Also data.oMb, IA_root,
// pA_root, oA_root; data.oV[i] / oA[i] / G0[i] in {b}.
void AbaFloating(const Model& model, Data& data, VecIn q, VecIn qd, VecIn tau, const Vector3d& gravity,
                 const Vector6d& f_tip, int tip_frame);
}  // namespace detail

}  // namespace chaindyn
