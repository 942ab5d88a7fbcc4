// chaindyn/core/energy.hpp — kinetic and potential energy of a kinematic tree
// (Modern Robotics 8.1 and 8.2.1).
//
//   KineticEnergy   K = sum_i 1/2 V_i^T G_i V_i = 1/2 qd^T M(q) qd      (8.2.1, 8.3.3)
//                   with V_i the twist of body i in {i} (computed by the forward recursion)
//   PotentialEnergy P = -sum_i m_i g . c_i(q)                             (8.1)
//                   with c_i the centre of mass of body i in the base frame, g in the base frame
// Energies in J. q (rad | m), qd (rad/s | m/s): (n x 1); gravity (m/s^2).
// The total E = K + P of an unactuated, undamped robot is constant in time.
// Floating base (q: nq, qd: nv): the root link counts too, K += 1/2 V_b^T G_root V_b and
// P -= m_root g . c_root, with V_i from the recursion that starts at V_root = V_b and the
// centres of mass in {s}. (A fixed model's root link is at rest: it is left out.)
#pragma once

#include <cmath>

#include "core/data.hpp"

namespace chaindyn {

// The energy account of a simulated run (core/simulate.hpp), in J. With the powers at each
// step's state k (t_k = k dt), integrated by the trapezoid rule over the steps,
//   W = sum_k dt/2 (P_k + P_{k+1}):
//   work_applied  W of tau . qd            (tau: the applied torque, after effort saturation)
//   work_tip      W of F_tip . V_tip       (the work the tip does on the environment; V_tip the
//                                           twist of the tip frame in the tip frame)
//   loss_friction W of damping qd^2 + friction |qd|  (>= 0; 0 without joint_friction)
//   loss_impacts  sum over the stops of E(state the step produced) - E(state after the stop)
// the balance is
//   E_end - E_start = work_applied - work_tip - loss_friction - loss_impacts + mismatch,
// and mismatch is what the integrator (and the quadrature) got wrong. scale is the energy that
// moved in the run: max_k K_k + (max_k P_k - min_k P_k) + |work_applied| + |work_tip| +
// loss_friction + loss_impacts; drift() flags |mismatch| > 1% of it.
struct EnergyBalance {
  double start = 0, end = 0;
  double work_applied = 0, work_tip = 0, loss_friction = 0, loss_impacts = 0;
  double loss_contact = 0;  // the contact impulses' work (core/contact.hpp), 0 without contact
  double mismatch = 0, scale = 0;
  bool drift(double fraction = 0.01) const { return std::abs(mismatch) > fraction * scale; }
};

double KineticEnergy(const Model& model, Data& data, VecIn q, VecIn qd);
double PotentialEnergy(const Model& model, Data& data, VecIn q, const Vector3d& gravity);

namespace detail {
// K + P from what detail::Aba left in data (twists data.oV and inertias data.G0 = G_i^0, both
// in {0}):  K = sum_i 1/2 V_i^T G_i^0 V_i,  P = -g . sum_i h_i^0  (h^0 = m c in {0}). Unchecked.
double EnergyAfterAba(const Model& model, const Data& data, const Vector3d& gravity);
// Floating: the same after detail::AbaFloating (everything in {b}, g carried into {b} by R_sb^T).
// The same two terms apart: kinetic = 1/2 sum V^T G V, potential = -g . sum h (their sum is
// EnergyAfterAba to the last bit).
void EnergyTermsAfterAba(const Model& model, const Data& data, const Vector3d& gravity, double& kinetic,
                         double& potential);
}  // namespace detail

}  // namespace chaindyn
