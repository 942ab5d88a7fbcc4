// chaindyn/core/forward_dynamics.hpp — forward dynamics qdd = FD(q, qd, tau) of a kinematic
// tree (Modern Robotics 8.5; Featherstone's articulated body algorithm).
//
//   M(q) qdd = tau - c(q, qd) - g(q) - J^T(q) F_tip                                 (8.1)
//
// ForwardDynamicsNaive — the book's way (8.5): M(q) by n inverse-dynamics calls
//   (MassMatrixNaive), the bias b = c + g + J^T F_tip by one more call with qdd = 0, then
//   qdd = M^-1 (tau - b) by an LDL^T factorisation. O(n^3). Kept as the oracle.
// ForwardDynamics — articulated body algorithm (ABA), O(n), in the body frames {i}:
//   pass 1, base to tip:
//     T_{lambda(i),i} = M_{lambda(i),i} exp([A_i] q_i)
//     V_i  = [Ad_{T_{i,lambda(i)}}] V_lambda(i) + A_i qd_i
//     c_i  = [ad_{V_i}] A_i qd_i                         velocity-product acceleration
//     IA_i = G_i,   pA_i = -[ad_{V_i}]^T G_i V_i  (+ [Ad_{T_{n+1,i}}]^T F_tip on the tip body)
//   pass 2, tip to base:
//     U_i = IA_i A_i,   D_i = A_i^T U_i,   u_i = tau_i - A_i^T pA_i
//     Ia_i = IA_i - U_i U_i^T / D_i,       pa_i = pA_i + Ia_i c_i + U_i u_i / D_i
//     IA_lambda(i) += [Ad_{T_{i,lambda(i)}}]^T Ia_i [Ad_{T_{i,lambda(i)}}]
//     pA_lambda(i) += [Ad_{T_{i,lambda(i)}}]^T pa_i
//   pass 3, base to tip (Vdot_0 = (0, -g) carries gravity):
//     a'_i   = [Ad_{T_{i,lambda(i)}}] Vdot_lambda(i) + c_i
//     qdd_i  = (u_i - U_i^T a'_i) / D_i
//     Vdot_i = a'_i + A_i qdd_i
// Both return data.qdd (n x 1, rad/s^2 | m/s^2). q (rad | m), qd (rad/s | m/s), tau (N m | N).
// A singular M(q) (a moving subtree without mass or inertia about its joint axis: D_i <= 1e-12
// relative to the subtree's articulated inertia) throws NumericalError naming the joint.
// ForwardDynamics does not allocate.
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
// Fills data.T, data.V (twists), data.Vd, data.qdd; throws NumericalError if D_i is not positive.
void Aba(const Model& model, Data& data, VecIn q, VecIn qd, VecIn tau, const Vector3d& gravity,
         const Vector6d& f_tip, int tip_frame);
}  // namespace detail

}  // namespace chaindyn
