// chaindyn/core/centroidal.hpp — the centroidal quantities of a robot, fixed or floating
// (Orin and Goswami's centroidal momentum, written with the book's twists and wrenches).
//
// Every link counts, the root link included (a fixed robot's root link is at rest at the
// identity of {s}: it adds mass and moves the centre of mass, nothing else):
//   mass      m = sum_i m_i
//   com       p_G = sum_i m_i c_i / m                          (c_i: body i's centre of mass in {s})
//   momentum  h_G = (k_G, l_G): the robot's spatial momentum about p_G with the axes of {s},
//             angular first; h_G = sum_i [Ad_{T_{iG}}]^T G_i V_i  (each body's G_i V_i moved to {G})
//   com_velocity  pdot_G = l_G / m
//   matrix    A_G (6 x nv): h_G = A_G qd
//   bias      Adot_G qd: dh_G/dt = A_G qdd + Adot_G qd, no gravity term
// {G} is the frame at p_G with the axes of {s}: T_sG = (1, p_G).
// How: the momentum about the origin of the frame the mass-matrix algorithm runs in ({b} when
// floating, {0} = {s} when fixed) has column i = Yc_i S_i (composite inertia times the screw
// axis, core/mass_matrix.hpp; the root's six columns are the whole robot's composite inertia in
// {b}); moved to {G} by A_G = [Ad_{T_{bG}}]^T A_b. The bias is the wrench the world applies to
// the robot at qdd = 0 without gravity (Newton-Euler of the whole system: dh_G/dt is the external
// wrench about p_G): the root wrench of ID(q, qd, 0, g = 0) when floating, the wrench the base
// carries (sum over the base's children of [Ad_{T_{0,c}}^-1]^T F_c) when fixed, moved to {G}.
// Units: kg, m, m/s, (kg m^2/s, kg m/s), and per unit of qd; bias (N m, N).
#pragma once

#include "core/data.hpp"

namespace chaindyn {

// Fills data.centroidal and returns it. q: nq entries, qd: nv (core/floating_base.hpp checks).
// Overwrites data.Mq's kinematic scratch (oMi, S0, Yc) and data.tau / data.F (one ID call).
const CentroidalState& Centroidal(const Model& model, Data& data, VecIn q, VecIn qd);

}  // namespace chaindyn
