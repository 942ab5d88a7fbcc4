// chaindyn/core/energy.hpp — kinetic and potential energy of a kinematic tree
// (Modern Robotics 8.1 and 8.2.1).
//
//   KineticEnergy   K = sum_i 1/2 V_i^T G_i V_i = 1/2 qd^T M(q) qd      (8.2.1, 8.3.3)
//                   with V_i the twist of body i in {i} (computed by the forward recursion)
//   PotentialEnergy P = -sum_i m_i g . c_i(q)                             (8.1)
//                   with c_i the centre of mass of body i in the base frame, g in the base frame
// Energies in J. q (rad | m), qd (rad/s | m/s): (n x 1); gravity (m/s^2).
// The total E = K + P of an unactuated, undamped robot is constant in time.
#pragma once

#include "core/data.hpp"

namespace chaindyn {

double KineticEnergy(const Model& model, Data& data, VecIn q, VecIn qd);
double PotentialEnergy(const Model& model, Data& data, VecIn q, const Vector3d& gravity);

namespace detail {
// K + P from what detail::Aba left in data (twists data.oV and inertias data.G0 = G_i^0, both
// in {0}):  K = sum_i 1/2 V_i^T G_i^0 V_i,  P = -g . sum_i h_i^0  (h^0 = m c in {0}). Unchecked.
double EnergyAfterAba(const Model& model, const Data& data, const Vector3d& gravity);
}  // namespace detail

}  // namespace chaindyn
